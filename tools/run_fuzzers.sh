#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang, instrumented with
# -fsanitize=fuzzer,address,undefined (the whole engine, not only the harnesses), in their own
# build directory, then runs each for a bounded time from its seed corpus and prints how many
# inputs it executed. A crash, leak or sanitizer report fails the script; the input that
# caused it is left in $BUILD/artifacts/ (turn it into a corpus file and a unit test).
#   FUZZ_SECONDS  seconds per fuzzer (default 60)
#   FUZZ_BUILD    build directory (default build-fuzz)
#   FUZZ_JOBS     build parallelism (default 2)
# Needs Debian's clang, libclang-rt-14-dev and llvm (tools/setup_debian.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${FUZZ_SECONDS:-60}
build=${FUZZ_BUILD:-build-fuzz}
jobs=${FUZZ_JOBS:-2}
case "$build" in /*) ;; *) build="$root/$build" ;; esac

flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
flags+=" -fsanitize-ignorelist=$root/tests/fuzz/ubsan_ignore.txt"  # one known, harmless stb report
start=$(date +%s)
CC=clang CXX=clang++ cmake -S tests/fuzz -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" >/dev/null
if ! cmake --build "$build" -j"$jobs" --target fuzz_weights_reader fuzz_image_decode >"$build/build.log" 2>&1; then
  grep -E -m20 'error' "$build/build.log" || tail -20 "$build/build.log"
  echo "fuzzer build failed; see $build/build.log"
  exit 1
fi
echo "fuzzers built in $(( $(date +%s) - start )) s ($build)"

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
mkdir -p "$build/artifacts"
status=0
for target in weights_reader:corpus_weights image_decode:corpus_images; do
  name=fuzz_${target%%:*}
  seeds=$root/tests/fuzz/${target#*:}
  work=$build/corpus/${target#*:}   # new inputs go here, never into the repository's seeds
  mkdir -p "$work"
  log=$build/$name.log
  set +e
  "$build/$name" "$work" "$seeds" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/$name-" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' "$log" | tail -1)
  if [ "$rc" -ne 0 ]; then
    echo "$name: FAILED (exit $rc) after ${execs:-?} executions; see $log and $build/artifacts/"
    grep -m5 -E 'ERROR|runtime error|SUMMARY' "$log" || true
    status=1
  else
    echo "$name: ${seconds} s, ${execs:-?} executions (${rate:-?}/s), coverage ${cov:-?} edges, no crash"
  fi
done
exit $status
