#!/usr/bin/env bash
# A trade sweep on a real Slurm (issue 19): a one-node cluster on this machine (munged,
# slurmctld, slurmd with 2 CPUs, all on 127.0.0.1, in a temporary folder), the job array of
# docs/trades.md (tests/cluster/sweep_array.sbatch, the same file) submitted for a small
# sweep in 3 shards; one shard is scancelled while it runs and resubmitted, and must do only
# its missing runs; `hoop sweep status` must see the live, the cancelled and the finished
# shards; `hoop sweep merge` of the shards must be byte-identical (results.csv and grids) to
# the same sweep run locally. A long shard with a time limit of a minute must end TIMEOUT with
# its rows kept, and its resubmission skip them all. Every daemon started here is stopped on
# exit.
#
#   bash tests/cluster/slurm.sh [HOOP_BIN]      (default: target/release/hoop; needs root to
#                                               install slurm-wlm and munge when missing)
set -euo pipefail
started=$SECONDS
here="$(cd "$(dirname "$0")" && pwd)"
hoop_bin="$(realpath "${1:-$here/../../target/release/hoop}")"
say() { echo "slurm.sh: $*" >&2; }
die() {
  say "FAILED: $*"
  exit 1
}
[ -x "$hoop_bin" ] || die "no hoop binary at $hoop_bin (cargo build --release)"

# ---- packages: Debian's slurm-wlm and munge; apt-get update only if the install fails
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
  ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  [ "$(id -u)" = 0 ] || die "slurm-wlm and munge are not installed and this is not root"
  export DEBIAN_FRONTEND=noninteractive
  t0=$SECONDS
  apt=(apt-get install -y -q --no-install-recommends slurm-wlm munge)
  if ! "${apt[@]}" >/tmp/hoop-slurm-apt.log 2>&1; then
    say "apt-get install failed; apt-get update and again"
    apt-get update -q >>/tmp/hoop-slurm-apt.log 2>&1 || true
    "${apt[@]}" >>/tmp/hoop-slurm-apt.log 2>&1 || {
      tail -20 /tmp/hoop-slurm-apt.log >&2
      die "apt-get install slurm-wlm munge"
    }
  fi
  say "installed slurm-wlm and munge in $((SECONDS - t0)) s"
fi

# ---- the cluster, in a temporary folder
T="$(mktemp -d /tmp/hoop-slurm.XXXXXX)"
pids=()
stop_all() {
  local rc=$?
  for p in "${pids[@]}"; do
    kill "$p" 2>/dev/null || true
  done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do
      kill -0 "$p" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$p" 2>/dev/null || true
  done
  if [ "$rc" != 0 ]; then
    for f in "$T"/log/*.log "$T"/work/*.out; do
      [ -f "$f" ] && { say "--- $f"; tail -15 "$f" >&2; }
    done
  fi
  rm -rf "$T"
  exit "$rc"
}
trap stop_all EXIT
trap 'exit 130' INT TERM
# munged wants its socket's folder searchable by all, its key readable by it alone
chmod 755 "$T"
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log" "$T/work"
chmod 755 "$T/munge"
head -c 1024 /dev/urandom >"$T/munge/munge.key"
chmod 400 "$T/munge/munge.key"
munged --foreground --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/log/munged.log" \
  --seed-file="$T/munge/munged.seed" >"$T/log/munged.out" 2>&1 &
pids+=($!)

node="$(hostname -s)"
# ports of this cluster alone (a system Slurm keeps 6817/6818)
ctld_port=46817 d_port=46818
for port in $ctld_port $d_port; do
  if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
    die "port $port is in use on 127.0.0.1"
  fi
done
export SLURM_CONF="$T/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=hoopci
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.socket
CredType=cred/munge
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
# no cgroups, no systemd: plain process tracking, no task binding
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# SIGTERM, then SIGKILL after KillWait seconds (scancel and the time limit alike)
KillWait=10
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 RealMemory=1000 State=UNKNOWN
PartitionName=ci Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
for _ in $(seq 50); do
  [ -S "$T/munge/munge.socket" ] && break
  sleep 0.1
done
[ -S "$T/munge/munge.socket" ] || die "munged did not start"
slurmctld -D -c -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$node" >"$T/log/slurmd.out" 2>&1 &
pids+=($!)
up=""
for _ in $(seq 60); do
  if [ "$(sinfo -h -n "$node" -o %t 2>/dev/null)" = idle ]; then
    up=1
    break
  fi
  sleep 0.5
done
[ -n "$up" ] || die "the node did not come up idle: $(sinfo 2>&1 | tail -1)"
say "cluster up (munged, slurmctld, slurmd on $node, 2 CPUs) after $((SECONDS - started)) s"

# ---- the sweep: 12 Separate runs (b* x tether stiffness), about a second each (128 nodes a
# coil: slow enough to cancel a shard between two of its runs)
cd "$T/work"
cat >sweep.toml <<'EOF'
base = "separate-baseline"
set = ["solver.t_end=1500", "solver.steady_hold=1e9", "coil.nodes=128"]
[[axis]]
key = "b*"
values = [0.02, 0.05, 0.1]
[[axis]]
key = "tethers.stiffness"
linspace = [0.05, 0.2, 4]
EOF
export PATH="$(dirname "$hoop_bin"):$PATH"
t0=$SECONDS
hoop sweep sweep.toml --out local --jobs 2 >/dev/null 2>&1 || die "the local sweep"
say "local sweep: 12 runs in $((SECONDS - t0)) s on 2 cores"

# ---- a shard that hits its time limit: 400 runs of the same kind (minutes of work) in one
# shard with `--time=1`, a minute (slurmctld checks time limits every 30 s: it is stopped
# 60-90 s in); its resubmission must skip every run it kept and go on with the others
tl_runs=400
sed "s/^linspace = .*/linspace = [0.05, 0.2, $tl_runs]/; s/^values = .*/values = [0.05]/" sweep.toml >limit.toml
t_submit=$SECONDS
tl_job=$(sbatch --parsable --cpus-per-task=1 --time=1 --array=1 "$here/sweep_array.sbatch" limit.toml limit 1)
say "submitted job $tl_job: $tl_runs runs in one shard with a time limit of a minute"

job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1; }
wait_gone() { # wait until no task of job $1 is queued or running, at most $2 s
  local until=$((SECONDS + $2))
  while [ -n "$(squeue -h -j "$1" 2>/dev/null)" ]; do
    [ $SECONDS -lt $until ] || die "job $1 still queued or running after $2 s: $(squeue -j "$1")"
    sleep 0.2
  done
}
rows() { # rows of a results.csv (0 when there is none yet)
  if [ -f "$1" ]; then echo $(($(wc -l <"$1") - 1)); else echo 0; fi
}

# ---- the job array of docs/trades.md, 3 shards, one CPU per task (one task at a time
# beside the time-limited one)
job=$(sbatch --parsable --cpus-per-task=1 --array=1-3 "$here/sweep_array.sbatch" sweep.toml shard 3)
say "submitted job array $job (3 shards of 4 runs)"
# cancel shard 2 once it has written a row, while it still has runs to do
until=$((SECONDS + 120))
while [ "$(rows shard_2/results.csv)" -lt 1 ]; do
  [ $SECONDS -lt $until ] || die "shard 2 wrote no row in 120 s"
  sleep 0.1
done
before=$(rows shard_2/results.csv)
[ "$before" -lt 4 ] || die "shard 2 finished before it could be cancelled (runs too fast)"
set +e
hoop sweep status shard_* >status_live.txt 2>&1 # the folders there are (3 may wait)
live_rc=$?
set -e
scancel "${job}_2"
say "scancelled task ${job}_2 with $before of its 4 rows written"
wait_gone "$job" 120
sed 's/^/  status while running: /' status_live.txt >&2
grep -q '^shard_2 .*sweep running (process' status_live.txt || die "status did not see shard 2's live sweep"
[ "$live_rc" = 1 ] || die "status exit code $live_rc while runs were running (want 1)"
[ "$(job_state "${job}_1")" = COMPLETED ] || die "task 1: $(job_state "${job}_1")"
[ "$(job_state "${job}_3")" = COMPLETED ] || die "task 3: $(job_state "${job}_3")"
[ "$(job_state "${job}_2")" = CANCELLED ] || die "task 2: $(job_state "${job}_2"), not CANCELLED"
kept=$(rows shard_2/results.csv)
[ "$kept" -ge 1 ] && [ "$kept" -lt 4 ] || die "shard 2 kept $kept of 4 rows"
grep -q "interrupted after $kept of 4 runs" "hoop-sweep_${job}_2.out" ||
  die "the cancelled task's log: $(cat "hoop-sweep_${job}_2.out")"
set +e
hoop sweep status shard_1 shard_2 shard_3 >status_cancelled.txt 2>&1
st_rc=$?
set -e
sed 's/^/  status after scancel: /' status_cancelled.txt >&2
[ "$st_rc" = 1 ] || die "status exit code $st_rc with runs missing (want 1)"
grep -q "^12 runs: $((8 + kept)) done (0 failed), 0 running, 0 queued, $((4 - kept)) missing$" status_cancelled.txt ||
  die "status after the cancel"
grep -q "^missing in shard 2/3: .*(rerun it with --shard 2/3)$" status_cancelled.txt ||
  die "status does not name shard 2 as the one to rerun"

# ---- resubmit the cancelled task alone, with the same arguments: only its missing runs
job2=$(sbatch --parsable --cpus-per-task=1 --array=2 "$here/sweep_array.sbatch" sweep.toml shard 3)
wait_gone "$job2" 120
[ "$(job_state "${job2}_2")" = COMPLETED ] || die "resubmitted task 2: $(job_state "${job2}_2")"
line=$(grep '^shard_2: ' "hoop-sweep_${job2}_2.out") || die "resubmitted task's log: $(cat "hoop-sweep_${job2}_2.out")"
say "resubmitted: $line"
echo "$line" | grep -q "ran $((4 - kept)), skipped $kept already done" ||
  die "the resubmitted shard did not run only its $((4 - kept)) missing runs"
say "scancel and resubmit: $kept of 4 runs done before the cancel, the other $((4 - kept)) run by the resubmission"

# ---- merge and compare with the local sweep, byte for byte
hoop sweep status shard_1 shard_2 shard_3 >status_done.txt || die "status of the finished shards: $(cat status_done.txt)"
hoop sweep merge shard_1 shard_2 shard_3 --out merged >/dev/null
cmp local/results.csv merged/results.csv || die "merged results.csv differs from the local sweep's"
grids=0
for g in local/*.npy; do
  cmp "$g" "merged/$(basename "$g")" || die "merged $(basename "$g") differs"
  grids=$((grids + 1))
done
[ "$grids" = 3 ] || die "$grids grids in the local sweep, expected 3"
say "merged results.csv ($(rows merged/results.csv) rows) and $grids grids byte-identical to the local sweep"
# ---- the time-limited shard: stopped by Slurm with runs left, then resubmitted
wait_gone "$tl_job" 200
[ "$(job_state "${tl_job}_1")" = TIMEOUT ] || die "the time-limited task: $(job_state "${tl_job}_1"), not TIMEOUT"
tl_kept=$(rows limit_1/results.csv)
[ "$tl_kept" -ge 1 ] && [ "$tl_kept" -lt "$tl_runs" ] || die "the time-limited shard kept $tl_kept of $tl_runs rows"
grep -q "interrupted after $tl_kept of $tl_runs runs" "hoop-sweep_${tl_job}_1.out" ||
  die "the time-limited task's log: $(cat "hoop-sweep_${tl_job}_1.out")"
tl_job2=$(sbatch --parsable --cpus-per-task=1 --array=1 "$here/sweep_array.sbatch" limit.toml limit 1)
# it has shown what it does once it has written a run of its own: then cancel it (the rest
# would take minutes)
until=$((SECONDS + 120))
while [ "$(rows limit_1/results.csv)" -le "$tl_kept" ]; do
  [ $SECONDS -lt $until ] || die "the resubmitted time-limited shard wrote no row in 120 s"
  sleep 0.2
done
scancel "$tl_job2"
wait_gone "$tl_job2" 60
line=$(grep '^limit_1: ' "hoop-sweep_${tl_job2}_1.out") || die "its log: $(cat "hoop-sweep_${tl_job2}_1.out")"
say "resubmitted after the time limit (and cancelled): $line"
tl_ran=$(($(rows limit_1/results.csv) - tl_kept))
echo "$line" | grep -q "ran $tl_ran, skipped $tl_kept already done" ||
  die "the resubmitted time-limited shard did not skip its $tl_kept runs and go on: $line"
say "time limit and resubmit: $tl_kept of $tl_runs runs done before the limit; the resubmission skipped them all and ran $tl_ran new ones"

say "slurm: $((SECONDS - t_submit)) s from the first submission to the end; $((SECONDS - started)) s in all"
