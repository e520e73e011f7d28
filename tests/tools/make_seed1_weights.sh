#!/usr/bin/env bash
# Test setup: the seed-1 checkpoint of the fixtures' generator, converted with our converter.
# Usage: make_seed1_weights.sh SOURCE_DIR OUT_DIR
set -euo pipefail
out=$2
. "$(dirname "$0")/checkpoint_cache.sh" "$1"
. "$(dirname "$0")/skip_without_fixtures.sh" "$fx/gen_weights.py"
mkdir -p "$out"
seeded_checkpoint exot_st50_params.tsv "$out/seed1.pth.tar"
converted "$out/seed1.pth.tar" "$out/seed1.exot"
echo "seed-1 checkpoint ready: $out/seed1.exot"
