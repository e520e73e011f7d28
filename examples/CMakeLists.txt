# The example programs. Built inside the engine's tree (ExotEngine::exot is then the in-tree
# library) or on their own against an installed engine:
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=/opt/exot && cmake --build build-example
cmake_minimum_required(VERSION 3.18)
project(exot_examples LANGUAGES CXX)
if(NOT TARGET ExotEngine::exot)
  find_package(ExotEngine REQUIRED)
endif()
add_executable(robot_example robot_example.cpp)
target_link_libraries(robot_example PRIVATE ExotEngine::exot)
