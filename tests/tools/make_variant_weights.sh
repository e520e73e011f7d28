#!/usr/bin/env bash
# Test setup: one converted checkpoint per OOD-head variant of the fixtures' variants.tsv that
# has reference data, OUT_DIR/variants/VARIANT.exot, from the fixtures' gen_weights.py (seed 1,
# the variant's manifest) and our converter with the variant's --head-abs / --odin-type. The
# default manifest's checkpoint is make_seed1_weights' seed1.pth.tar. Also writes hs-ori.pth.tar
# (upstream's unusable hs head), which the converter tests expect to be refused.
# Usage: make_variant_weights.sh SOURCE_DIR OUT_DIR
set -euo pipefail
out=$2
. "$(dirname "$0")/checkpoint_cache.sh" "$1"
. "$(dirname "$0")/skip_without_fixtures.sh" "$fx/variants/variants.tsv"
mkdir -p "$out/variants"

# checkpoint_of MANIFEST: where the seed-1 checkpoint of a manifest lives.
checkpoint_of() {
  if [ "$1" = exot_st50_params.tsv ]; then echo "$out/seed1.pth.tar"
  else echo "$out/variants/$(basename "$(dirname "$1")").pth.tar"; fi
}

[ -f "$out/seed1.pth.tar" ] || { echo "seed1.pth.tar missing (make_seed1_weights runs first)" >&2; exit 1; }
seeded_checkpoint variants/hs-ori/params.tsv "$(checkpoint_of variants/hs-ori/params.tsv)"
while IFS=$'\t' read -r variant head_abs odin_type head_class kind manifest data; do
  [ "$variant" = variant ] && continue   # header
  [ "$data" = - ] && continue            # upstream cannot run it: no reference data
  pth=$(checkpoint_of "$manifest")
  seeded_checkpoint "$manifest" "$pth"
  converted "$pth" "$out/variants/$variant.exot" --head-abs "$head_abs" --odin-type "$odin_type"
  echo "$variant ($head_abs / $odin_type, $head_class): $out/variants/$variant.exot"
done < "$fx/variants/variants.tsv"
