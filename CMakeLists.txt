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
include(GNUInstallDirs)

# One target per folder, added lowest layer first. A folder's target links what it needs
# PRIVATE, and PUBLIC only what its headers expose. The only include directories are the
# project root (every include names its folder: "tracker/core/crop.h") and include/ (the
# public <exot/exot.h>).
set(EXOT_ISA_AVX2_FLAGS "-mavx2;-mfma;-mf16c")
# AVX-VNNI (256-bit VEX vpdpbusd) on top of AVX2: the int8 kernel of CPUs without AVX-512.
set(EXOT_ISA_AVXVNNI_FLAGS "-mavx2;-mfma;-mf16c;-mavxvnni")
set(EXOT_ISA_AVX512_FLAGS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-mavx512vnni;-mavx2;-mfma;-mf16c")
# exot_isa_flags(SOURCES...): *_avx2.cpp, *_avxvnni.cpp and *_avx512.cpp get their ISA's flags; every other
# file is compiled for plain x86-64, so the binary runs on CPUs without them.
function(exot_isa_flags)
  foreach(src ${ARGN})
    if(src MATCHES "_avx512\\.cpp$")
      set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${EXOT_ISA_AVX512_FLAGS}")
    elseif(src MATCHES "_avxvnni\\.cpp$")
      set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${EXOT_ISA_AVXVNNI_FLAGS}")
    elseif(src MATCHES "_avx2\\.cpp$")
      set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${EXOT_ISA_AVX2_FLAGS}")
    endif()
  endforeach()
endfunction()
# exot_layer(TARGET [EXCLUDE REGEX]): a static library of the calling folder's sources (with
# its x86/ sub-folders), the project root as its include directory. *_opencv.cpp files are
# left to the folder, which adds them only when OpenCV videoio is there.
function(exot_layer target)
  cmake_parse_arguments(L "" "EXCLUDE" "" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "_opencv\\.cpp$")
  if(L_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "${L_EXCLUDE}")
  endif()
  exot_isa_flags(${srcs})
  add_library(${target} STATIC ${srcs})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
endfunction()

add_subdirectory(weights_format)
add_subdirectory(engine)
add_subdirectory(kernels)
add_subdirectory(tracker/model)
add_subdirectory(tracker/core)
add_subdirectory(tracker/io)
add_subdirectory(tracker/api)
add_subdirectory(tracker/viz)
add_subdirectory(tracker/eval)
add_subdirectory(bench)
add_subdirectory(tracker/cli)

# --- install: the exot binary, the API library and header, the CMake package ---------------
#   cmake --install build --prefix /opt/exot   ->  bin/exot, include/exot/exot.h,
#   lib/libexot_tracker_api.a, lib/cmake/ExotEngine/ (find_package(ExotEngine)),
#   lib/pkgconfig/exot.pc (pkg-config --cflags --libs exot)
include(CMakePackageConfigHelpers)
install(TARGETS exot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS exot_tracker_api EXPORT ExotEngineTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/exot/exot.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/exot)
install(EXPORT ExotEngineTargets NAMESPACE ExotEngine:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)
configure_package_config_file(cmake/ExotEngineConfig.cmake.in ${CMAKE_BINARY_DIR}/ExotEngineConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ExotEngineConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ExotEngineConfig.cmake ${CMAKE_BINARY_DIR}/ExotEngineConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ExotEngine)
# lib/pkgconfig/exot.pc for builds without CMake; its prefix is found from its own folder.
file(RELATIVE_PATH EXOT_PC_UP "/root/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/root")
configure_file(cmake/exot.pc.in ${CMAKE_BINARY_DIR}/exot.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/exot.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

option(EXOT_BUILD_EXAMPLES "Build the example programs (examples/)" ON)
if(EXOT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(EXOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
