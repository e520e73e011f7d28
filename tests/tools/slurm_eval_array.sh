#!/usr/bin/env bash
# The Slurm path of a sharded evaluation, on a real Slurm: a one-node cluster (slurmctld and
# slurmd on localhost, one node of 2 CPUs, its own munged with a key made here) started in a
# temporary folder and stopped at the end, whatever happens. Over data/demo with the demo model:
#   1. tools/slurm/submit_eval.sh 4 ...: the array of 4 shards and the merge job; the merged
#      summary equals a single-process run's (all but its speed line, a measurement) and every
#      per-sequence result file is byte-identical;
#   2. into a fresh folder: shard 1 is cancelled (scancel of that array index) while it tracks
#      its sequence, the merge job is then cancelled by Slurm (afterok cannot be met); the same
#      submission again resumes: the merged summary is again that of the single run;
#   3. the array numbered from 1 (--array=1-4) over the finished folder: task K+1 is shard K.
# Skipped (exit 77) with a message where Slurm or munge are not installed or not run as root.
# Usage: slurm_eval_array.sh SOURCE_DIR EXOT_BINARY WORK_DIR
set -euo pipefail
src=$(realpath "$1"); exot=$(realpath "$2"); work=$3
for cmd in slurmctld slurmd sbatch squeue scancel scontrol munged mungekey; do
  if ! command -v "$cmd" >/dev/null && ! [ -x "/usr/sbin/$cmd" ]; then
    echo "SKIPPED: '$cmd' not found: install Debian's slurm-wlm and munge (apt-get install slurm-wlm munge)"
    exit 77
  fi
done
if [ "$(id -u)" != 0 ]; then
  echo "SKIPPED: slurmd must run as root to start jobs"
  exit 77
fi
export PATH="$PATH:/usr/sbin"
mkdir -p "$work"
tmp=$(mktemp -d "$(realpath "$work")/slurm.XXXXXX")
start=$(date +%s)

# --- stop everything this test started, on every exit path ----------------------------------
stop_pid_file() {  # stop_pid_file FILE: TERM, then KILL after 10 s, the process it names
  local f=$1 pid
  [ -s "$f" ] || return 0
  pid=$(cat "$f")
  kill "$pid" 2>/dev/null || return 0
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
  local rc=$?
  set +e
  if [ -s "$tmp/slurmctld.pid" ]; then
    scancel --quiet --full $(squeue -h -o %A 2>/dev/null | sort -u) 2>/dev/null
    for _ in $(seq 100); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.1; done
  fi
  stop_pid_file "$tmp/slurmd.pid"
  stop_pid_file "$tmp/slurmctld.pid"
  stop_pid_file "$tmp/munged.pid"
  # Job steps or exot processes of ours still alive (their command lines name our folder).
  for pid in $(pgrep -f -- "$tmp" || true); do [ "$pid" != $$ ] && kill -9 "$pid" 2>/dev/null; done
  if [ $rc -ne 0 ]; then
    echo "--- slurmctld log (tail) ---"; tail -n 30 "$tmp/slurmctld.log" 2>/dev/null
    echo "--- slurmd log (tail) ---"; tail -n 30 "$tmp/slurmd.log" 2>/dev/null
    for f in "$tmp"/out*/slurm/*.log; do [ -f "$f" ] && { echo "--- $f ---"; tail -n 20 "$f"; }; done
  fi
  rm -rf "$tmp"
  echo "slurm test: $(( $(date +%s) - start )) s wall time, rc $rc"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; exit 1; }

# --- munge with a key of our own, on a socket of our own ------------------------------------
mkdir -p "$tmp/munge"
chmod 700 "$tmp/munge"
mungekey --create --keyfile="$tmp/munge/munge.key" --force
chmod 400 "$tmp/munge/munge.key"
munged --force --socket="$tmp/munge/munge.sock" --key-file="$tmp/munge/munge.key" \
       --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munge/munge.seed"
for _ in $(seq 50); do [ -S "$tmp/munge/munge.sock" ] && break; sleep 0.1; done
[ -S "$tmp/munge/munge.sock" ] || fail "munged did not start (see $tmp/munged.log)"

# --- a one-node cluster on free ports -------------------------------------------------------
read -r ctld_port slurmd_port < <(/usr/bin/python3 - <<'PY'
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
PY
)
host=$(hostname -s)
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=exottest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=5
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -f "$SLURM_CONF" -c
slurmd -f "$SLURM_CONF"
up=
for _ in $(seq 150); do
  if sinfo -h -o %T 2>/dev/null | grep -qx idle; then up=1; break; fi
  sleep 0.2
done
[ -n "$up" ] || fail "the Slurm node did not come up within 30 s"
echo "slurm up after $(( $(date +%s) - start )) s"

# --- helpers ----------------------------------------------------------------------------------
weights=$src/models/exot-s.exot
data=$src/data/demo
job_state() { scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
wait_gone() {  # wait_gone JOBID TIMEOUT_S: until no task of the job is pending or running
  local deadline=$(( $(date +%s) + $2 ))
  while squeue -h -j "$1" 2>/dev/null | grep -q .; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "job $1 still queued or running after $2 s"
    sleep 0.5
  done
}
submit() {  # submit OUT: prints "ARRAY_ID MERGE_ID"
  local line
  line=$(bash "$src/tools/slurm/submit_eval.sh" 4 "$exot" --weights "$weights" --dataset trek150 \
         --root "$data" --out "$1" --no-plots)
  echo "$line" >&2
  echo "$line" | sed -E 's/^array job ([0-9]+) .*merge job ([0-9]+).*/\1 \2/'
}
check_same_as_single() {  # check_same_as_single OUT
  local f
  [ -f "$1/summary.txt" ] || fail "$1/summary.txt was not written"
  diff <(grep -v '^speed:' "$tmp/single/summary.txt") <(grep -v '^speed:' "$1/summary.txt") \
    || fail "the merged summary of $1 differs from the single-process run"
  for f in "$tmp"/single/*.txt; do
    [ "$(basename "$f")" = summary.txt ] && continue
    cmp -s "$f" "$1/$(basename "$f")" || fail "$1/$(basename "$f") differs from the single-process run"
  done
}

# --- the single-process run to compare with -------------------------------------------------
"$exot" eval --weights "$weights" --dataset trek150 --root "$data" --out "$tmp/single" --no-plots \
  --threads 2 >"$tmp/single.log" 2>&1 || { cat "$tmp/single.log"; fail "the single-process run failed"; }

# --- 1. four shards and the merge -----------------------------------------------------------
read -r array merge < <(submit "$tmp/out1")
wait_gone "$array" 240
wait_gone "$merge" 120
[ "$(job_state "$merge")" = COMPLETED ] || fail "merge job $merge ended $(job_state "$merge")"
for k in 0 1 2 3; do
  grep -q "shard $k/4: tracked 1 sequences" "$tmp"/out1/slurm/shard-"${array}_$k".log \
    || fail "shard $k did not track its one sequence"
done
grep -q "merged 4 sequences" "$tmp"/out1/slurm/merge-"$merge".log || fail "the merge job did not merge 4 sequences"
check_same_as_single "$tmp/out1"
echo "1. 4 shards + merge: the summary of the single-process run ($(( $(date +%s) - start )) s)"

# --- 2. shard 1 cancelled while it tracks, then the same submission again ---------------------
read -r array merge < <(submit "$tmp/out2")
# Shard 1 is the one with the second sequence (all have 150 frames: by name).
seq1=belt-02-stone_onigiri
pid=
deadline=$(( $(date +%s) + 240 ))
while [ -z "$pid" ]; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "shard 1 never started"
  pid=$(pgrep -f -- "--out $tmp/out2 .*--shard 1/4" | head -n 1 || true)
  [ -n "$pid" ] || sleep 0.02
done
# Mid-sequence: once the process has read its weights (the fingerprint reads the file) and
# 10 frames' worth of its sequence, it is frozen, so the cancel lands before the sequence is
# done (Slurm sends SIGCONT with the SIGTERM of scancel); it must not have finished it.
need=$(( $(stat -c %s "$weights") + 10 * $(stat -c %s "$data/$seq1/img/000001.jpg") ))
while :; do
  read_bytes=$(awk '/^rchar:/ {print $2}' "/proc/$pid/io" 2>/dev/null || echo 0)
  [ "${read_bytes:-0}" -ge "$need" ] && break
  kill -0 "$pid" 2>/dev/null || fail "shard 1 ended before it could be cancelled"
  sleep 0.01
done
kill -STOP "$pid"
[ ! -e "$tmp/out2/${seq1}_scores.txt" ] || fail "shard 1 finished its sequence before it could be cancelled"
echo "shard 1 stopped after reading $read_bytes bytes (its weights and part of $seq1), then cancelled"
scancel "${array}_1"
wait_gone "$array" 240
wait_gone "$merge" 120
! kill -0 "$pid" 2>/dev/null || fail "the cancelled shard's process $pid is still alive"
[ ! -e "$tmp/out2/${seq1}_scores.txt" ] || fail "the cancelled shard left a result for $seq1"
[ "$(job_state "$merge")" != COMPLETED ] || fail "the merge ran although shard 1 was cancelled"
[ ! -e "$tmp/out2/summary.txt" ] || fail "a summary was written although shard 1 was cancelled"
echo "2a. shard 1 cancelled mid-sequence; merge job $merge ended $(job_state "$merge")"
read -r array merge < <(submit "$tmp/out2")
wait_gone "$array" 240
wait_gone "$merge" 120
[ "$(job_state "$merge")" = COMPLETED ] || fail "merge job $merge (after the resubmission) ended $(job_state "$merge")"
grep -q "shard 1/4: tracked 1 sequences" "$tmp"/out2/slurm/shard-"${array}_1".log || fail "shard 1 was not run again"
for k in 0 2 3; do
  grep -q "shard $k/4: tracked 0 sequences .*1 reused (--resume)" "$tmp"/out2/slurm/shard-"${array}_$k".log \
    || fail "shard $k did not keep its finished sequence"
done
check_same_as_single "$tmp/out2"
echo "2b. resubmitted: finished shards kept, shard 1 tracked again, the same summary ($(( $(date +%s) - start )) s)"

# --- 3. an array numbered from 1: task K+1 is shard K (eval_array.sbatch subtracts the first index)
id=$(sbatch --parsable --array=1-4 --output="$tmp/out1/slurm/one-based-%A_%a.log" "$src/tools/slurm/eval_array.sbatch" \
     "$exot" --weights "$weights" --dataset trek150 --root "$data" --out "$tmp/out1" --no-plots)
id=${id%%;*}
wait_gone "$id" 120
for k in 0 1 2 3; do
  grep -q "shard $k/4: tracked 0 sequences .*1 reused (--resume)" "$tmp/out1/slurm/one-based-${id}_$((k + 1)).log" \
    || fail "task $((k + 1)) of --array=1-4 was not shard $k/4 with its finished sequence"
done
echo "3. --array=1-4: task K+1 ran shard K/4 ($(( $(date +%s) - start )) s)"
echo "PASS"
