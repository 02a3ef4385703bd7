#!/usr/bin/env bash
# A single-node Slurm on this machine, from Debian's slurm-wlm and munge, without systemd.
#
#   bash scripts/slurm-local.sh [start]   # as root: config, munged, slurmctld, slurmd; waits for the node
#   bash scripts/slurm-local.sh stop      # stops the daemons this script started (by their pid files)
#   bash scripts/slurm-local.sh status
#
# Needs `apt-get install slurm-wlm munge` (about 10 s here). The node is this host (`hostname -s`)
# with all its CPUs and a little less than its memory, in one partition, `local`. Everything the
# daemons write (state, spool, logs, pid files) is under $SLURM_LOCAL_DIR (default
# /var/lib/slurm-local). An /etc/slurm/slurm.conf not written by this script is never overwritten.
# See docs/study.md ("Slurm on one machine").
set -euo pipefail

DIR=${SLURM_LOCAL_DIR:-/var/lib/slurm-local}
CONF=/etc/slurm/slurm.conf
MARK="# written by devcomp scripts/slurm-local.sh"
PARTITION=local

say() { echo "slurm-local: $*" >&2; }

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2> /dev/null; }

stop_daemon() {  # name pidfile
  if pid_alive "$2"; then
    local pid
    pid=$(cat "$2")
    kill "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2> /dev/null; then kill -9 "$pid"; fi
    say "stopped $1 (pid $pid)"
  fi
  rm -f "$2"
}

write_config() {
  local host cpus memory
  host=$(hostname -s)
  cpus=$(nproc)
  # a little under the machine's memory, or slurmd refuses the node as smaller than configured
  memory=$(( $(free -m | awk '/^Mem:/ {print $2}') * 9 / 10 ))
  if [ -f "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
    say "error: $CONF exists and was not written by this script; not touching it"
    exit 1
  fi
  mkdir -p /etc/slurm "$DIR/state" "$DIR/spool" "$DIR/log"
  cat > "$CONF" << EOF
$MARK; rewritten at each start
ClusterName=devcomp-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# no cgroups here: track processes by parent, bind nothing
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=10
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=$PARTITION Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  [ "$(id -u)" = 0 ] || { say "error: run as root (the daemons run as root and munge)"; exit 1; }
  command -v slurmctld > /dev/null && command -v munged > /dev/null || {
    say "error: Slurm is not installed: apt-get install -y slurm-wlm munge"; exit 1; }
  write_config

  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --keyfile /etc/munge/munge.key
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  if ! pid_alive /run/munge/munged.pid; then
    runuser -u munge -- /usr/sbin/munged
    cp /run/munge/munged.pid "$DIR/munged.pid"  # ours to stop
    say "started munged"
  fi
  munge -n | unmunge > /dev/null || { say "error: munge does not work"; exit 1; }

  if ! pid_alive "$DIR/slurmctld.pid"; then
    slurmctld
    say "started slurmctld"
  fi
  if ! pid_alive "$DIR/slurmd.pid"; then
    slurmd
    say "started slurmd"
  fi
  for _ in $(seq 300); do
    state=$(sinfo -h -p "$PARTITION" -o %T 2> /dev/null || true)
    case "$state" in
      idle*|mixed*|allocated*) say "node $(hostname -s) is $state in partition $PARTITION"; return 0 ;;
    esac
    sleep 0.1
  done
  say "error: the node did not come up (state '${state:-none}'); see $DIR/log/"
  exit 1
}

stop() {
  stop_daemon slurmd "$DIR/slurmd.pid"
  stop_daemon slurmctld "$DIR/slurmctld.pid"
  if [ -f "$DIR/munged.pid" ]; then
    # only the munged this script started
    if pid_alive /run/munge/munged.pid && [ "$(cat /run/munge/munged.pid)" = "$(cat "$DIR/munged.pid")" ]; then
      stop_daemon munged /run/munge/munged.pid
    fi
    rm -f "$DIR/munged.pid"
  fi
}

status() {
  for d in slurmctld slurmd; do
    if pid_alive "$DIR/$d.pid"; then echo "$d: running (pid $(cat "$DIR/$d.pid"))"; else echo "$d: stopped"; fi
  done
  if pid_alive /run/munge/munged.pid; then echo "munged: running"; else echo "munged: stopped"; fi
  sinfo 2> /dev/null || true
}

case "${1:-start}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) echo "usage: $0 [start|stop|status]" >&2; exit 2 ;;
esac
