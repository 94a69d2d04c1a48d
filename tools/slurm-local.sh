#!/usr/bin/env bash
# A single-node Slurm cluster with every file under DIR, for the tests and for
# trying the Slurm backend: Debian's slurm-wlm and munge (tools/install-deps.sh),
# started and stopped by pid, no systemd, no cgroups.
#
#   tools/slurm-local.sh start DIR    writes DIR/slurm.conf and a munge key, starts
#                                     munged, slurmctld and slurmd, waits for the node
#   tools/slurm-local.sh stop DIR     cancels every job, then stops the daemons
#   tools/slurm-local.sh status DIR   the daemons' pids and sinfo
#
# Slurm's commands find the cluster through SLURM_CONF=DIR/slurm.conf (start
# prints the export line). Runs as root or as the user who owns DIR
# (SlurmUser); the ports are SARAD_SLURM_PORT and the one after (default 6817).
set -euo pipefail

usage() { echo "usage: $0 start|stop|status DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
command=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf=$dir/slurm.conf
export SLURM_CONF=$conf

alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

write_config() {
  local host user port
  host=$(hostname -s)
  user=$(id -un)
  port=${SARAD_SLURM_PORT:-6817}
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
  chmod 755 "$dir/munge"
  cat > "$conf" <<CONF
# A single-node cluster for sarad's tests (tools/slurm-local.sh); every file under $dir.
ClusterName=sarad-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
# cred_expire: a requeued job waits this long (+1 s) before it starts again (default 120 s)
AuthInfo=socket=$dir/munge/munge.socket,cred_expire=5
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
DependencyParameters=kill_invalid_depend
SchedulerParameters=sched_interval=1
MessageTimeout=30
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
  if alive "$dir/slurmctld.pid"; then echo "slurm-local: already running in $dir"; return; fi
  write_config
  [ -f "$dir/munge/munge.key" ] || mungekey -c -k "$dir/munge/munge.key"
  chmod 600 "$dir/munge/munge.key"
  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
         --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" --force
  slurmctld -f "$conf"
  slurmd -f "$conf"
  for _ in $(seq 1 100); do
    if [ "$(sinfo -h -o %T 2>/dev/null)" = "idle" ]; then
      echo "slurm-local: up in $dir (node $(hostname -s), partition debug)"
      echo "export SLURM_CONF=$conf"
      return
    fi
    sleep 0.2
  done
  echo "slurm-local: the node did not become idle; see $dir/slurmctld.log and $dir/slurmd.log" >&2
  exit 1
}

stop() {
  if alive "$dir/slurmctld.pid"; then
    # scontrol shutdown leaves running job steps behind: cancel the jobs first
    scancel --user="$(id -un)" 2>/dev/null || true
    for _ in $(seq 1 50); do
      [ -z "$(squeue -h 2>/dev/null)" ] && break
      sleep 0.2
    done
    scontrol shutdown 2>/dev/null || true
  fi
  for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    for _ in $(seq 1 50); do
      alive "$pidfile" || break
      [ "$pidfile" = "$dir/munge/munged.pid" ] && kill "$(cat "$pidfile")" 2>/dev/null
      sleep 0.1
    done
    if alive "$pidfile"; then kill -9 "$(cat "$pidfile")" 2>/dev/null || true; fi
  done
  echo "slurm-local: stopped ($dir)"
}

status() {
  for name in munge/munged slurmctld slurmd; do
    if alive "$dir/$name.pid"; then echo "$(basename $name): running (pid $(cat "$dir/$name.pid"))"; else echo "$(basename $name): stopped"; fi
  done
  if alive "$dir/slurmctld.pid"; then sinfo; fi
}

case "$command" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) usage ;;
esac
