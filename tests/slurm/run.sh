#!/usr/bin/env bash
# The cluster path, end to end: docs/analysis.md's Slurm example on a single-node Slurm cluster
# this script sets up itself. It installs Debian's slurm-wlm and munge (apt-get) when they are
# missing, writes its own munge key and slurm.conf (slurmctld and slurmd on 127.0.0.1, no
# cgroups: proctrack/linuxproc, select/cons_tres), starts the daemons, submits a small sharded
# sweep as `sbatch --array`, waits for it (bounded), merges the shards with `shellfrag analyze`
# and checks the merged result. Every daemon it started is stopped on exit. Where the packages
# cannot be installed (not root, no apt-get, no network) it says so and skips (exit 0).
# Prints "N passed, N failed"; exit status 1 on failure. SHELLFRAG_BIN=path skips the build;
# SLURM_TEST_TIMEOUT (seconds, default 300) bounds the wait for the jobs.
set -uo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
# shellcheck source=../suite.sh
. "$HERE/../suite.sh"
TIMEOUT="${SLURM_TEST_TIMEOUT:-300}"

skip() {
  echo "SKIP the Slurm suite: $1"
  echo "0 passed, 0 failed (skipped)"
  exit 0
}

# --- The packages ---------------------------------------------------------------------------
have_slurm() { command -v slurmctld && command -v slurmd && command -v sbatch && command -v munged; } >/dev/null 2>&1
if ! have_slurm; then
  [ "$(id -u)" -eq 0 ] || skip "slurm-wlm/munge are not installed and this is not root (apt-get needs root)"
  command -v apt-get >/dev/null || skip "slurm-wlm/munge are not installed and there is no apt-get"
  echo "installing slurm-wlm and munge (apt-get)"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge; } >/tmp/shellfrag-slurm-apt.log 2>&1; then
    skip "apt-get install slurm-wlm munge failed (log: /tmp/shellfrag-slurm-apt.log)"
  fi
  have_slurm || skip "slurm-wlm/munge installed but slurmctld/slurmd/sbatch/munged are not on PATH"
fi
# The daemons run as root here (SlurmUser=root), which is what a container test can do.
[ "$(id -u)" -eq 0 ] || skip "the single-node cluster runs its daemons as root; this is not root"

find_binary

# --- The cluster ----------------------------------------------------------------------------
WORK="$(mktemp -d /tmp/shellfrag-slurm.XXXXXX)"
chmod 755 "$WORK"
PIDS=()
JOB=""
cleanup() {
  local pid
  # Tasks still going (a timeout) end with the cluster; slurmd's step daemons end with them.
  if [ -n "$JOB" ]; then
    scancel "$JOB" 2>/dev/null
    for _ in $(seq 50); do
      [ -z "$(squeue -h -j "$JOB" -o '%i' 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
  for pid in "${PIDS[@]}"; do
    kill "$pid" 2>/dev/null
  done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null
  done
  if [ "${KEEP:-0}" = 1 ]; then echo "kept $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT

# A free TCP port on 127.0.0.1 (the kernel picks it; a race with another process is unlikely).
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
CTL_PORT="$(free_port)"
D_PORT="$(free_port)"
HOST="$(hostname -s)"
CPUS="$(nproc)"
mkdir -p "$WORK/munge" "$WORK/state" "$WORK/spool" "$WORK/log" "$WORK/out"
chmod 700 "$WORK/munge"
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
SOCKET="$WORK/munge/munge.socket"
cat >"$WORK/slurm.conf" <<EOF
ClusterName=shellfrag-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTL_PORT
SlurmdPort=$D_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
NodeName=sfnode NodeAddr=127.0.0.1 NodeHostname=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=test Nodes=sfnode Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$WORK/slurm.conf"

start_daemon() { # name, command... (in the foreground, so that its pid is ours)
  local name="$1"
  shift
  "$@" >"$WORK/log/$name.out" 2>&1 &
  PIDS+=("$!")
}
start_daemon munged munged --foreground --force --socket="$SOCKET" --key-file="$WORK/munge/munge.key" \
  --pid-file="$WORK/munge/munged.pid" --log-file="$WORK/log/munged.log" --seed-file="$WORK/munge/seed"
for _ in $(seq 50); do [ -S "$SOCKET" ] && break; sleep 0.1; done
[ -S "$SOCKET" ] || { cat "$WORK/log/munged.out" "$WORK/log/munged.log" 2>/dev/null; echo "0 passed, 1 failed (munged did not start)"; exit 1; }
start_daemon slurmctld slurmctld -D -i -f "$SLURM_CONF"
start_daemon slurmd slurmd -D -N sfnode -f "$SLURM_CONF"

node_idle() {
  local i
  for i in $(seq 60); do
    sinfo -h -N -o '%t' 2>/dev/null | grep -Eq '^(idle|mix|alloc)' && return 0
    sleep 0.5
  done
  sinfo -N 2>&1
  tail -20 "$WORK/log/slurmctld.log" "$WORK/log/slurmd.log" "$WORK/log/slurmd.out" 2>/dev/null
  return 1
}
check "slurmctld and slurmd up, the node idle" node_idle

# --- docs/analysis.md's Slurm example, small: 3 loads x 4 seeds at 300 nodes, 4 shards -------
SHARDS=4
LOADS=3
SEEDS=4
cat >"$WORK/out/sweep.sbatch" <<EOF
#!/bin/bash
#SBATCH --job-name=shellfrag-impact
#SBATCH --array=0-$((SHARDS - 1))
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=slurm-%A_%a.out
"$BIN" sweep --kind impact --loads 1.0:3.4:$LOADS --realizations $SEEDS --set nodes=300 \\
    --set damping=0.1 --jobs "\$SLURM_CPUS_PER_TASK" \\
    --shard "\$SLURM_ARRAY_TASK_ID/$SHARDS" --out "impact/shard_\$SLURM_ARRAY_TASK_ID.csv"
EOF
submit() {
  JOB="$(cd "$WORK/out" && sbatch --parsable sweep.sbatch)" || return 1
  JOB="${JOB%%;*}"
  [ -n "$JOB" ]
}
check "sbatch --array accepts the sweep" submit

wait_jobs() { # until no task of the array is pending or running, at most $TIMEOUT s
  local t0=$SECONDS
  while [ $((SECONDS - t0)) -lt "$TIMEOUT" ]; do
    [ -z "$(squeue -h -j "$JOB" -o '%i' 2>/dev/null)" ] && return 0
    sleep 1
  done
  echo "     the array did not finish within $TIMEOUT s:"
  squeue -j "$JOB" 2>&1
  return 1
}
start=$SECONDS
check "the array finishes within $TIMEOUT s" wait_jobs
echo "     (the array took $((SECONDS - start)) s)"

shards_ok() {
  local i ok=0
  for i in $(seq 0 $((SHARDS - 1))); do
    if [ ! -s "$WORK/out/impact/shard_$i.csv" ]; then
      echo "     shard $i wrote no CSV; its log:"
      cat "$WORK/out/slurm-${JOB}_$i.out" 2>&1 | tail -5
      ok=1
    fi
  done
  return $ok
}
check "every task wrote its shard" shards_ok

analyze() {
  "$BIN" analyze --input "$WORK"/out/impact/shard_*.csv --out "$WORK/out/impact/analysis" --bootstrap 20 --quiet
}
check "shellfrag analyze merges the shards" analyze

# merged.csv: one row per (load, seed) of the grid, each exactly once.
merged_ok() {
  python3 - "$WORK/out/impact/analysis/merged.csv" "$((LOADS * SEEDS))" "$SEEDS" <<'PY'
import csv, sys
path, want, seeds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rows = list(csv.DictReader(line for line in open(path) if not line.startswith("#")))
keys = {(r["load"], r["seed"]) for r in rows}
loads = {r["load"] for r in rows}
ok = len(rows) == want and len(keys) == want and len(loads) * seeds == want
print(f"     merged.csv: {len(rows)} rows, {len(keys)} distinct (load, seed), {len(loads)} loads (want {want})")
sys.exit(0 if ok else 1)
PY
}
check "merged.csv has every (load, seed) of the grid once" merged_ok

accounted() { # every task of the array ran on the node and exited 0 (slurmctld's view)
  local n
  n="$(grep -Ec "_job_complete: JobId=${JOB}_[0-9]+\([0-9]+\) WEXITSTATUS 0" "$WORK/log/slurmctld.log" 2>/dev/null)"
  [ "${n:-0}" -ge "$SHARDS" ] || { echo "     slurmctld logged $n completed task(s), want $SHARDS"; grep "$JOB" "$WORK/log/slurmctld.log" | tail -8; return 1; }
}
check "slurmctld saw every task complete with exit 0" accounted

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
