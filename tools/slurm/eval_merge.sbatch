#!/usr/bin/env bash
# The report of a sharded `exot eval` (README, "Evaluation on a cluster"), submitted with
# --dependency=afterok:<array job> so it runs once every shard has finished:
#
#   sbatch --dependency=afterok:JOBID --kill-on-invalid-dep=yes tools/slurm/eval_merge.sbatch \
#          EXOT_BINARY --weights W.exot --dataset trek150 --root DIR --out OUT [other options]
#
# It takes the same arguments as eval_array.sbatch and runs `exot eval --merge OUT` with them
# (--out OUT becomes --merge OUT; --jobs, --threads and --resume, which only concern tracking,
# are left out), which checks that every sequence is there and that all were made with the
# same weights and settings before it writes OUT/summary.txt, the plots and --json.
#SBATCH --job-name=exot-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "eval_merge.sbatch: usage: sbatch $0 EXOT_BINARY EVAL_OPTIONS..." >&2
  exit 2
fi
exot=$1
shift
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) args+=(--merge "$2"); shift 2 ;;
    --jobs|--threads) shift 2 ;;
    --resume) shift ;;
    *) args+=("$1"); shift ;;
  esac
done
exec "$exot" eval "${args[@]}"
