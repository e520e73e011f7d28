# The libFuzzer targets, as their own project around the main one (tools/run_fuzzers.sh
# configures it with clang and -fsanitize=fuzzer-no-link,address,undefined everywhere; the
# fuzzers themselves link -fsanitize=fuzzer). Not part of the normal build.
cmake_minimum_required(VERSION 3.18)
project(exot_fuzz LANGUAGES C CXX)
set(EXOT_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(EXOT_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(EXOT_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
add_subdirectory(${EXOT_ROOT} exot)
foreach(name fuzz_weights_reader fuzz_image_decode)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE exot_codecs exot_weights)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
