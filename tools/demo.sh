#!/usr/bin/env bash
# The README's main command: set up, build, and run the bundled demo model (models/exot-s.exot,
# trained by tools/train_demo.py) on the bundled held-out belt sequences (data/demo/):
#   1. track one sequence, writing the per-frame table, the annotated frames and the exit plot;
#   2. evaluate all of them (box success, normalised precision, exit AUROC/FPR, ODIN vs the
#      STARK-style confidence exit).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup_debian.sh --runtime
# The tests need packages the demo does not (doctest, ...: tools/test.sh installs them); without
# them build/ is configured without its tests (tools/test.sh turns them on).
tests=ON
[ -f /usr/include/doctest/doctest.h ] || tests=OFF
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DEXOT_BUILD_TESTS=$tests >/dev/null
cmake --build build -j"$(nproc)" --target exot
out=build/demo
seq=data/demo/belt-01-yellow_bowl
mkdir -p "$out"
build/exot info models/exot-s.exot
build/exot track --weights models/exot-s.exot --frames "$seq" --out "$out/results.tsv" --visualize "$out/frames"
build/exot eval --weights models/exot-s.exot --dataset trek150 --root data/demo --out "$out/eval" --json "$out/eval.json"
echo
echo "per-frame table: $out/results.tsv"
echo "annotated frames: $out/frames/frame_*.png (green box = on target, red = exit flagged, yellow = ground truth)"
echo "exit plot: $out/frames/exit_plot.png; evaluation: $out/eval/summary.txt, plots in $out/eval/plots/"
