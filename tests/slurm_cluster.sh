#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the farm test: munged, slurmctld and slurmd
# on localhost, every file in one folder, nothing installed system-wide changed.
#   slurm_cluster.sh up DIR     starts it (as root; Debian's slurmctld, slurmd, slurm-client,
#                               munge), prints the SLURM_CONF to export, waits until the node
#                               is idle (at most 30 s)
#   slurm_cluster.sh down DIR   stops it and waits for the daemons to exit (at most 10 s)
# Exit 77 when Slurm is not installed or this is not root: the caller skips.
set -euo pipefail
cmd=${1:?up or down}
dir=${2:?a folder}
need=(munged slurmctld slurmd sbatch squeue sinfo scontrol)
for tool in "${need[@]}"; do
  command -v "$tool" >/dev/null || { echo "slurm_cluster: $tool not installed" >&2; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "slurm_cluster: needs root (slurmd runs jobs as root)" >&2; exit 77; }

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

down() {
  export SLURM_CONF=$dir/slurm.conf
  for p in slurmd slurmctld munged; do
    [ -f "$dir/$p.pid" ] && kill "$(cat "$dir/$p.pid")" 2>/dev/null || true
  done
  for _ in $(seq 1 100); do
    pid_alive "$dir/slurmd.pid" || pid_alive "$dir/slurmctld.pid" || pid_alive "$dir/munged.pid" ||
      return 0
    sleep 0.1
  done
  for p in slurmd slurmctld munged; do
    [ -f "$dir/$p.pid" ] && kill -9 "$(cat "$dir/$p.pid")" 2>/dev/null || true
  done
}

up() {
  mkdir -p "$dir"/{munge,state,spool,log}
  chmod 700 "$dir/munge"
  head -c 1024 /dev/urandom >"$dir/munge/munge.key"
  chmod 400 "$dir/munge/munge.key"
  munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.sock" \
    --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed" \
    --force
  local host ports
  host=$(hostname -s)
  # Ports of our own, away from a real cluster's 6817/6818.
  ports=$((20000 + RANDOM % 20000))
  cat >"$dir/slurm.conf" <<EOF
ClusterName=hazetest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.sock
CredType=cred/munge
SlurmctldPort=$ports
SlurmdPort=$((ports + 1))
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=haze Nodes=$host Default=YES MaxTime=10 State=UP
EOF
  export SLURM_CONF=$dir/slurm.conf
  slurmctld -c -f "$SLURM_CONF"
  slurmd -c -f "$SLURM_CONF"
  for _ in $(seq 1 150); do
    if sinfo -h -o %T 2>/dev/null | grep -q idle; then
      echo "$SLURM_CONF"
      return 0
    fi
    sleep 0.2
  done
  echo "slurm_cluster: the node did not come up in 30 s; logs in $dir/log" >&2
  down
  return 1
}

case $cmd in
  up) up ;;
  down) down ;;
  *) echo "slurm_cluster: up or down, not '$cmd'" >&2; exit 2 ;;
esac
