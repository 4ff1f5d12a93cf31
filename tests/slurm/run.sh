#!/usr/bin/env bash
# A one-node Slurm cluster on localhost (munged, slurmctld, slurmd; 2 CPUs), the smoothing
# study submitted as a 4-task job array plus its merge job, the merged result compared with a
# local unsharded run, the daemons shut down. Installs Debian's slurm-wlm and munge if they
# are missing (needs root and the package registry). Not part of .ci/run: `make slurm-test`.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${CARGO_TARGET_DIR:-$PWD/target}/release/reachgrasp"
limit="${SLURM_TEST_TIMEOUT:-600}"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
cargo build --release --locked --quiet
work="$(mktemp -d "${TMPDIR:-/tmp}/reachgrasp-slurm.XXXXXX")"
host="$(hostname -s)"
cpus=2
pids=()
cleanup() {
    scontrol shutdown >/dev/null 2>&1 || true
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    sleep 1
    for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT
# munge: a fresh key and socket of our own.
mkdir -p "$work/munge" "$work/spool/ctld" "$work/spool/d" "$work/log"
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" status=none
chmod 700 "$work/munge"; chmod 400 "$work/munge/munge.key"
export MUNGE_SOCKET="$work/munge/munge.socket"
munged --key-file="$work/munge/munge.key" --socket="$MUNGE_SOCKET" --pid-file="$work/munge/munged.pid" \
       --log-file="$work/log/munged.log" --seed-file="$work/munge/seed" --force
sleep 0.5
pids+=("$(cat "$work/munge/munged.pid")")
cat > "$work/slurm.conf" <<CONF
ClusterName=reachgrasp-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
sleep 1
pids+=("$(cat "$work/slurmctld.pid")" "$(cat "$work/slurmd.pid")")
for _ in $(seq 1 60); do
    sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix)' && break
    sleep 1
done
sinfo
# The array and its merge, against a local unsharded run of the same experiment.
out="$work/results"
"$bin" slurm experiments/smoothing-study.toml --shards 4 --cpus-per-task 1 --out "$out" --submit
"$bin" run experiments/smoothing-study.toml --quiet --out "$work/local" >/dev/null
start=$(date +%s)
while squeue -h | grep -q .; do
    if [ $(( $(date +%s) - start )) -gt "$limit" ]; then echo "slurm-test: jobs still queued after $limit s" >&2; squeue; exit 1; fi
    sleep 2
done
sacct >/dev/null 2>&1 || true
cat "$out/slurm/merge.log"
for f in runs paths; do
    "$bin" compare "$work/local/$f.parquet" "$out/$f.parquet"
done
echo "slurm-test: the merged array result equals the local run ($(( $(date +%s) - start )) s)"
