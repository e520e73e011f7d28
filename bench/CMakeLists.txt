# bench: latency per frame and per node, Trackers side by side (through the API), the FMA peak
# loops, and the OpenBLAS baseline path -- the only code of the engine that links OpenBLAS.
if(EXOT_STATIC)
  # Its own cache name, so a build folder reconfigured with -DEXOT_STATIC=ON does not keep the .so.
  find_library(OPENBLAS_STATIC_LIB NAMES libopenblas.a REQUIRED)
  set(OPENBLAS_LIB ${OPENBLAS_STATIC_LIB})
else()
  find_library(OPENBLAS_LIB NAMES openblas REQUIRED)
endif()
find_path(OPENBLAS_INCLUDE cblas.h PATHS /usr/include/x86_64-linux-gnu/openblas-pthread /usr/include/openblas /usr/include REQUIRED)
exot_layer(exot_bench)
target_include_directories(exot_bench PRIVATE ${OPENBLAS_INCLUDE})
target_compile_definitions(exot_bench PRIVATE EXOT_HAVE_OPENBLAS=1)
target_link_libraries(exot_bench PUBLIC exot_io PRIVATE exot_api ${OPENBLAS_LIB})
if(EXOT_STATIC)
  # libopenblas.a needs libgfortran's static archive and the math library.
  target_link_libraries(exot_bench PRIVATE gfortran quadmath m)
endif()
