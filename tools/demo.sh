#!/usr/bin/env bash
# The README's main command: set up, build, make a seeded EXOT-ST50 checkpoint with the
# project's own tools (once), convert it, and run the main job on it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup_debian.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target exot
mkdir -p build/models
if [ ! -f build/models/exot-st50-seed1.exot ]; then
  /usr/bin/python3 tools/make_seeded_checkpoint.py --seed 1 -o build/models/exot-st50-seed1.pth.tar
  /usr/bin/python3 tools/convert_weights.py build/models/exot-st50-seed1.pth.tar -o build/models/exot-st50-seed1.exot
fi
build/exot info --cpu
build/exot info build/models/exot-st50-seed1.exot
