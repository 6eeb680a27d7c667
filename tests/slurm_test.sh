#!/usr/bin/env bash
# tools/slurm/experiment.sbatch on a real one-node SLURM cluster started here (munged,
# slurmctld and slurmd on localhost, everything under a temporary directory): a job array
# over the tiny grid, one array task cancelled mid-run with scancel and resubmitted; the
# merge must equal a sequential run byte for byte. Exit 77 (ctest: skipped) with the
# reason only where SLURM cannot start.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
alcal=$(realpath "${1:?usage: slurm_test.sh path/to/alcal}")
skip() { echo "slurm test skipped: $*"; exit 77; }
for tool in munged slurmctld slurmd sbatch squeue scancel sinfo; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (tools/install-deps installs slurm-wlm and munge)"
done
[ "$(id -u)" -eq 0 ] || skip "slurmd must run as root"

tmp=$(mktemp -d /tmp/alcal-slurm.XXXXXX)
chmod 755 "$tmp"
# stop_cluster DIR: ends every process this test started for the cluster under DIR: the
# daemons (by their pid files) and whatever slurmd started (slurmstepd, the job steps),
# found by the SLURM_CONF=DIR/slurm.conf in their environment; TERM, then KILL.
stop_cluster() {
  local dir=$1 signal pids env pid
  for signal in TERM KILL; do
    pids=$(cat "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid 2>/dev/null)
    for env in $(grep -lzxF "SLURM_CONF=$dir/slurm.conf" /proc/[0-9]*/environ 2>/dev/null); do
      pid=${env#/proc/} pid=${pid%/environ}
      [ "$pid" = $$ ] || [ "$pid" = "$BASHPID" ] || pids+=" $pid"
    done
    [ -n "${pids// /}" ] || return 0
    kill -"$signal" $pids 2>/dev/null
    [ "$signal" = TERM ] && sleep 1
  done
}
cleanup() {
  status=$?
  trap - EXIT INT TERM
  [ -n "${watchdog:-}" ] && kill "$watchdog" 2>/dev/null
  stop_cluster "$tmp"
  if [ $status -ne 0 ] && [ $status -ne 77 ]; then
    for f in "$tmp"/*.log "$tmp"/jobs/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }; done
  fi
  rm -rf "$tmp"
  exit $status
}
# Interrupted or terminated (ctest's timeout, ^C), the test still stops its cluster.
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
# A SIGKILL runs no trap: a watchdog outside this process tree (setsid, reparented to
# init, its output detached so ctest does not wait for it) stops the cluster once this
# shell is gone.
watchdog=$( (env -u SLURM_CONF setsid bash -c "$(declare -f stop_cluster)
  while kill -0 $$ 2>/dev/null; do sleep 1; done
  stop_cluster '$tmp'
  rm -rf '$tmp'" </dev/null >/dev/null 2>&1 & echo $!))
fail() { echo "slurm test FAILED: $*"; exit 1; }

# munge: a private key and socket.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/jobs"
head -c 1024 /dev/urandom >"$tmp/munge/key"
chmod 400 "$tmp/munge/key"
chmod 700 "$tmp/munge"
munged --key-file="$tmp/munge/key" --socket="$tmp/munge/munge.socket" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge/seed" --force >/dev/null 2>&1 ||
  skip "munged does not start ($(tail -n 1 "$tmp/munged.log" 2>/dev/null))"

# Ports of our own, away from a system SLURM and from parallel runs of this test.
port=$((20000 + $$ % 20000))
host=$(hostname -s)
cat >"$tmp/slurm.conf" <<CONF
ClusterName=alcaltest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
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
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
ReturnToService=2
KillWait=2
MinJobAge=2
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=4000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -f "$SLURM_CONF" -i >/dev/null 2>&1 || skip "slurmctld does not start ($(tail -n 1 "$tmp/slurmctld.log" 2>/dev/null))"
slurmd -f "$SLURM_CONF" >/dev/null 2>&1 || skip "slurmd does not start ($(tail -n 1 "$tmp/slurmd.log" 2>/dev/null))"
for _ in $(seq 1 60); do
  sinfo -h -N -o %t 2>/dev/null | grep -Eq '^(idle|mix|alloc)' && break
  sleep 0.5
done
sinfo -h -N -o %t 2>/dev/null | grep -Eq '^(idle|mix|alloc)' || skip "the node did not come up: $(sinfo -h -N -o '%t %E' 2>&1 | head -n 1)"
echo "slurm test: one-node cluster up on $host (ports $port, $((port + 1)))"

# The tiny grid with 6 repetitions (48 cells, 12 a task): tasks run long enough to be
# cancelled between cells.
sed 's/^repetitions = 2$/repetitions = 6/' "$root/data/tiny_grid.toml" >"$tmp/grid.toml"
grep -q '^repetitions = 6$' "$tmp/grid.toml" || fail "data/tiny_grid.toml no longer sets repetitions = 2"
cells=48
# The reference: one sequential run. In the background with `wait`: a trapped signal
# interrupts `wait` at once but waits for a foreground command to finish (the run then
# ends in stop_cluster, which finds it by its SLURM_CONF).
"$alcal" experiment --config "$tmp/grid.toml" --out "$tmp/seq" >"$tmp/seq.log" 2>&1 &
wait $! || fail "sequential run"
"$alcal" merge "$tmp/seq" >>"$tmp/seq.log" 2>&1 || fail "sequential merge"

shards=4
out=$tmp/array
submit() {  # submit ARRAY-SPEC: prints the job id
  (cd "$root" && GRID=$tmp/grid.toml OUT=$out ALCAL_BIN=$alcal SHARDS=$shards \
    sbatch --parsable --array="$1" --cpus-per-task=1 --mem=500M --output="$tmp/jobs/alcal-%A_%a.log" \
    tools/slurm/experiment.sbatch) | cut -d';' -f1
}
wait_for_job() {  # until nothing of job $1 is queued or running
  for _ in $(seq 1 240); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "job $1 still in the queue after 120 s: $(squeue -j "$1" 2>&1)"
}
job=$(submit 1-$shards) || fail "sbatch"
[ -n "$job" ] || fail "sbatch printed no job id"
# Cancel task 2 once it has finished its first cell.
victim=${job}_2 log=$tmp/jobs/alcal-${job}_2.log
for _ in $(seq 1 1200); do
  grep -q '^\[1/' "$log" 2>/dev/null && break
  sleep 0.05
done
grep -q '^\[1/' "$log" 2>/dev/null || fail "array task $victim never finished a cell"
scancel "$victim" || fail "scancel $victim"
wait_for_job "$job"
grep -q "^shard 2/$shards:" "$log" && fail "task $victim finished all its cells before scancel took effect"
finished=$(ls "$out"/cells/ | grep -c -v -e timing -e '\.tmp\.')
echo "slurm test: task $victim cancelled after $(grep -c '^\[' "$log") of its cells; $finished of $cells cells finished"
[ "$finished" -lt "$cells" ] || fail "every cell finished although task $victim was cancelled"
# Resubmit the cancelled task alone: shard 2 of 4 again.
again=$(submit 2) || fail "resubmit"
wait_for_job "$again"
"$alcal" merge "$out" >"$tmp/merge.log" 2>&1 || fail "merge"
grep -q "merged $cells of $cells cells" "$tmp/merge.log" || fail "merge did not find every cell: $(cat "$tmp/merge.log")"
cmp "$tmp/seq/summary.csv" "$out/summary.csv" || fail "summary.csv differs from the sequential run"
cmp "$tmp/seq/results.csv" "$out/results.csv" || fail "results.csv differs from the sequential run"
echo "slurm test: array of $shards tasks, one cancelled and resubmitted, merges to the sequential summary"
