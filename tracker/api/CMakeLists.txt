# api: the public C++ API, include/exot/exot.h (pimpl: the header holds only standard types).
exot_layer(exot_api)
target_include_directories(exot_api PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(exot_api PUBLIC exot_core PRIVATE exot_codecs)
set_source_files_properties(exot_api.cpp PROPERTIES COMPILE_DEFINITIONS EXOT_VERSION="${PROJECT_VERSION}")

# exot_tracker_api bundles the objects of the layers the API needs -- weights_format, engine,
# kernels, model, core, the image codecs and the API itself -- so a program embedding the
# tracker links one library (CMake: find_package(ExotEngine), target ExotEngine::exot). It
# needs neither OpenBLAS nor OpenCV.
add_library(exot_tracker_api STATIC
  $<TARGET_OBJECTS:exot_api> $<TARGET_OBJECTS:exot_codecs> $<TARGET_OBJECTS:exot_core>
  $<TARGET_OBJECTS:exot_model> $<TARGET_OBJECTS:exot_kernels> $<TARGET_OBJECTS:exot_engine>
  $<TARGET_OBJECTS:exot_weights>)
set_target_properties(exot_tracker_api PROPERTIES LINKER_LANGUAGE CXX EXPORT_NAME exot)
target_include_directories(exot_tracker_api INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(exot_tracker_api INTERFACE Threads::Threads)
target_compile_features(exot_tracker_api INTERFACE cxx_std_17)
if(EXOT_SANITIZE)
  target_link_options(exot_tracker_api INTERFACE -fsanitize=address,undefined)  # its objects need the runtimes
endif()
add_library(ExotEngine::exot ALIAS exot_tracker_api)
