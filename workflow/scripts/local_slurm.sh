#!/usr/bin/env bash
# A one-node SLURM "cluster" on 127.0.0.1, for trying workflow/profiles/slurm on one machine.
# For Debian (tested: 12, slurm-wlm 22.05), run as root, without systemd: the daemons are
# started by hand. Idempotent: installs what is missing, (re)writes the config, starts the
# daemons that are not running, then waits until the node is idle.
#   sudo bash workflow/scripts/local_slurm.sh          # install + start
#   sudo bash workflow/scripts/local_slurm.sh stop     # stop slurmd, slurmctld, munged
# No accounting database: sacct does not work, so the profile uses `slurm-status-command:
# squeue`, and MinJobAge keeps finished jobs visible to squeue for an hour.
set -euo pipefail

NODE=$(hostname -s)
CPUS=${SLURM_LOCAL_CPUS:-$(nproc)}
MEM_MB=${SLURM_LOCAL_MEM_MB:-20000}   # RealMemory; must not exceed what `slurmd -C` reports

stop_daemons() {
    # Each daemon by its own pid file, never by name.
    for pidfile in /run/slurmd.pid /run/slurmctld.pid /run/munge/munged.pid; do
        [[ -s $pidfile ]] || continue
        pid=$(cat "$pidfile")
        if kill -0 "$pid" 2>/dev/null; then
            kill "$pid" && echo "stopped $(basename "$pidfile" .pid) (pid $pid)"
        fi
    done
}

if [[ ${1:-} == stop ]]; then
    stop_daemons
    exit 0
fi

[[ $(id -u) == 0 ]] || { echo "run as root" >&2; exit 1; }

# 1. Packages (slurm-wlm pulls in slurmctld, slurmd, slurm-client; munge for authentication).
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
        || ! command -v munged >/dev/null; then
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge
fi

# 2. Munge key (the Debian package usually creates one) and runtime folders.
if [[ ! -s /etc/munge/munge.key ]]; then
    if command -v mungekey >/dev/null; then mungekey --create --keyfile=/etc/munge/munge.key
    else dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none; fi
fi
chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm

# 3. slurm.conf: one node, one partition, no cgroups, no accounting.
cat > /etc/slurm/slurm.conf <<EOF
# One-node SLURM on 127.0.0.1 (written by workflow/scripts/local_slurm.sh).
ClusterName=local
SlurmctldHost=${NODE}(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
ReturnToService=2
# Finished jobs stay in slurmctld (and so in squeue) for an hour: the Snakemake
# plugin reads job states with squeue, as there is no accounting database.
MinJobAge=3600
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
NodeName=${NODE} NodeAddr=127.0.0.1 CPUs=${CPUS} RealMemory=${MEM_MB} State=UNKNOWN
PartitionName=debug Nodes=${NODE} Default=YES MaxTime=INFINITE State=UP
EOF

# 4. Daemons, each only if not already running (by pid file).
running() { [[ -s $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }
running /run/munge/munged.pid || runuser -u munge -- munged --force
for _ in $(seq 20); do munge -n | unmunge >/dev/null 2>&1 && break; sleep 0.5; done
munge -n | unmunge >/dev/null
if running /run/slurmctld.pid; then scontrol reconfigure; else slurmctld; fi
running /run/slurmd.pid || slurmd

# 5. Wait for the node to be idle.
for _ in $(seq 60); do
    state=$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    if [[ $state == down* || $state == drain* ]]; then
        scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true
    fi
    sleep 1
done
sinfo
[[ $(sinfo -h -N -n "$NODE" -o %T) == idle ]] || { echo "node $NODE not idle" >&2; exit 1; }
srun -N1 -n1 hostname
