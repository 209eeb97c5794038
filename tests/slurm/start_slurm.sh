#!/usr/bin/env bash
# A single-node Slurm for the tests (issue 7): this host is controller and only node.
# Installs slurm-wlm and munge from Debian if missing (needs root), writes its own munge key and
# slurm.conf under $SLURM_TEST_DIR (default /tmp/silo-slurm), starts munged, slurmctld, slurmd
# and waits until the node is idle. stop_slurm.sh stops them.
#   usage: start_slurm.sh            prints "export SLURM_CONF=..." on success
set -euo pipefail
D=${SLURM_TEST_DIR:-/tmp/silo-slurm}
mkdir -p "$D"/{etc,log,spool/ctld,spool/d,run,munge}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  if [ "$(id -u)" != 0 ]; then echo "start_slurm: slurm-wlm/munge missing and not root" >&2; exit 77; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq && apt-get install -y -qq slurm-wlm munge >"$D/log/apt.log" 2>&1 \
    || { echo "start_slurm: apt-get install slurm-wlm munge failed (see $D/log/apt.log)" >&2; exit 77; }
fi

HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(awk '/MemTotal/ {print int($2/1024*0.8)}' /proc/meminfo)
USER_NAME=$(id -un)

# munge: a key of its own, its own socket.
if [ ! -f "$D/munge/munge.key" ]; then
  dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
fi
chmod 700 "$D/munge"; chmod 400 "$D/munge/munge.key"
SOCKET="$D/munge/munge.socket.2"
cat > "$D/etc/slurm.conf" <<CONF
ClusterName=silotest
SlurmctldHost=$HOST
SlurmUser=$USER_NAME
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCKET
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$D/spool/ctld
SlurmdSpoolDir=$D/spool/d
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=60
MaxArraySize=${SLURM_TEST_MAX_ARRAY_SIZE:-1001}
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
# Debian's slurm looks for cgroup.conf only with cgroup plugins; none used here.
export SLURM_CONF="$D/etc/slurm.conf"

start=$(date +%s)
munged --key-file="$D/munge/munge.key" --socket="$SOCKET" --pid-file="$D/run/munged.pid" \
  --log-file="$D/log/munged.log" --seed-file="$D/munge/munge.seed" --force
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 1 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qx idle; then
    echo "start_slurm: up in $(( $(date +%s) - start )) s (SLURM_CONF=$SLURM_CONF)" >&2
    echo "export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 1
done
echo "start_slurm: the node did not become idle; logs in $D/log" >&2
sinfo >&2 || true
exit 1
