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
# The OOD-head variants of the tiny model (the head inputs and head types the engine runs):
# testdata/tiny-INPUT-TYPE.exot; hs has no reduceNet, cls holds obj_cls.* (the upstream layouts).
for v in enc_feat-ori sim_feat-ori hs-ori backbone-cos backbone-euc backbone-cls sim_feat-cos sim_feat-euc enc_feat-cls; do
  head_abs=${v%-*}; odin_type=${v#*-}
  exot=$out/tiny-$v.exot
  if [ -f "$exot" ] && [ "$exot" -nt "$src/tools/convert_weights.py" ] && [ "$exot" -nt "$src/tools/exot_arch.py" ] &&
     [ "$exot" -nt "$src/tools/make_seeded_checkpoint.py" ]; then continue; fi
  "$py" "$src/tools/make_seeded_checkpoint.py" --seed 3 -o "$out/tiny-$v.pth.tar" "${arch[@]}" \
    --set ood_head_input=$head_abs --set ood_head_type=$odin_type
  "$py" "$src/tools/convert_weights.py" "$out/tiny-$v.pth.tar" -o "$out/tiny-$v.exot" --num-heads 4 --quiet \
    --head-abs "$head_abs" --odin-type "$odin_type"
done
echo "tiny variant checkpoints ready: $out/tiny-*.exot"
