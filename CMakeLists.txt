cmake_minimum_required(VERSION 3.18)
project(exot_engine VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(EXOT_STATIC "Link the exot binary fully statically" OFF)
option(EXOT_BUILD_TESTS "Build the tests" ON)
option(EXOT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# The baseline is plain x86-64: SIMD lives only in kernels/x86/*_avx2.cpp and *_avx512.cpp,
# compiled with their own flags and chosen at run time, so the binary runs on AVX2-only CPUs.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -fno-math-errno)
if(EXOT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# OpenBLAS is used only by the baseline path of the benchmark and by tests.
if(EXOT_STATIC)
  find_library(OPENBLAS_LIB NAMES libopenblas.a REQUIRED)
else()
  find_library(OPENBLAS_LIB NAMES openblas REQUIRED)
endif()
find_path(OPENBLAS_INCLUDE cblas.h PATHS /usr/include/x86_64-linux-gnu/openblas-pthread /usr/include/openblas /usr/include REQUIRED)
find_path(STB_INCLUDE stb_image.h PATHS /usr/include/stb REQUIRED)

include_directories(${CMAKE_SOURCE_DIR})

# --- weights_format: the file format and its reader (knows nothing about EXOT) -----------
file(GLOB WEIGHTS_SRC CONFIGURE_DEPENDS weights_format/*.cpp)
add_library(exot_weights STATIC ${WEIGHTS_SRC})

# --- engine: tensors, graph, memory plan, thread pool, CPU dispatch -----------------------
file(GLOB ENGINE_SRC CONFIGURE_DEPENDS engine/*.cpp)
add_library(exot_engine STATIC ${ENGINE_SRC})
target_link_libraries(exot_engine PUBLIC Threads::Threads)

# --- kernels: reference ops plus per-ISA variants -----------------------------------------
file(GLOB KERNEL_SRC CONFIGURE_DEPENDS kernels/*.cpp)
file(GLOB KERNEL_AVX2_SRC CONFIGURE_DEPENDS kernels/x86/*_avx2.cpp)
file(GLOB KERNEL_AVX512_SRC CONFIGURE_DEPENDS kernels/x86/*_avx512.cpp)
set_source_files_properties(${KERNEL_AVX2_SRC} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
set_source_files_properties(${KERNEL_AVX512_SRC} PROPERTIES COMPILE_OPTIONS
  "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-mavx512vnni;-mavx2;-mfma;-mf16c")
if(KERNEL_SRC OR KERNEL_AVX2_SRC OR KERNEL_AVX512_SRC)
  add_library(exot_kernels STATIC ${KERNEL_SRC} ${KERNEL_AVX2_SRC} ${KERNEL_AVX512_SRC})
  target_link_libraries(exot_kernels PUBLIC exot_engine)
else()
  add_library(exot_kernels INTERFACE)
  target_link_libraries(exot_kernels INTERFACE exot_engine)
endif()

# --- tracker: the EXOT model, tracking loop, exit decision, I/O, public API ---------------
file(GLOB TRACKER_SRC CONFIGURE_DEPENDS tracker/*.cpp)
list(FILTER TRACKER_SRC EXCLUDE REGEX ".*/main\\.cpp$")
add_library(exot_tracker STATIC ${TRACKER_SRC})
target_include_directories(exot_tracker PUBLIC ${STB_INCLUDE} ${OPENBLAS_INCLUDE})
target_link_libraries(exot_tracker PUBLIC exot_kernels exot_weights ${OPENBLAS_LIB})

# --- bench: latency per frame and per node, peak FLOP/s, baselines ------------------------
file(GLOB BENCH_SRC CONFIGURE_DEPENDS bench/*.cpp)
add_executable(exot tracker/main.cpp ${BENCH_SRC})
target_link_libraries(exot PRIVATE exot_tracker)
if(EXOT_STATIC)
  target_link_options(exot PRIVATE -static)
  # libopenblas.a needs libgfortran's static archive and the math library.
  target_link_libraries(exot PRIVATE gfortran quadmath m)
endif()

if(EXOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
