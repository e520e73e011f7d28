#!/usr/bin/env bash
# tools/train_demo.py end to end at toy size (a few sequences and steps): data, both training
# stages, export and conversion (the default size, and --size m); the engine must load the result
# and track with it.
# Usage: train_demo_smoke.sh SOURCE_DIR OUT_DIR EXOT_BIN
set -euo pipefail
src=$1; out=$2; exot=$3
py=${EXOT_PYTHON:-/usr/bin/python3}
rm -rf "$out"
"$py" "$src/tools/train_demo.py" --out "$out" --sequences 4 --steps1 3 --steps2 3 --batch 4
"$exot" info "$out/exot-s.exot" | grep -q "exot-st (backbone" || { echo "exot info did not read the trained model" >&2; exit 1; }
"$exot" track --weights "$out/exot-s.exot" --frames "$src/data/demo/belt-01-yellow_bowl" --max-frames 5 \
  --out "$out/results.tsv" --quiet
test "$(wc -l < "$out/results.tsv")" -eq 6 || { echo "expected a header and 5 rows in results.tsv" >&2; exit 1; }
# stage 2 and the export again from the stage-1 checkpoint the run left
"$py" "$src/tools/train_demo.py" --out "$out/from_stage1" --sequences 4 --steps1 3 --steps2 3 --batch 4 \
  --from-stage1 "$out/stage1.pth" > "$out/from_stage1.log"
grep -q "stage 1 skipped: loaded .* (after 3 steps)" "$out/from_stage1.log" \
  || { echo "--from-stage1 did not load the stage-1 checkpoint" >&2; exit 1; }
"$exot" info "$out/from_stage1/exot-s.exot" | grep -q "exot-st (backbone" || { echo "exot info did not read the model trained from the stage-1 checkpoint" >&2; exit 1; }
# stage 2 only, from the trained file's weights
"$py" "$src/tools/train_demo.py" --out "$out/init_exot" --sequences 4 --steps2 3 --batch 4 \
  --init-exot "$out/exot-s.exot" > "$out/init_exot.log"
grep -q "stage 1 skipped: trunk and heads from" "$out/init_exot.log" \
  || { echo "--init-exot did not load the model file" >&2; exit 1; }
"$exot" info "$out/init_exot/exot-s.exot" | grep -q "exot-st (backbone" || { echo "exot info did not read the model trained from --init-exot" >&2; exit 1; }
# a larger --size preset: the engine takes its shape from the file's config alone
"$py" "$src/tools/train_demo.py" --out "$out/size_m" --size m --sequences 4 --steps1 3 --steps2 3 --batch 4 \
  > "$out/size_m.log"
"$exot" info "$out/size_m/exot-m.exot" | grep -q "blocks 2,2,2, width 24" \
  || { echo "exot info did not read the --size m model's backbone" >&2; exit 1; }
"$exot" info "$out/size_m/exot-m.exot" | grep -q "hidden 96, 4 heads, ffn 384, 3 encoder + 1 decoder layers" \
  || { echo "exot info did not read the --size m model's transformer" >&2; exit 1; }
"$exot" track --weights "$out/size_m/exot-m.exot" --frames "$src/data/demo/belt-01-yellow_bowl" --max-frames 5 \
  --out "$out/size_m/results.tsv" --quiet
test "$(wc -l < "$out/size_m/results.tsv")" -eq 6 || { echo "expected a header and 5 rows from the --size m model" >&2; exit 1; }
# its checkpoint exported as another size (whose heads count the tensors do not tell) is refused
if "$py" "$src/tools/train_demo.py" --out "$out/size_m_as_s" --from-checkpoint "$out/size_m/exot-m.pth.tar" \
    2> "$out/size_m_as_s.err"; then
  echo "--from-checkpoint accepted an m checkpoint as --size s" >&2; exit 1
fi
grep -q "has backbone width 24, hidden 96; --size s is width 16, hidden 64" "$out/size_m_as_s.err" \
  || { echo "--from-checkpoint with the wrong --size did not say why it stopped" >&2; exit 1; }
echo "train_demo smoke run ok"
