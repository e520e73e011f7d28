#!/usr/bin/env bash
# One shard of `exot eval` per task of a Slurm array job (README, "Evaluation on a cluster").
#
#   sbatch --array=0-$((N-1)) tools/slurm/eval_array.sbatch EXOT_BINARY --weights W.exot \
#          --dataset trek150 --root DIR --out OUT [other exot eval options]
#
# Task K of N runs `exot eval ... --shard K/N --resume`: K = SLURM_ARRAY_TASK_ID minus the
# array's first index, so --array=0-(N-1) and --array=1-N both work (the array must be one
# contiguous range, no step). --resume keeps the sequences a task finished before it died, so a
# failed or cancelled array is repaired by submitting it again. tools/slurm/submit_eval.sh
# submits this and the dependent merge job in one go.
#SBATCH --job-name=exot-eval
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "eval_array.sbatch: submit as an array job: sbatch --array=0-(N-1) $0 EXOT_BINARY EVAL_OPTIONS..." >&2
  exit 2
fi
exot=$1
shift
count=${SLURM_ARRAY_TASK_COUNT:?}
first=${SLURM_ARRAY_TASK_MIN:?}
last=${SLURM_ARRAY_TASK_MAX:?}
if [ $((last - first + 1)) -ne "$count" ]; then
  echo "eval_array.sbatch: the array must be one contiguous range (got ${first}-${last} with $count tasks)" >&2
  exit 2
fi
shard=$((SLURM_ARRAY_TASK_ID - first))
echo "exot eval shard $shard/$count on $(hostname) (job ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID})"
exec "$exot" eval "$@" --shard "$shard/$count" --resume --threads "${SLURM_CPUS_PER_TASK:-2}"
