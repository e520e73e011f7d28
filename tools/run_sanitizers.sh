#!/usr/bin/env bash
# Builds the project with -DEXOT_SANITIZE=ON (AddressSanitizer + UndefinedBehaviorSanitizer,
# UB aborts) in its own build directory and runs the test suite there -- unit tests, the
# converter round trip and the parity tests against the fixtures -- with the sanitizers
# halting on the first report. Prints the build and test times.
#   SAN_BUILD         build directory (default build-asan)
#   SAN_JOBS          build parallelism (default 2)
#   SAN_TESTS         ctest -R regex (default: every test)
#   SAN_EXCLUDE       ctest -E regex (default: the tests whose work is Python only -- the
#                     converter round trip, the PyTorch model parity and the training smoke
#                     run; the normal test run covers them, the sanitizers see nothing there)
#   EXOT_SOAK_FRAMES  frames of the soak test (default here 2000: the sanitized engine is slower)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SAN_BUILD:-build-asan}
jobs=${SAN_JOBS:-2}
start=$(date +%s)
# clang (Debian's, installed by setup_debian.sh for the fuzzers): it compiles the sanitized
# tree several times faster than GCC at -O3, and its UBSan also checks pointer arithmetic on
# null (a bug it found in gemm.cpp). CMakeLists.txt builds EXOT_SANITIZE trees at -O1 -g.
cc=${SAN_CC:-clang}; cxx=${SAN_CXX:-clang++}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DEXOT_SANITIZE=ON -DEXOT_BUILD_EXAMPLES=OFF \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
# A failed build fails the script (the log keeps the details); only errors are printed.
if ! cmake --build "$build" -j"$jobs" >"$build/build.log" 2>&1; then
  grep -E -m20 'error' "$build/build.log" || tail -20 "$build/build.log"
  echo "sanitizer build failed; see $build/build.log"
  exit 1
fi
built=$(date +%s)
echo "sanitizer build: $(( built - start )) s ($build)"

export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(pwd)/tools/lsan_suppressions.txt:print_suppressions=0}
export EXOT_SOAK_FRAMES=${EXOT_SOAK_FRAMES:-2000}
set +e
# slurm_eval_array runs the same eval code as test_eval_shards_cli, through Slurm daemons: once, in tools/test.sh.
# fixture_variants replays 8 full-size ST50 variants frame by frame (386 s under ASan here); the
# same heads and gradients run here in test_variants_cli (tiny models of every variant),
# test_ood_gradient and fixture_replay.
# install_package compiles a consumer with plain `g++ $(pkg-config ...)`, which cannot link the
# sanitizer-instrumented library; it runs in tools/test.sh.
exclude=${SAN_EXCLUDE-^(convert_roundtrip|torch_model_parity|train_demo_smoke|slurm_eval_array|fixture_variants|install_package)$}
(cd "$build" && ctest --output-on-failure -j1 ${SAN_TESTS:+-R "$SAN_TESTS"} ${exclude:+-E "$exclude"})
rc=$?
set -e
echo "sanitizer tests: $(( $(date +%s) - built )) s, exit $rc"
exit $rc
