#!/usr/bin/env bash
# Test setup: the seed-1 checkpoint of the fixtures' generator, converted with our converter.
# Usage: make_seed1_weights.sh SOURCE_DIR OUT_DIR
set -euo pipefail
src=$1; out=$2
fx=${EXOT_FIXTURES:-$src/../shared/fixtures}
py=${EXOT_PYTHON:-/usr/bin/python3}
. "$(dirname "$0")/skip_without_fixtures.sh" "$fx/gen_weights.py"
mkdir -p "$out"
if [ ! -f "$out/seed1.pth.tar" ]; then
  "$py" "$fx/gen_weights.py" --manifest "$fx/exot_st50_params.tsv" --seed 1 --out "$out/seed1.pth.tar.tmp"
  mv "$out/seed1.pth.tar.tmp" "$out/seed1.pth.tar"
fi
if [ ! -f "$out/seed1.exot" ] || [ "$src/tools/convert_weights.py" -nt "$out/seed1.exot" ]; then
  "$py" "$src/tools/convert_weights.py" "$out/seed1.pth.tar" -o "$out/seed1.exot.tmp" --quiet
  mv "$out/seed1.exot.tmp" "$out/seed1.exot"
fi
echo "seed-1 checkpoint ready: $out/seed1.exot"
