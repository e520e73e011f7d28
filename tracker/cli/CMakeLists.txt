# cli: the exot command, one file per subcommand (parse, call the library, print).
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(exot ${cli_srcs})
target_link_libraries(exot PRIVATE exot_eval exot_bench exot_viz exot_io exot_core)
target_compile_definitions(exot PRIVATE EXOT_VERSION="${PROJECT_VERSION}")
if(EXOT_STATIC)
  target_link_options(exot PRIVATE -static)
endif()
# build/exot, where the README, tools/demo.sh and .ci/run call it.
set_target_properties(exot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# `cmake --install` installs the API library too: building exot (as tools/demo.sh does) builds it.
add_dependencies(exot exot_tracker_api)
