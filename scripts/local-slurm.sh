#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, to try gearvib's job scripts (docs/cluster.md)
# and for CI (scripts/ci-slurm.sh). Debian or Ubuntu, as root.
#
#   scripts/local-slurm.sh start    installs slurm-wlm and munge where missing (apt), writes a
#                                   minimal slurm.conf for localhost, creates a munge key and
#                                   starts munged, slurmctld and slurmd as plain processes
#   scripts/local-slurm.sh stop     stops the daemons that `start` started
#   scripts/local-slurm.sh status   says whether they run
#
# Everything lives in $GEARVIB_SLURM_DIR (default /tmp/gearvib-local-slurm): the config, the
# key, the state, the logs and the pid files; nothing of the system's own Slurm or munge
# configuration is touched (munged gets a socket of its own there). Slurm's commands find the
# cluster through SLURM_CONF:
#
#   export SLURM_CONF=/tmp/gearvib-local-slurm/slurm.conf
#
# The configuration needs no cgroups, accounting or database: ProctrackType=proctrack/linuxproc,
# TaskPlugin=task/none, SelectType=select/cons_tres with CR_CPU (each task gets its
# --cpus-per-task of the machine's cores), accounting_storage/none.
set -euo pipefail

state=${GEARVIB_SLURM_DIR:-/tmp/gearvib-local-slurm}
conf=$state/slurm.conf
socket=$state/munge/munge.socket
timeout=${GEARVIB_SLURM_TIMEOUT:-60}

say() { echo "local-slurm: $*"; }
fail() {
  echo "local-slurm: $*" >&2
  for log in "$state"/*.log; do
    [ -s "$log" ] && { echo "--- last lines of $log" >&2; tail -n 20 "$log" >&2; }
  done
  exit 1
}

pid_of() { # the pid in pid file $1 if that process runs
  local pid
  pid=$(cat "$1" 2>/dev/null) || return 1
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null && echo "$pid"
}

install_missing() {
  local missing=()
  command -v munged >/dev/null || missing+=(munge)
  { command -v slurmctld && command -v slurmd && command -v sbatch; } >/dev/null || missing+=(slurm-wlm)
  [ ${#missing[@]} -eq 0 ] && return
  [ "$(id -u)" -eq 0 ] || fail "${missing[*]} missing and not root: install them (apt-get install slurm-wlm munge)"
  command -v apt-get >/dev/null || fail "${missing[*]} missing and no apt-get: install Slurm and munge by hand"
  say "installing ${missing[*]} (apt)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

write_config() {
  mkdir -p "$state/ctld" "$state/spool" "$state/munge"
  chmod 700 "$state/munge"
  if [ ! -s "$state/munge/munge.key" ]; then
    dd if=/dev/urandom of="$state/munge/munge.key" bs=1024 count=1 status=none
  fi
  chmod 600 "$state/munge/munge.key"
  local host node
  host=$(hostname -s)
  # The machine as slurmd sees it (CPUs, sockets, cores, memory), so that the node is not
  # refused for claiming more than it has.
  node=$(slurmd -C | head -n 1)
  [[ $node == NodeName=* ]] || fail "slurmd -C gave no node line: $node"
  cat >"$conf" <<EOF
# A single-node cluster for trying gearvib's job scripts (scripts/local-slurm.sh).
ClusterName=gearvib-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
SlurmctldPort=${GEARVIB_SLURMCTLD_PORT:-6817}
SlurmdPort=${GEARVIB_SLURMD_PORT:-6818}
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=600
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  install_missing
  if pid_of "$state/slurmctld.pid" >/dev/null || pid_of "$state/slurmd.pid" >/dev/null; then
    fail "already running (scripts/local-slurm.sh stop first)"
  fi
  write_config
  export SLURM_CONF=$conf
  say "starting munged ($socket)"
  munged --force --socket="$socket" --key-file="$state/munge/munge.key" \
    --pid-file="$state/munged.pid" --log-file="$state/munged.log" --seed-file="$state/munge/munge.seed" ||
    fail "munged did not start"
  local i
  for ((i = 0; i < timeout; i++)); do
    munge -S "$socket" -n 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1 && break
    sleep 1
  done
  ((i < timeout)) || fail "munged does not answer on $socket after ${timeout} s"
  say "starting slurmctld and slurmd ($conf)"
  # -c: a fresh controller state (no jobs of an earlier run).
  slurmctld -c -f "$conf" || fail "slurmctld did not start"
  slurmd -f "$conf" || fail "slurmd did not start"
  for ((i = 0; i < timeout; i++)); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qx 'idle'; then
      say "ready: $(sinfo -h -o '%P %D node(s) %c CPUs %m MB %T')"
      echo "export SLURM_CONF=$conf"
      return
    fi
    sleep 1
  done
  fail "the node is not idle after ${timeout} s: $(sinfo 2>&1 | tail -n 2)"
}

stop() {
  local name pid i
  for name in slurmd slurmctld munged; do
    pid=$(pid_of "$state/$name.pid") || continue
    kill "$pid" 2>/dev/null || true
    for ((i = 0; i < 20 * 5; i++)); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.05
    done
    if kill -0 "$pid" 2>/dev/null; then
      say "$name ($pid) did not stop in 5 s: killing it"
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$state/$name.pid"
    say "stopped $name ($pid)"
  done
}

status() {
  local name pid up=0
  for name in munged slurmctld slurmd; do
    if pid=$(pid_of "$state/$name.pid"); then
      say "$name runs ($pid)"
      up=$((up + 1))
    else
      say "$name does not run"
    fi
  done
  [ "$up" -eq 3 ]
}

case "${1:-}" in
start) start ;;
stop) stop ;;
status) status ;;
*)
  echo "usage: $0 start|stop|status   (state in \$GEARVIB_SLURM_DIR, default /tmp/gearvib-local-slurm)" >&2
  exit 2
  ;;
esac
