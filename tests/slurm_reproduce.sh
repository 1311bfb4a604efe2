#!/usr/bin/env bash
# A real single-node Slurm runs `lt3d reproduce --quick` as 2 shards (a job array of
# scripts/slurm/reproduce.sbatch) and the afterok merge, submitted by
# scripts/slurm/submit_reproduce.sh; the merged output must equal the unsharded quick run
# (lt3d compare at zero tolerance, and the deterministic files byte for byte).
#   tests/slurm_reproduce.sh LT3D_BIN UNSHARDED_QUICK_DIR SOURCE_DIR
# munged, slurmctld and slurmd run as root from a generated slurm.conf with every state, spool,
# log, socket and key file in a fresh temporary folder and free ports, so daemons left by an
# earlier run do not matter; every daemon this script starts is stopped by its pid on exit, also
# on failure (and by a watchdog should the script itself be killed).
set -euo pipefail
lt3d=$1
reference=$2
source_dir=$3
limit=${SLURM_TEST_SECONDS:-240}  # for the whole test, below the CTest timeout
started=$SECONDS

fail() {
  echo "slurm test: FAILED: $*" >&2
  exit 1
}
for tool in munged slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
  command -v "$tool" >/dev/null || fail "$tool not found (bash scripts/setup.sh installs slurmctld slurmd slurm-client munge)"
done
[[ $(id -u) == 0 ]] || fail "needs root (SlurmUser=root, and munged/slurmd run as root here); run it as root as CI does"
[[ -f "$reference/results.json" ]] || fail "$reference/results.json not found (the unsharded run, test cli/reproduce_quick)"

tmp=$(mktemp -d "${TMPDIR:-/tmp}/lt3d-slurm.XXXXXX")
pids=()
watchdog=""
cleanup() {
  local rc=$?
  if [[ -f "$tmp/slurm.conf" && ${#pids[@]} -gt 0 ]]; then
    SLURM_CONF=$tmp/slurm.conf scancel --quiet --user=root >/dev/null 2>&1 || true
  fi
  # Daemons in reverse order of their start, each by its own pid.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  [[ -n "$watchdog" ]] && kill "$watchdog" 2>/dev/null || true
  if [[ $rc != 0 ]]; then
    for log in "$tmp"/*.log "$tmp"/job-*.out; do
      [[ -f "$log" ]] && { echo "--- $log (last lines)"; tail -n 15 "$log"; }
    done
  fi
  rm -rf "$tmp"
  exit $rc
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# A daemon in the foreground, its pid kept.
start() {
  local name=$1
  shift
  "$@" >"$tmp/$name.out" 2>&1 &
  pids+=("$!")
}
# Stops our daemons if this script is killed without running its trap (the pids must still be
# processes started with this folder in their command line).
start_watchdog() {
  (
    sleep "$((limit + 60))"
    for pid in "${pids[@]}"; do
      grep -q "$tmp" "/proc/$pid/cmdline" 2>/dev/null && kill -9 "$pid"
    done
  ) >/dev/null 2>&1 &
  watchdog=$!
}
free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# munge: own key, socket, pid, log and seed files.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge.key"
start munged munged --foreground --force --key-file="$tmp/munge.key" --socket="$tmp/munge.socket" \
  --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munged.seed"
for _ in $(seq 100); do [[ -S "$tmp/munge.socket" ]] && break; sleep 0.1; done
[[ -S "$tmp/munge.socket" ]] || fail "munged did not open its socket in 10 s"

node=$(hostname -s)
# This machine's CPUs and memory as slurmd sees them (NodeName=... CPUs=... RealMemory=...).
hardware=$(slurmd -C | head -n 1 | sed 's/^NodeName=[^ ]* //')
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [[ "$slurmd_port" == "$ctld_port" ]]; do slurmd_port=$(free_port); done
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<CONF
ClusterName=lt3dtest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=lt3dtest Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
start slurmctld slurmctld -D -c -f "$SLURM_CONF"
start slurmd slurmd -D -f "$SLURM_CONF"
start_watchdog

state=""
for _ in $(seq 300); do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1 || true)
  [[ "$state" == idle ]] && break
  sleep 0.2
done
[[ "$state" == idle ]] || fail "the node did not reach idle in 60 s (state '$state')"
echo "slurm test: node $node idle after $((SECONDS - started)) s"

out=$tmp/out
submitted=$(LT3D=$lt3d SBATCH_ARGS="--output=$tmp/job-%j.out" \
  bash "$source_dir/scripts/slurm/submit_reproduce.sh" 2 --quick --out "$out")
echo "$submitted"
array=$(sed -n 's/^shards: job \([0-9]*\).*/\1/p' <<<"$submitted")
merge=$(sed -n 's/^merge: job \([0-9]*\).*/\1/p' <<<"$submitted")
[[ -n "$array" && -n "$merge" ]] || fail "submit_reproduce.sh printed no job ids"

merge_state=""
while ((SECONDS - started < limit)); do
  merge_state=$(scontrol show job "$merge" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  reason=$(scontrol show job "$merge" -o 2>/dev/null | sed -n 's/.*Reason=\([A-Za-z_]*\).*/\1/p')
  [[ "$merge_state" == COMPLETED || "$merge_state" == FAILED || "$merge_state" == CANCELLED ]] && break
  [[ "$reason" == DependencyNeverSatisfied ]] && fail "a shard failed, so the merge never ran: $(scontrol show job "$array" -o | sed -n 's/.*\(JobState=[A-Z]*\).*/\1/p')"
  sleep 1
done
[[ "$merge_state" == COMPLETED ]] || fail "merge job $merge ended as '$merge_state' (or not within ${limit} s)"
for task in 0 1; do
  scontrol show job "${array}_$task" -o | grep -q "JobState=COMPLETED" || fail "shard task $task did not complete"
done
grep -q "^shard 0/2:" "$tmp"/job-*.out || fail "no shard output in the job logs"
echo "slurm test: shards and merge done after $((SECONDS - started)) s"

# Zero tolerance, then the deterministic files byte for byte.
echo '{"default": {"abs": 0}}' >"$tmp/zero.json"
"$lt3d" compare "$reference/results.json" "$out/results.json" --tolerance "$tmp/zero.json" >"$tmp/compare.txt" ||
  { cat "$tmp/compare.txt"; fail "lt3d compare found differences"; }
# The same prediction files (their bytes differ between any two runs: HDF5 stores modification
# times; their numbers are compared above). Metric bundles name their input files: each run's
# folder is replaced by OUT first.
diff <(cd "$reference" && find predictions -type f | sort) <(cd "$out" && find predictions -type f | sort) ||
  fail "the prediction files differ from the unsharded run's"
for f in results_per_video.csv tables.md $(cd "$reference" && find tables metrics -type f | sort); do
  if [[ "$f" == metrics/*.json ]]; then
    cmp -s <(sed "s|$reference|OUT|g" "$reference/$f") <(sed "s|$out|OUT|g" "$out/$f")
  else
    cmp -s "$reference/$f" "$out/$f"
  fi || fail "$f differs from the unsharded run"
done
/usr/bin/python3 - "$reference/results.json" "$out/results.json" <<'PY' || fail "results.json differs beyond time, stages, cache flags and paths"
import json, sys
def deterministic(path):
    r = json.load(open(path))
    for key in ("seconds", "stages"):
        r.pop(key, None)
    for d in r.get("data", []):
        d.pop("cached", None)
        d.pop("path", None)
    return r
sys.exit(0 if deterministic(sys.argv[1]) == deterministic(sys.argv[2]) else 1)
PY
echo "slurm test: merged output equals the unsharded quick run ($((SECONDS - started)) s in all)"

# Data-parallel training through the same cluster: scripts/slurm/train.sbatch starts 2 tasks with
# srun, each `lt3d train` takes its rank from srun's variables (SLURM_PROCID, SLURM_NTASKS, the
# step's first node as master) and they meet over c10d. A tiny config (global batch 2) for 3 steps:
# the sidecar, written by rank 0 alone, records a group of 2, and the logged losses equal one
# process's with batch 2 within 1e-4 relative (the rounding of the summed gradients). The
# parameters themselves, against the nearest wrong answers, are compared by
# tracker/distributed_test.cc.
cat >"$tmp/tiny.json" <<'JSON'
{"num_points": 200, "voxel_base": 0.3, "channels": [8, 16], "k": 6, "query_dim": 16, "cost_dim": 8,
 "pcf_heads": 2, "train_width": 48, "train_height": 48, "clip_frames": 3, "train_queries": 12,
 "sceneflow_points": 24, "samples_per_scene": 2, "batch": 2}
JSON
train_args=(--stage sceneflow --config "$tmp/tiny.json" --steps 3 --val-scenes 0 --log-every 1 --dist-timeout 60)
train_job=$(cd "$tmp" && LT3D=$lt3d sbatch --parsable --ntasks=2 --cpus-per-task=1 --output="$tmp/train-%j.out" \
  "$source_dir/scripts/slurm/train.sbatch" "${train_args[@]}" --out "$tmp/train_two")
"$lt3d" -q -j 1 train "${train_args[@]}" --out "$tmp/train_one" >/dev/null
train_state=""
while ((SECONDS - started < limit + 120)); do
  train_state=$(scontrol show job "$train_job" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  [[ "$train_state" == COMPLETED || "$train_state" == FAILED || "$train_state" == CANCELLED ]] && break
  sleep 1
done
[[ "$train_state" == COMPLETED ]] || fail "train job $train_job ended as '$train_state' (or not in time)"
/usr/bin/python3 - "$tmp/train_one" "$tmp/train_two" <<'PY' || fail "the 2-task Slurm training differs from one process with the same global batch"
import json, sys
one, two = sys.argv[1], sys.argv[2]
sidecar = json.load(open(two + "/sceneflow.json"))
assert sidecar.get("world_size") == 2, f"world_size {sidecar.get('world_size')} in {two}/sceneflow.json"
assert sidecar["step"] == 3
log_one = json.load(open(one + "/train_log.json"))["sceneflow"]
log_two = json.load(open(two + "/train_log.json"))["sceneflow"]
assert len(log_one) == len(log_two) == 3, (len(log_one), len(log_two))
for a, b in zip(log_one, log_two):
    assert abs(a["loss"] - b["loss"]) <= 1e-4 * abs(a["loss"]), (a["step"], a["loss"], b["loss"])
print(f"slurm test: 2 srun tasks logged losses {[round(r['loss'], 6) for r in log_two]} = one process's")
PY
echo "slurm test: training through srun done ($((SECONDS - started)) s in all)"
