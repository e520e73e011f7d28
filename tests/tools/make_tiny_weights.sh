#!/usr/bin/env bash
# Test setup: a tiny EXOT-ST (same block types, a fraction of the width) with seeded weights,
# written by our own generator and converter: testdata/tiny.pth.tar and testdata/tiny.exot.
# Usage: make_tiny_weights.sh SOURCE_DIR OUT_DIR
set -euo pipefail
src=$1; out=$2
py=${EXOT_PYTHON:-/usr/bin/python3}
mkdir -p "$out"
arch=(--set backbone_layers=1,1,1 --set backbone_width=8 --set hidden_dim=32 --set ffn_dim=64
      --set enc_layers=1 --set dec_layers=1 --set corner_channels=16,8,8,8 --set ood_classes=5
      --set ood_reduce_dim=16 --set ood_mlp_dims=16,16)
"$py" "$src/tools/make_seeded_checkpoint.py" --seed 3 -o "$out/tiny.pth.tar" "${arch[@]}"
"$py" "$src/tools/convert_weights.py" "$out/tiny.pth.tar" -o "$out/tiny.exot" --num-heads 4 --quiet
echo "tiny checkpoint ready: $out/tiny.exot"
