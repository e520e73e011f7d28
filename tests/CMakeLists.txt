# The tests mirror the layout (tests/kernels/ tests the kernels/ folder, and so on); every
# test_*.cpp is one doctest executable registered with CTest, named after its file.
# tests/parity/fixture_*.cpp need ../shared/fixtures (or $EXOT_FIXTURES) and the seed-1
# checkpoint that the `make_seed1_weights` test writes into the build tree; without the
# fixtures they exit 77 (reported as skipped) unless EXOT_REQUIRE_FIXTURES=1, as in CI.
find_path(DOCTEST_INCLUDE doctest/doctest.h REQUIRED)
find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

set(EXOT_TESTDATA ${CMAKE_BINARY_DIR}/testdata)
file(MAKE_DIRECTORY ${EXOT_TESTDATA})

# tests/support/: the helpers the tests share, one concept per file.
add_library(exot_test_support STATIC
  support/test_support.cpp support/kernel_checks.cpp support/cli_runner.cpp
  support/scratch_dir.cpp support/stb_write.cpp support/clip_a.cpp
  support/position_encoding_reference.cpp support/synthetic_frames.cpp support/synthetic_sequence.cpp
  support/precision_drift.cpp support/demo_drift.cpp)
target_include_directories(exot_test_support PUBLIC ${DOCTEST_INCLUDE} ${STB_INCLUDE})
target_link_libraries(exot_test_support PUBLIC exot_eval exot_bench exot_api exot_viz exot_io exot_core)
target_compile_definitions(exot_test_support PUBLIC
  EXOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" EXOT_BINARY_DIR="${CMAKE_BINARY_DIR}"
  EXOT_TESTDATA_DIR="${EXOT_TESTDATA}" EXOT_PYTHON="${SYSTEM_PYTHON}")

# A test running tests/tools/SCRIPT with bash and the system Python in $EXOT_PYTHON.
function(exot_script_test name script)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -E env EXOT_PYTHON=${SYSTEM_PYTHON} bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/${script} ${ARGN})
endfunction()

# Writes testdata/seed1.pth.tar (fixtures' gen_weights.py) and testdata/seed1.exot (our converter).
exot_script_test(make_seed1_weights make_seed1_weights.sh ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA})
set_tests_properties(make_seed1_weights PROPERTIES FIXTURES_SETUP seed1 SKIP_RETURN_CODE 77 TIMEOUT 600)

# Writes testdata/variants/VARIANT.exot for each OOD-head variant with reference data (the
# fixtures' variants/variants.tsv), from the seed-1 checkpoints of their manifests.
exot_script_test(make_variant_weights make_variant_weights.sh ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA})
set_tests_properties(make_variant_weights PROPERTIES FIXTURES_SETUP variants FIXTURES_REQUIRED seed1
  SKIP_RETURN_CODE 77 TIMEOUT 900)

# The converter's variant flags, --config yaml, detection and refusals; the engine's refusal of
# an hs config over reduceNet tensors.
add_test(NAME convert_variants
  COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/convert_variants.py ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA}
          $<TARGET_FILE:exot>)
set_tests_properties(convert_variants PROPERTIES FIXTURES_REQUIRED "seed1;variants;tiny" TIMEOUT 900 SKIP_RETURN_CODE 77)

# Writes testdata/tiny.exot: a small seeded model for the unit tests (no fixtures needed).
exot_script_test(make_tiny_weights make_tiny_weights.sh ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA})
set_tests_properties(make_tiny_weights PROPERTIES FIXTURES_SETUP tiny TIMEOUT 300)

# The converter: bit-exact round trip of seed 1 and refusal of bad checkpoints.
add_test(NAME convert_roundtrip
  COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/convert_roundtrip.py ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA})
set_tests_properties(convert_roundtrip PROPERTIES FIXTURES_REQUIRED "seed1;tiny" TIMEOUT 600 SKIP_RETURN_CODE 77)

file(GLOB_RECURSE UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
list(FILTER UNIT_TESTS EXCLUDE REGEX ".*/test_support\\.cpp$")
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE exot_test_support)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED tiny ENVIRONMENT "EXOT_BIN=$<TARGET_FILE:exot>")
endforeach()

file(GLOB FIXTURE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/parity/fixture_*.cpp)
foreach(src ${FIXTURE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE exot_test_support)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED "seed1;tiny"
    ENVIRONMENT "EXOT_BIN=$<TARGET_FILE:exot>")
endforeach()
set_tests_properties(fixture_variants PROPERTIES FIXTURES_REQUIRED "seed1;tiny;variants")

# test_robot_example runs the in-tree build of examples/robot_example.
if(TARGET robot_example AND TARGET test_robot_example)
  add_dependencies(test_robot_example robot_example)
endif()

# test_resize compares the OpenCV-free resize and crop with OpenCV itself (Debian:
# libopencv-core-dev, libopencv-imgproc-dev; tools/setup_debian.sh installs them).
find_path(OPENCV_INCLUDE opencv2/imgproc.hpp PATHS /usr/include/opencv4 REQUIRED)
find_library(OPENCV_CORE_LIB opencv_core REQUIRED)
find_library(OPENCV_IMGPROC_LIB opencv_imgproc REQUIRED)
target_include_directories(test_resize PRIVATE ${OPENCV_INCLUDE})
target_link_libraries(test_resize PRIVATE ${OPENCV_IMGPROC_LIB} ${OPENCV_CORE_LIB})
target_compile_definitions(test_resize PRIVATE EXOT_HAVE_OPENCV=1)

# Frame sources, video output and the CLI's video paths are checked against OpenCV itself:
# test videos are written with cv::VideoWriter when the build has OpenCV videoio.
foreach(name test_frame_source test_track_cli test_visualize)
  if(NOT TARGET ${name})
    continue()
  endif()
  target_include_directories(${name} PRIVATE ${OPENCV_INCLUDE})
  target_link_libraries(${name} PRIVATE ${OPENCV_IMGPROC_LIB} ${OPENCV_CORE_LIB})
  if(EXOT_HAVE_VIDEOIO)
    target_link_libraries(${name} PRIVATE ${OPENCV_VIDEOIO_LIB})
    target_compile_definitions(${name} PRIVATE EXOT_TEST_VIDEOIO=1)
  endif()
endforeach()

# The installed package: `cmake --install` into a temporary prefix, then examples/ built out of
# tree with find_package(ExotEngine) and run on data/demo_clip with the tiny model.
add_test(NAME install_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/api/test_install.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${EXOT_TESTDATA}/tiny.exot)
set_tests_properties(install_package PROPERTIES FIXTURES_REQUIRED tiny TIMEOUT 300)

# The static binary really is static and still tracks (only in an -DEXOT_STATIC=ON build).
if(EXOT_STATIC)
  add_test(NAME static_binary
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_static_binary.sh $<TARGET_FILE:exot> ${EXOT_TESTDATA}/tiny.exot
            ${CMAKE_SOURCE_DIR}/data/demo_clip)
  set_tests_properties(static_binary PROPERTIES FIXTURES_REQUIRED tiny TIMEOUT 300)
endif()

# The demo model's training code: its PyTorch model against the upstream reference (seed 1),
# and a toy-size run of tools/train_demo.py whose output the engine loads and tracks with.
exot_script_test(torch_model_parity torch_model_parity.sh ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA})
set_tests_properties(torch_model_parity PROPERTIES FIXTURES_REQUIRED seed1 SKIP_RETURN_CODE 77 TIMEOUT 300)
exot_script_test(train_demo_smoke train_demo_smoke.sh ${CMAKE_SOURCE_DIR} ${EXOT_TESTDATA}/train_smoke $<TARGET_FILE:exot>)
set_tests_properties(train_demo_smoke PROPERTIES TIMEOUT 600)
# tools/demo_scenes.py: annotated boxes against the drawn plate, every split, four frame sizes.
add_test(NAME demo_scenes_boxes COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/demo_scenes_check.py ${CMAKE_SOURCE_DIR})
set_tests_properties(demo_scenes_boxes PROPERTIES TIMEOUT 600)

# `exot trax` against a TraX client written from the protocol: boxes equal to `exot track`'s on
# data/demo_clip (file, memory and data images; stdin/stdout and TCP), malformed messages.
add_test(NAME trax_session
  COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_trax.py $<TARGET_FILE:exot>
          ${CMAKE_SOURCE_DIR}/models/exot-s.exot ${CMAKE_SOURCE_DIR}/data/demo_clip ${CMAKE_BINARY_DIR}/trax_session)
set_tests_properties(trax_session PROPERTIES TIMEOUT 300)

# Every option a command's parser accepts is explained in its --help; exot --help and --version.
add_test(NAME cli_help
  COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_help.py ${CMAKE_SOURCE_DIR} $<TARGET_FILE:exot> ${PROJECT_VERSION})

# A sharded evaluation on a real Slurm (tools/slurm/): a one-node cluster started and stopped by
# the test (Debian's slurm-wlm and munge; skipped with a message without them or without root):
# 4 shards and the merge over data/demo against a single-process run, and a shard cancelled
# mid-sequence, then resubmitted. About a minute; run alone (it starts daemons and fills both cores).
add_test(NAME slurm_eval_array
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/slurm_eval_array.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:exot>
          ${EXOT_TESTDATA})
set_tests_properties(slurm_eval_array PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# tools/setup_debian.sh's lists cover what the build, tests and tools use (--runtime: the
# engine's alone), and the README names them.
add_test(NAME setup_packages
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_setup_packages.sh ${CMAKE_SOURCE_DIR} ${SYSTEM_PYTHON})
set_tests_properties(setup_packages PROPERTIES TIMEOUT 300)
