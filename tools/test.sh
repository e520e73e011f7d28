#!/usr/bin/env bash
# Sets up a fresh Debian machine, builds, and runs all tests (the README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup_debian.sh --tests
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
cd build && ctest --output-on-failure -j1
