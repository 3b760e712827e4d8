#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# A one-node SLURM cluster on localhost for tests (campaign.md §8): munged,
# slurmctld and slurmd with a generated minimal configuration in DIR, no
# cgroups, no accounting. Sourced by the SLURM test:
#   cluster_start DIR   starts the daemons; exports SLURM_CONF; returns 1 with
#                       the reason in $cluster_error when they cannot start
#   cluster_stop DIR    stops every daemon it started, by PID
cluster_error=""

cluster_free_port() {
    /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}

cluster_start() {
    local dir=$1
    mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
    chmod 755 "$dir"
    local host cpus memory
    host=$(hostname -s)
    cpus=$(( $(nproc) < 4 ? 8 : 2 * $(nproc) ))
    memory=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
    # munge: a key of our own, a socket of our own (never the system's daemon).
    if ! command -v munged >/dev/null || ! command -v slurmctld >/dev/null; then
        cluster_error="slurm-wlm or munge is not installed"
        return 1
    fi
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 2>/dev/null
    chmod 400 "$dir/munge/munge.key"
    local munge_user=root
    if id munge >/dev/null 2>&1; then
        munge_user=munge
    fi
    chown "$munge_user" "$dir/munge" "$dir/munge/munge.key"
    chmod 700 "$dir/munge"
    local socket="$dir/munge/munge.socket"
    if ! runuser -u "$munge_user" -- munged --force --key-file="$dir/munge/munge.key" \
            --socket="$socket" --pid-file="$dir/munge/munged.pid" \
            --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" \
            >"$dir/munge/start.log" 2>&1; then
        cluster_error="munged did not start: $(tail -1 "$dir/munge/start.log")"
        return 1
    fi
    local ctld_port slurmd_port
    ctld_port=$(cluster_free_port)
    slurmd_port=$(cluster_free_port)
    cat >"$dir/slurm.conf" <<CONF
ClusterName=dustgrowtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
ReturnToService=2
SlurmdParameters=config_overrides
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
KillWait=30
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$dir/slurm.conf"
    if ! slurmctld -f "$SLURM_CONF" >"$dir/slurmctld.start" 2>&1; then
        cluster_error="slurmctld did not start: $(tail -1 "$dir/slurmctld.start")"
        return 1
    fi
    if ! slurmd -f "$SLURM_CONF" >"$dir/slurmd.start" 2>&1; then
        cluster_error="slurmd did not start: $(tail -1 "$dir/slurmd.start")"
        return 1
    fi
    local i
    for i in $(seq 1 60); do
        if sinfo -h -o "%t" 2>/dev/null | grep -qE "^idle"; then
            return 0
        fi
        sleep 0.5
    done
    cluster_error="the node did not become idle in 30 s: $(sinfo -h 2>&1 | tail -1); $(tail -2 "$dir/slurmd.log" 2>/dev/null | tr '\n' ' ')"
    return 1
}

cluster_stop() {
    local dir=$1 file pid
    for file in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
        if [ -s "$file" ]; then
            pid=$(cat "$file")
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 1 50); do
                kill -0 "$pid" 2>/dev/null || break
                sleep 0.1
            done
            kill -9 "$pid" 2>/dev/null || true
        fi
    done
}
