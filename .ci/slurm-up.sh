#!/usr/bin/env bash
# Installs (Debian's slurm-wlm 22.05 + munge) and starts a single-node Slurm
# cluster on this machine, for CI on a fresh machine and for tests that submit
# job arrays. No systemd is assumed: munged, slurmctld and slurmd are started
# directly as background daemons. Idempotent: if the cluster is already up it
# only reports so. Prints "slurm: up (<node>, <cpus> CPUs)" and exits 0, or
# "slurm: cannot start: <reason>" with the tail of the relevant log and exits 1.
# Must run as root.
set -euo pipefail

CONF_DIR=/etc/slurm
CONF=$CONF_DIR/slurm.conf
LOG_DIR=/var/log/slurm
CTLD_SPOOL=/var/spool/slurmctld
SLURMD_SPOOL=/var/spool/slurmd
CTLD_PID=/run/slurmctld.pid
SLURMD_PID=/run/slurmd.pid
MUNGE_KEY=/etc/munge/munge.key
MUNGE_LOG=/var/log/munge/munged.log
WAIT_SECS=${SLURM_UP_WAIT_SECS:-30}

fail() { # fail REASON [LOGFILE...]
  echo "slurm: cannot start: $1" >&2
  shift
  local f
  for f in "$@"; do
    if [ -s "$f" ]; then
      echo "--- tail of $f ---" >&2
      tail -n 20 "$f" >&2 || true
    fi
  done
  exit 1
}

[ "$(id -u)" -eq 0 ] || fail "must run as root"

# ---- install ---------------------------------------------------------------
if ! command -v sbatch >/dev/null 2>&1 || ! command -v slurmctld >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/tmp/slurm-up-apt.log 2>&1 ||
    fail "apt-get update failed" /tmp/slurm-up-apt.log
  apt-get install -y -q slurm-wlm >>/tmp/slurm-up-apt.log 2>&1 ||
    fail "apt-get install slurm-wlm failed" /tmp/slurm-up-apt.log
fi
for b in sbatch sinfo scontrol slurmctld slurmd munged munge unmunge; do
  command -v "$b" >/dev/null 2>&1 || fail "$b not found after install"
done

# true when process $1 exists and is not a zombie (killed daemons can linger
# as zombies for a while here: PID 1 reaps them late)
pid_live() {
  local st
  st=$(sed -n 's/^[0-9]* (.*) \([A-Za-z]\).*/\1/p' "/proc/$1/stat" 2>/dev/null) || return 1
  [ -n "$st" ] && [ "$st" != Z ] && [ "$st" != X ]
}
# true when the pid in file $1 is alive and is the program $2
pid_alive() {
  local pid
  [ -s "$1" ] || return 1
  pid=$(cat "$1" 2>/dev/null) || return 1
  [ -n "$pid" ] && pid_live "$pid" &&
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$2" ]
}
# true when some live process is named exactly $1
name_alive() {
  local pid
  for pid in $(pgrep -x "$1" 2>/dev/null || true); do
    pid_live "$pid" && return 0
  done
  return 1
}

# ---- munge -----------------------------------------------------------------
id munge >/dev/null 2>&1 || fail "user munge does not exist (munge package broken?)"
install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 0755 /run/munge
if [ ! -s "$MUNGE_KEY" ]; then
  if [ -x /usr/sbin/mungekey ]; then
    /usr/sbin/mungekey --create --keyfile="$MUNGE_KEY" --force >/dev/null 2>&1 || true
  fi
  if [ ! -s "$MUNGE_KEY" ] && command -v create-munge-key >/dev/null 2>&1; then
    create-munge-key -f >/dev/null 2>&1 || true
  fi
  if [ ! -s "$MUNGE_KEY" ]; then
    dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none
  fi
fi
chown munge:munge "$MUNGE_KEY"
chmod 0400 "$MUNGE_KEY"

munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if ! munge_ok; then
  # a socket/pid left by a daemon that was killed stops munged from starting
  if ! name_alive munged; then
    rm -f /run/munge/munged.pid /run/munge/munge.socket.2 /run/munge/munge.socket.2.lock
  fi
  runuser -u munge -- /usr/sbin/munged </dev/null >>/var/log/munge/munged.start.log 2>&1 ||
    fail "munged did not start" "$MUNGE_LOG" /var/log/munge/munged.start.log
  for _ in $(seq 1 50); do munge_ok && break; sleep 0.1; done
  munge_ok || fail "munge credentials do not round-trip" "$MUNGE_LOG"
fi

# ---- slurm.conf --------------------------------------------------------------
NODE=$(hostname -s)
[ -n "$NODE" ] || fail "hostname -s is empty"
CPUS=$(nproc)
# RealMemory as slurmd measures it, less a margin so the node is never drained
# for "Low RealMemory".
MEM=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -n 1)
MEM=${MEM:-1024}
MEM=$(( MEM * 9 / 10 ))
[ "$MEM" -ge 1 ] || MEM=1

install -d -m 0755 "$CONF_DIR" "$LOG_DIR" "$CTLD_SPOOL" "$SLURMD_SPOOL"

NEW_CONF=$(mktemp /tmp/slurm.conf.XXXXXX)
trap 'rm -f "$NEW_CONF"' EXIT
cat >"$NEW_CONF" <<EOF
# Written by .ci/slurm-up.sh: a single-node cluster for CI and tests.
ClusterName=ci
SlurmctldHost=$NODE(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
SchedulerType=sched/backfill
# start queued batch jobs (array tasks) as soon as CPUs free up (default 3 s)
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MailProg=/bin/true
StateSaveLocation=$CTLD_SPOOL
SlurmdSpoolDir=$SLURMD_SPOOL
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MaxArraySize=10001
MinJobAge=300
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
CONF_CHANGED=0
if ! cmp -s "$NEW_CONF" "$CONF"; then
  install -m 0644 "$NEW_CONF" "$CONF"
  CONF_CHANGED=1
fi

# ---- daemons ---------------------------------------------------------------
ctld_up() { scontrol ping 2>/dev/null | grep -q 'is UP'; }

ctld_running() { pid_alive "$CTLD_PID" slurmctld || ctld_up || name_alive slurmctld; }
slurmd_running() { pid_alive "$SLURMD_PID" slurmd || name_alive slurmd; }

if ctld_running; then
  if [ "$CONF_CHANGED" -eq 1 ]; then scontrol reconfigure >/dev/null 2>&1 || true; fi
else
  # Not running (fresh machine, or its daemons were ended): start with an
  # empty queue (-c) so jobs left over from an earlier run are not recovered.
  rm -f "$CTLD_PID"
  slurmctld -c </dev/null >>"$LOG_DIR/slurmctld.start.log" 2>&1 ||
    fail "slurmctld exited at start" "$LOG_DIR/slurmctld.start.log" "$LOG_DIR/slurmctld.log"
fi
for _ in $(seq 1 $(( WAIT_SECS * 5 ))); do ctld_up && break; sleep 0.2; done
ctld_up || fail "slurmctld does not answer scontrol ping" \
  "$LOG_DIR/slurmctld.start.log" "$LOG_DIR/slurmctld.log"

slurmd_started() { scontrol show node "$NODE" 2>/dev/null | grep -o 'SlurmdStartTime=[^ ]*' || true; }
if ! slurmd_running; then
  before=$(slurmd_started)
  rm -f "$SLURMD_PID"
  slurmd </dev/null >>"$LOG_DIR/slurmd.start.log" 2>&1 ||
    fail "slurmd exited at start" "$LOG_DIR/slurmd.start.log" "$LOG_DIR/slurmd.log"
  # the controller may still show the node idle from before: wait until this
  # slurmd has registered
  for _ in $(seq 1 $(( WAIT_SECS * 5 ))); do
    [ "$(slurmd_started)" != "$before" ] && break
    sleep 0.2
  done
fi

# ---- wait for the node -------------------------------------------------------
STATE=
last_resume=-100
for i in $(seq 1 $(( WAIT_SECS * 2 ))); do
  STATE=$(sinfo -h -n "$NODE" -o %T 2>/dev/null | head -n 1 || true)
  case "$STATE" in
    idle|mixed|allocated|completing) break ;;
    *down*|*drain*|*fail*)
      # slurmd is registered (no "*") but the node was left down/drained,
      # e.g. after an unexpected reboot: put it back in service.
      if [ $(( i - last_resume )) -ge 6 ] && [ "${STATE%\*}" = "$STATE" ]; then
        scontrol update nodename="$NODE" state=resume >/dev/null 2>&1 || true
        last_resume=$i
      fi ;;
  esac
  if [ $(( i % 10 )) -eq 0 ] && ! slurmd_running; then
    fail "slurmd died" "$LOG_DIR/slurmd.start.log" "$LOG_DIR/slurmd.log"
  fi
  sleep 0.5
done
case "$STATE" in
  idle|mixed|allocated|completing) ;;
  *)
    reason=$(sinfo -h -n "$NODE" -o %E 2>/dev/null || true)
    fail "node $NODE is '${STATE:-unknown}' after ${WAIT_SECS}s${reason:+ (reason: $reason)}" \
      "$LOG_DIR/slurmd.log" "$LOG_DIR/slurmctld.log" ;;
esac

NCPUS=$(sinfo -h -n "$NODE" -o %c 2>/dev/null | head -n 1 || true)
echo "slurm: up ($NODE, ${NCPUS:-$CPUS} CPUs)"
