#!/usr/bin/env bash
# tools/exot_torch.py (the model tools/train_demo.py trains) against the upstream reference
# tensors, on the seed-1 checkpoint the make_seed1_weights test wrote.
# Usage: torch_model_parity.sh SOURCE_DIR TESTDATA_DIR
set -euo pipefail
src=$1; data=$2
fx=${EXOT_FIXTURES:-$src/../shared/fixtures}
py=${EXOT_PYTHON:-/usr/bin/python3}
. "$(dirname "$0")/skip_without_fixtures.sh" "$fx/clip_a"
"$py" "$src/tools/check_torch_model.py" --fixtures "$fx" --checkpoint "$data/seed1.pth.tar"
