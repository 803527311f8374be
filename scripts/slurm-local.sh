#!/usr/bin/env bash
# A one-node Slurm cluster on localhost for the tests and for trying --engine slurm:
#   scripts/slurm-local.sh start   # munged, slurmctld and slurmd, as root; prints SLURM_CONF=...
#   scripts/slurm-local.sh stop    # takes them down again
#   scripts/slurm-local.sh status
# Its state lives in $VRL_SLURM_DIR (default /tmp/vrl-slurm): slurm.conf, logs, spool. Clients
# find it through SLURM_CONF=$VRL_SLURM_DIR/slurm.conf. Needs Debian's slurm-wlm and munge
# (scripts/setup.sh installs them). A munged that is already running is used, not restarted.
set -euo pipefail
dir=${VRL_SLURM_DIR:-/tmp/vrl-slurm}
conf=$dir/slurm.conf
node=$(hostname -s)

die() { echo "slurm-local: $*" >&2; exit 1; }

# waits up to $2 seconds for the command $1 to succeed
wait_for() {
  local deadline=$((SECONDS + $2))
  until eval "$1" >/dev/null 2>&1; do
    [ $SECONDS -lt $deadline ] || return 1
    sleep 0.2
  done
}

start() {
  [ "$(id -u)" -eq 0 ] || die "start needs root (slurmd runs jobs as their users)"
  for b in munged slurmctld slurmd sbatch sinfo; do
    command -v "$b" >/dev/null || die "'$b' not found: install slurm-wlm and munge (scripts/setup.sh)"
  done
  if [ -f "$dir/slurmctld.pid" ] && kill -0 "$(cat "$dir/slurmctld.pid")" 2>/dev/null; then
    echo "SLURM_CONF=$conf"; return 0
  fi
  mkdir -p "$dir/state" "$dir/spool" "$dir/logs"
  # munge: the key Debian's package made; the daemon on the default socket that clients use
  if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    [ -f /etc/munge/munge.key ] || /usr/sbin/mungekey --create --keyfile /etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 0400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    if id munge >/dev/null 2>&1; then
      su -s /bin/sh munge -c /usr/sbin/munged || /usr/sbin/munged --force
    else
      /usr/sbin/munged --force
    fi
    wait_for "munge -n </dev/null | unmunge" 10 || die "munged did not come up"
  fi
  local cpus mem
  cpus=$(nproc --all)
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  cat >"$conf" <<CONF
ClusterName=vrl-local
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/logs/slurmctld.log
SlurmdLogFile=$dir/logs/slurmd.log
SlurmctldPort=${VRL_SLURM_PORT:-16817}
SlurmdPort=$(( ${VRL_SLURM_PORT:-16817} + 1 ))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$conf
  # -c: a clean state, so a cluster left from an earlier start has no stale jobs
  /usr/sbin/slurmctld -c -f "$conf" || die "slurmctld did not start (see $dir/logs/slurmctld.log)"
  /usr/sbin/slurmd -f "$conf" -N "$node" || die "slurmd did not start (see $dir/logs/slurmd.log)"
  wait_for "sinfo -h -N -o %T | grep -Eq '^(idle|mixed|allocated)'" 60 ||
    die "the node did not come up idle (see $dir/logs/)"
  echo "SLURM_CONF=$conf"
}

stop() {
  local f pid
  for f in slurmd slurmctld; do
    [ -f "$dir/$f.pid" ] || continue
    pid=$(cat "$dir/$f.pid")
    kill "$pid" 2>/dev/null || true
    wait_for "! kill -0 $pid" 20 || kill -9 "$pid" 2>/dev/null || true
    rm -f "$dir/$f.pid"
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) SLURM_CONF=$conf sinfo ;;
  *) die "usage: scripts/slurm-local.sh start|stop|status" ;;
esac
