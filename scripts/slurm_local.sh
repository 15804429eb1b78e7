#!/usr/bin/env bash
# A single-node Slurm on this machine, for the batch tests: installs Debian's
# slurmctld, slurmd, slurm-client and munge if missing, writes a minimal
# slurm.conf (this host, its CPUs) and a munge key into a scratch folder,
# starts munged, slurmctld and slurmd as local daemons, runs COMMAND with
# SLURM_CONF set, and stops the daemons whatever COMMAND did.
#   bash scripts/slurm_local.sh COMMAND [ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || { echo "usage: scripts/slurm_local.sh COMMAND [ARGS...]" >&2; exit 2; }

bash scripts/install_missing.sh slurmctld slurmd slurm-client munge

dir=$(mktemp -d /tmp/depthgrasp-slurm.XXXXXX)
host=$(hostname -s)
user=$(id -un)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { print int($2 / 1024 / 2) }' /proc/meminfo)
# Ports from the scratch folder's name, so that two runs on one machine do not meet.
base=$((20000 + $(printf '%d' "0x$(echo "$dir" | md5sum | cut -c1-4)") % 20000))
mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
chmod 700 "$dir/munge"
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"
cat >"$dir/slurm.conf" <<CONF
ClusterName=depthgrasp-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$user
SlurmdUser=root
SlurmctldPort=$base
SlurmdPort=$((base + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
KillWait=10
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf

stop() {
  for f in slurmd slurmctld; do
    [ -f "$dir/$f.pid" ] && kill "$(cat "$dir/$f.pid")" 2>/dev/null || true
  done
  [ -f "$dir/munge/munged.pid" ] && kill "$(cat "$dir/munge/munged.pid")" 2>/dev/null || true
  sleep 1
  rm -rf "$dir"
}
trap stop EXIT

munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --log-file="$dir/munge/munged.log" --pid-file="$dir/munge/munged.pid" \
  --seed-file="$dir/munge/munged.seed"
slurmctld -i
slurmd
# Wait for the node to be idle.
for _ in $(seq 1 60); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
  [ "$state" = "idle" ] && break
  sleep 1
done
if [ "$state" != "idle" ]; then
  echo "slurm_local: the node did not come up (state '${state:-none}')" >&2
  tail -20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  exit 1
fi
echo "slurm_local: single-node Slurm up ($host, $cpus CPUs)"
"$@"
