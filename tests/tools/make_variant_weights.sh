#!/usr/bin/env bash
# Test setup: one converted checkpoint per OOD-head variant of the fixtures' variants.tsv that
# has reference data, OUT_DIR/variants/VARIANT.exot, from the fixtures' gen_weights.py (seed 1,
# the variant's manifest) and our converter with the variant's --head-abs / --odin-type. The
# default manifest's checkpoint is make_seed1_weights' seed1.pth.tar. Also writes hs-ori.pth.tar
# (upstream's unusable hs head), which the converter tests expect to be refused.
# Usage: make_variant_weights.sh SOURCE_DIR OUT_DIR
set -euo pipefail
src=$1; out=$2
fx=${EXOT_FIXTURES:-$src/../shared/fixtures}
py=${EXOT_PYTHON:-/usr/bin/python3}
. "$(dirname "$0")/skip_without_fixtures.sh" "$fx/variants/variants.tsv"
mkdir -p "$out/variants"

# checkpoint_for MANIFEST: the seed-1 checkpoint of a manifest (relative to $fx), generated once.
checkpoint_for() {
  local manifest=$1 pth
  if [ "$manifest" = exot_st50_params.tsv ]; then pth=$out/seed1.pth.tar
  else pth=$out/variants/$(basename "$(dirname "$manifest")").pth.tar; fi
  if [ ! -f "$pth" ]; then
    "$py" "$fx/gen_weights.py" --manifest "$fx/$manifest" --seed 1 --out "$pth.tmp" >&2
    mv "$pth.tmp" "$pth"
  fi
  echo "$pth"
}

[ -f "$out/seed1.pth.tar" ] || { echo "seed1.pth.tar missing (make_seed1_weights runs first)" >&2; exit 1; }
checkpoint_for variants/hs-ori/params.tsv >/dev/null
while IFS=$'\t' read -r variant head_abs odin_type head_class kind manifest data; do
  [ "$variant" = variant ] && continue   # header
  [ "$data" = - ] && continue            # upstream cannot run it: no reference data
  pth=$(checkpoint_for "$manifest")
  exot=$out/variants/$variant.exot
  if [ ! -f "$exot" ] || [ "$src/tools/convert_weights.py" -nt "$exot" ] || [ "$src/tools/exot_arch.py" -nt "$exot" ]; then
    "$py" "$src/tools/convert_weights.py" "$pth" -o "$exot.tmp" --head-abs "$head_abs" --odin-type "$odin_type" --quiet
    mv "$exot.tmp" "$exot"
  fi
  echo "$variant ($head_abs / $odin_type, $head_class): $exot"
done < "$fx/variants/variants.tsv"
