cmake_minimum_required(VERSION 3.18)
project(exot_engine VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(EXOT_STATIC "Link the exot binary fully statically" OFF)
option(EXOT_BUILD_TESTS "Build the tests" ON)
option(EXOT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(EXOT_SANITIZE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g -DNDEBUG")  # sanitized builds: fast to compile, readable reports
else()
  set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
endif()

# The baseline is plain x86-64: SIMD lives only in kernels/x86/*_avx2.cpp and *_avx512.cpp,
# compiled with their own flags and chosen at run time, so the binary runs on AVX2-only CPUs.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -fno-math-errno)
if(EXOT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # Two reports from Debian's stb 2.27 that are harmless and not ours to patch: left shifts of
  # negative values in stb_image_write's JPEG encoder (tests write frames with it; defined
  # since C++20), and memcpy(NULL, p, 0) in stb_image for a PNG whose first IDAT chunk is
  # empty (tests/fuzz/corpus_images/crash_png_empty_idat.png). The fuzz build keeps both
  # checks, ignoring only the second and only in stb_image.h (tests/fuzz/ubsan_ignore.txt).
  add_compile_options(-fno-sanitize=shift-base,nonnull-attribute)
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
include(GNUInstallDirs)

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
# Video files, OpenCV cameras and video output live in tracker/*_opencv.cpp only: compiled in
# the dynamic build when OpenCV videoio is found (Debian: libopencv-videoio-dev). The static
# build cannot link Debian's libopencv_videoio.a (GStreamer and friends have no static
# archives); it reads folders and V4L2 cameras (tracker/frame_source_v4l2.cpp).
file(GLOB TRACKER_OPENCV_SRC CONFIGURE_DEPENDS tracker/*_opencv.cpp)
list(FILTER TRACKER_SRC EXCLUDE REGEX ".*_opencv\\.cpp$")
set(EXOT_HAVE_VIDEOIO OFF)
if(NOT EXOT_STATIC)
  find_path(OPENCV_VIDEOIO_INCLUDE opencv2/videoio.hpp PATHS /usr/include/opencv4)
  find_library(OPENCV_VIDEOIO_LIB opencv_videoio)
  find_library(OPENCV_CORE_LIB opencv_core)
  if(OPENCV_VIDEOIO_INCLUDE AND OPENCV_VIDEOIO_LIB AND OPENCV_CORE_LIB)
    set(EXOT_HAVE_VIDEOIO ON)
  else()
    message(STATUS "OpenCV videoio not found (Debian: libopencv-videoio-dev): no video files; cameras through V4L2")
  endif()
endif()
add_library(exot_tracker STATIC ${TRACKER_SRC})
target_include_directories(exot_tracker PUBLIC ${STB_INCLUDE} ${OPENBLAS_INCLUDE})
target_link_libraries(exot_tracker PUBLIC exot_kernels exot_weights ${OPENBLAS_LIB})
set_source_files_properties(tracker/exot_api.cpp PROPERTIES COMPILE_DEFINITIONS EXOT_VERSION="${PROJECT_VERSION}")
if(EXOT_HAVE_VIDEOIO)
  target_sources(exot_tracker PRIVATE ${TRACKER_OPENCV_SRC})
  target_include_directories(exot_tracker PRIVATE ${OPENCV_VIDEOIO_INCLUDE})
  target_compile_definitions(exot_tracker PRIVATE EXOT_HAVE_VIDEOIO=1)
  target_link_libraries(exot_tracker PUBLIC ${OPENCV_VIDEOIO_LIB} ${OPENCV_CORE_LIB})
endif()

# --- the public C++ API (tracker/exot.h): one installable static archive ------------------
# exot_tracker_api bundles the objects of the internal libraries, so a program embedding the
# tracker links one library (CMake: find_package(ExotEngine), target ExotEngine::exot). The
# header is copied to <build>/include/exot/exot.h so in-tree users include it as installed.
configure_file(tracker/exot.h ${CMAKE_BINARY_DIR}/include/exot/exot.h COPYONLY)
set(EXOT_API_OBJECTS $<TARGET_OBJECTS:exot_tracker> $<TARGET_OBJECTS:exot_engine> $<TARGET_OBJECTS:exot_weights>)
get_target_property(EXOT_KERNELS_TYPE exot_kernels TYPE)
if(EXOT_KERNELS_TYPE STREQUAL "STATIC_LIBRARY")
  list(APPEND EXOT_API_OBJECTS $<TARGET_OBJECTS:exot_kernels>)
endif()
add_library(exot_tracker_api STATIC ${EXOT_API_OBJECTS})
set_target_properties(exot_tracker_api PROPERTIES LINKER_LANGUAGE CXX EXPORT_NAME exot)
target_include_directories(exot_tracker_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(exot_tracker_api INTERFACE Threads::Threads)
target_compile_features(exot_tracker_api INTERFACE cxx_std_17)
if(EXOT_SANITIZE)
  target_link_options(exot_tracker_api INTERFACE -fsanitize=address,undefined)  # its objects need the runtimes
endif()
add_library(ExotEngine::exot ALIAS exot_tracker_api)

# --- bench: latency per frame and per node, peak FLOP/s, baselines ------------------------
file(GLOB BENCH_SRC CONFIGURE_DEPENDS bench/*.cpp)
add_executable(exot tracker/main.cpp ${BENCH_SRC})
target_link_libraries(exot PRIVATE exot_tracker)
if(OPENBLAS_LIB)
  target_compile_definitions(exot PRIVATE EXOT_HAVE_OPENBLAS=1)   # bench/openblas_baseline.cpp
endif()
if(EXOT_STATIC)
  target_link_options(exot PRIVATE -static)
  # libopenblas.a needs libgfortran's static archive and the math library.
  target_link_libraries(exot PRIVATE gfortran quadmath m)
endif()

# --- install: the exot binary, the API library and header, the CMake package ---------------
#   cmake --install build --prefix /opt/exot   ->  bin/exot, include/exot/exot.h,
#   lib/libexot_tracker_api.a, lib/cmake/ExotEngine/ (find_package(ExotEngine))
include(CMakePackageConfigHelpers)
install(TARGETS exot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS exot_tracker_api EXPORT ExotEngineTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES tracker/exot.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/exot)
install(EXPORT ExotEngineTargets NAMESPACE ExotEngine:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)
configure_package_config_file(cmake/ExotEngineConfig.cmake.in ${CMAKE_BINARY_DIR}/ExotEngineConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ExotEngineConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ExotEngineConfig.cmake ${CMAKE_BINARY_DIR}/ExotEngineConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)

option(EXOT_BUILD_EXAMPLES "Build the example programs (examples/)" ON)
if(EXOT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(EXOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
