#!/usr/bin/env bash
# Slurm integration test (docs/cluster.md): starts a single-node Slurm (munged, slurmctld, slurmd) on
# this machine in a temporary folder, submits scripts/cluster/furrow-dataset.sbatch as a 4-task job
# array, waits, and checks that the merged dataset equals a single-process run byte for byte and that
# `furrow check` accepts it.
#
#   tests/cluster/slurm_test.sh FURROW_BINARY SOURCE_DIR SHARED_DATA_DIR
#
# Exits 77 (CTest: skipped) with a message only when the Slurm packages are missing and cannot be
# installed (scripts/setup.sh installs slurmctld slurmd slurm-client munge).
set -euo pipefail
FURROW=$(readlink -f "$1")
SRC=$(readlink -f "$2")
DATA=$(readlink -f "$3")

need=(munged mungekey slurmctld slurmd sbatch squeue scontrol sinfo)
missing() { for b in "${need[@]}"; do command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$b" >/dev/null 2>&1 || return 0; done; return 1; }
export PATH=$PATH:/usr/sbin:/sbin
if missing; then
  if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
    echo "slurm_test: installing slurmctld slurmd slurm-client munge"
    if ! { apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null 2>&1 ||
           { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null 2>&1; }; }; then
      echo "SKIP: the Slurm packages (slurmctld slurmd slurm-client munge) are not installed and apt-get could not install them"
      exit 77
    fi
  else
    echo "SKIP: the Slurm packages (slurmctld slurmd slurm-client munge) are not installed (run scripts/setup.sh as root)"
    exit 77
  fi
fi
if [[ $(id -u) != 0 ]]; then
  echo "SKIP: the single-node Slurm of this test runs its daemons as root (SlurmdUser=root); run as root"
  exit 77
fi

T=$(mktemp -d /tmp/furrow-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  if [[ ${KEEP:-0} != 1 ]]; then rm -rf "$T"; else echo "slurm_test: kept $T"; fi
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$T"/log/*.log "$T"/out/*.out; do [[ -f $f ]] && { echo "--- $f"; tail -n 30 "$f"; }; done
  exit 1
}
mkdir -p "$T"/{munge,state,spool,log,out,run}
chmod 700 "$T/munge"

# --- munge: our own key and socket ---
mungekey -c -k "$T/munge/munge.key" -f >/dev/null 2>&1 || dd if=/dev/urandom of="$T/munge/munge.key" bs=1 count=1024 2>/dev/null
chmod 400 "$T/munge/munge.key"
munged -F --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" \
  --pid-file="$T/run/munged.pid" --log-file="$T/log/munged.log" --seed-file="$T/munge/seed" >/dev/null 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $T/munge/munge.sock ]] && break; sleep 0.1; done
[[ -S $T/munge/munge.sock ]] || fail "munged did not start"

# --- slurm.conf: one node, this machine's CPUs and memory, free ports ---
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
port=$(( 20000 + RANDOM % 20000 ))
cat > "$T/slurm.conf" <<EOF
ClusterName=furrowtest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.sock
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld -D -f "$T/slurm.conf" >"$T/log/slurmctld.stdout" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$T/slurm.conf" >"$T/log/slurmd.stdout" 2>&1 &
pids+=($!)
ok=0
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ok=1; break; fi
  sleep 0.2
done
[[ $ok == 1 ]] || { cat "$T"/log/*.stdout; fail "the node did not come up: $(sinfo 2>&1)"; }
echo "slurm_test: single-node Slurm up ($cpus CPUs, ${mem} MB, port $port)"

# --- a tiny dataset: two fixture identities, 8 samples at 32 px ---
for s in 5 6; do
  "$FURROW" make-fixture-identity --mesh "$DATA/ict-facekit/FaceXModel/generic_neutral_mesh.obj" --materials M_Face \
    --size 64 --seed $s -o "$T/id$s" >/dev/null
done
cat > "$T/dataset.json" <<EOF
{"furrow_dataset": 1, "seed": 9, "count": 8, "samples_per_identity": 2, "identities": ["id5", "id6"],
 "model": "$DATA/ict-facekit/FaceXModel",
 "expression": {"shapes": ["eyeBlink_L", "eyeBlink_R", "jawOpen", "mouthSmile_L", "mouthSmile_R"]},
 "wrinkles": {"subdivision": 0},
 "lighting": {"environments": ["studio", "forest"]},
 "image": {"size": 32, "spp": 4, "min_spp": 2, "bounces": 1}}
EOF

# --- the array: 4 tasks, 1 CPU each, into one folder ---
start=$(date +%s)
sbatch --wait --array=0-3 --cpus-per-task=1 --mem=1G --time=10 --output="$T/out/task-%A_%a.out" \
  --export=ALL,FURROW="$FURROW",CONFIG="$T/dataset.json",OUT="$T/sharded" \
  "$SRC/scripts/cluster/furrow-dataset.sbatch" >"$T/out/sbatch.out" 2>&1 || fail "sbatch --wait failed: $(cat "$T/out/sbatch.out")"
echo "slurm_test: $(head -1 "$T/out/sbatch.out"); array done in $(( $(date +%s) - start )) s"
n=$(ls "$T"/out/task-*.out | wc -l)
[[ $n == 4 ]] || fail "expected 4 task logs, found $n"
grep -h "furrow-dataset: task" "$T"/out/task-*.out | sort
for i in 0 1 2 3; do grep -q "task $i of 4" "$T"/out/task-*.out || fail "task $i did not run"; done

# --- the same dataset in one process ---
"$FURROW" dataset --config "$T/dataset.json" --out "$T/single" --quiet
diff -r "$T/single" "$T/sharded" || fail "the merged Slurm dataset differs from the single-process run"
[[ -f $T/sharded/manifest.json && ! -e $T/sharded/shards ]] || fail "no manifest.json after the array"
"$FURROW" check "$T/sharded" || fail "furrow check rejected the Slurm dataset"
echo "PASS: 4-task Slurm array == single-process run ($(find "$T/sharded" -type f | wc -l) files, byte for byte)"
