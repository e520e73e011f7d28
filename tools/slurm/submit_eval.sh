#!/usr/bin/env bash
# Submits a sharded `exot eval` to Slurm: an array job of N shards (eval_array.sbatch, two
# CPUs per task) and the merge job that waits for all of them (eval_merge.sbatch,
# --dependency=afterok, cancelled by Slurm if a shard fails). Prints the two job ids.
#
#   tools/slurm/submit_eval.sh N EXOT_BINARY --weights W.exot --dataset trek150 --root DIR \
#                              --out OUT [other exot eval options] [-- SBATCH_OPTIONS...]
#
# Options after `--` go to both sbatch calls (e.g. --partition=cpu --time=04:00:00). Slurm's
# logs go to OUT/slurm/. After a failed or cancelled shard, run the same command again:
# every shard resumes (--resume keeps the finished sequences) and a new merge job follows.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -lt 3 ] || ! [[ $1 =~ ^[0-9]+$ ]] || [ "$1" -lt 1 ]; then
  echo "usage: $0 N EXOT_BINARY EVAL_OPTIONS... [-- SBATCH_OPTIONS...]" >&2
  exit 2
fi
n=$1
exot=$(realpath "$2")
shift 2
eval_args=()
sbatch_args=()
out=
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then
    shift
    sbatch_args=("$@")
    break
  fi
  [ "$1" = "--out" ] && [ $# -ge 2 ] && out=$2
  eval_args+=("$1")
  shift
done
if [ -z "$out" ]; then
  echo "$0: the exot eval options need --out OUT" >&2
  exit 2
fi
mkdir -p "$out/slurm"
array=$(sbatch --parsable --array=0-$((n - 1)) --output="$out/slurm/shard-%A_%a.log" "${sbatch_args[@]}" \
        "$here/eval_array.sbatch" "$exot" "${eval_args[@]}")
array=${array%%;*}
merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
        --output="$out/slurm/merge-%j.log" "${sbatch_args[@]}" "$here/eval_merge.sbatch" "$exot" "${eval_args[@]}")
merge=${merge%%;*}
echo "array job $array ($n shards), merge job $merge; logs in $out/slurm/"
