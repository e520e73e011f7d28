#!/usr/bin/env bash
# The README's main command: set up, build, make a seeded EXOT-ST50 checkpoint with the
# project's own tools (once), convert it, and track the bundled demo clip with it.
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
build/exot info build/models/exot-st50-seed1.exot
build/exot track --weights build/models/exot-st50-seed1.exot --frames data/demo_clip --out build/demo_results.tsv
echo "per-frame results: build/demo_results.tsv (seeded weights: the numbers check the pipeline and speed, not tracking)"
