#!/usr/bin/env bash
# Sets up a fresh Debian machine, builds, and runs all tests (the README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup_debian.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DEXOT_BUILD_TESTS=ON >/dev/null
cmake --build build -j"$(nproc)"
cd build && ctest --output-on-failure --no-tests=error -j1
