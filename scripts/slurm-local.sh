#!/usr/bin/env bash
# A private single-node Slurm cluster on this host, for testing deflect's Slurm launcher and for trying
# a campaign under Slurm on a workstation.
#
#   scripts/slurm-local.sh start    # munged + slurmctld + slurmd; waits until the node is idle
#   scripts/slurm-local.sh status   # exit 0 when the node answers and is usable
#   scripts/slurm-local.sh stop     # stops the three daemons this script started
#   scripts/slurm-local.sh env      # prints the `export SLURM_CONF=...` the Slurm clients need
#
# Everything lives under $DEFLECT_SLURM_DIR (default /tmp/deflect-slurm-local): slurm.conf, its own munge
# key and socket, state, spool, logs and pid files. Nothing in /etc is touched, and the daemons listen on
# their own ports (DEFLECT_SLURM_PORT, DEFLECT_SLURM_PORT+1; default 16817/16818), so a system Slurm or
# munge on the same host is left alone. Clients find the cluster through SLURM_CONF (see `env`).
# `start` is idempotent: a running cluster is reused. Needs root (slurmd launches jobs as any user) and
# the Debian packages slurm-wlm and munge. Plugins are the ones that work without cgroups or a database:
# ProctrackType=proctrack/linuxproc, TaskPlugin=task/none, no accounting; MpiDefault=pmix so that
# `srun` can start Open MPI programs.
#
# Tunables (environment): DEFLECT_SLURM_MIN_JOB_AGE_S (seconds a finished job stays visible to
# squeue/scontrol; default 300, Slurm's own default), DEFLECT_SLURM_START_TIMEOUT_S (default 60).
set -euo pipefail

DIR="${DEFLECT_SLURM_DIR:-/tmp/deflect-slurm-local}"
PORT="${DEFLECT_SLURM_PORT:-16817}"
MIN_JOB_AGE_S="${DEFLECT_SLURM_MIN_JOB_AGE_S:-300}"
START_TIMEOUT_S="${DEFLECT_SLURM_START_TIMEOUT_S:-60}"
CONF="$DIR/etc/slurm.conf"
SOCKET="$DIR/munge/munge.socket"
NODE="$(hostname -s)"
export SLURM_CONF="$CONF"

say() { echo "slurm-local: $*"; }
die() { echo "slurm-local: error: $*" >&2; exit 1; }

need_tools() {
  local missing=()
  for t in munged slurmctld slurmd sinfo scontrol; do
    command -v "$t" >/dev/null 2>&1 || [ -x "/usr/sbin/$t" ] || missing+=("$t")
  done
  [ "${#missing[@]}" -eq 0 ] || die "missing ${missing[*]} (Debian packages slurm-wlm and munge)"
  [ "$(id -u)" -eq 0 ] || die "must run as root (slurmd starts jobs as their submitting user)"
}

pid_alive() {  # pid file -> 0 when its process is alive
  [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

node_state() {  # prints the node's state as sinfo sees it ("idle", "mixed", "down*", ...), or nothing
  timeout 5 sinfo -h -N -n "$NODE" -o '%T' 2>/dev/null | head -n 1 || true
}

usable() {
  case "$(node_state)" in
    idle | mixed | allocated | completing) return 0 ;;
    *) return 1 ;;
  esac
}

write_config() {
  local cpus memory_mb
  cpus="$(nproc)"
  # slurmd refuses a node that reports less memory than configured: take what the kernel reports, less 5 %.
  memory_mb="$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.95 }' /proc/meminfo)"
  mkdir -p "$DIR/etc" "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
  cat >"$CONF.tmp" <<EOF
# Written by scripts/slurm-local.sh: a single-node test cluster. Rewritten on every start.
ClusterName=deflect-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# srun starts the ranks itself; Debian's Open MPI refuses a direct launch without Slurm's PMIx.
MpiDefault=pmix
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=$MIN_JOB_AGE_S
# Seconds between SIGTERM and SIGKILL at scancel or time limit: room for a solver checkpoint.
KillWait=30
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
  mv "$CONF.tmp" "$CONF"
}

start_munge() {
  pid_alive "$DIR/munge/munged.pid" && [ -S "$SOCKET" ] && return 0
  mkdir -p "$DIR/munge"
  chmod 0700 "$DIR/munge"
  if [ ! -s "$DIR/munge/munge.key" ]; then
    dd if=/dev/urandom of="$DIR/munge/munge.key.tmp" bs=1024 count=1 status=none
    chmod 0400 "$DIR/munge/munge.key.tmp"
    mv "$DIR/munge/munge.key.tmp" "$DIR/munge/munge.key"
  fi
  # --force: munged otherwise refuses a socket directory below a world-writable parent such as /tmp.
  munged --force --key-file="$DIR/munge/munge.key" --socket="$SOCKET" --pid-file="$DIR/munge/munged.pid" \
    --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed"
}

start() {
  need_tools
  local began now
  began="$(date +%s.%N)"
  if usable && pid_alive "$DIR/run/slurmctld.pid" && pid_alive "$DIR/run/slurmd.pid"; then
    say "already running (node $NODE $(node_state)); export SLURM_CONF=$CONF"
    return 0
  fi
  write_config
  start_munge
  pid_alive "$DIR/run/slurmctld.pid" || /usr/sbin/slurmctld -f "$CONF"
  pid_alive "$DIR/run/slurmd.pid" || /usr/sbin/slurmd -f "$CONF"
  local deadline=$(($(date +%s) + START_TIMEOUT_S))
  until usable; do
    if [ "$(date +%s)" -ge "$deadline" ]; then
      echo "slurm-local: node state '$(node_state)' after ${START_TIMEOUT_S} s; last log lines:" >&2
      tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" "$DIR/log/munged.log" >&2 2>/dev/null || true
      exit 1
    fi
    # A node left "down" by an earlier unclean stop comes back once slurmd registers; nudge it.
    case "$(node_state)" in down* | drain*) scontrol update nodename="$NODE" state=resume >/dev/null 2>&1 || true ;; esac
    sleep 0.2
  done
  now="$(date +%s.%N)"
  say "started in $(awk -v a="$began" -v b="$now" 'BEGIN { printf "%.1f", b - a }') s (node $NODE $(node_state), $(nproc) CPUs); export SLURM_CONF=$CONF"
}

stop_daemon() {  # name pidfile
  local pidfile="$2" pid
  pid_alive "$pidfile" || { rm -f "$pidfile"; return 0; }
  pid="$(cat "$pidfile")"
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 1 100); do
    kill -0 "$pid" 2>/dev/null || { rm -f "$pidfile"; return 0; }
    sleep 0.1
  done
  say "$1 (pid $pid) ignored SIGTERM for 10 s; sending SIGKILL"
  kill -KILL "$pid" 2>/dev/null || true
  rm -f "$pidfile"
}

stop() {
  # Jobs still running are killed with the node: slurmd's stop ends their step daemons.
  stop_daemon slurmd "$DIR/run/slurmd.pid"
  stop_daemon slurmctld "$DIR/run/slurmctld.pid"
  stop_daemon munged "$DIR/munge/munged.pid"
  say "stopped"
}

status() {
  if usable; then
    say "running: node $NODE $(node_state); export SLURM_CONF=$CONF"
    return 0
  fi
  say "not running (node state '$(node_state)')"
  return 1
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  env) echo "export SLURM_CONF=$CONF" ;;
  *) echo "usage: $0 start|stop|status|env" >&2; exit 2 ;;
esac
