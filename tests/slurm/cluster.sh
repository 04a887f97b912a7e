#!/usr/bin/env bash
# Single-node Slurm cluster for CI tests (Debian slurm-wlm 22.05, run as root,
# no systemd: munged, slurmctld and slurmd are started by hand).
#
#   tests/slurm/cluster.sh start STATE_DIR   # install if missing, start, wait until idle
#   tests/slurm/cluster.sh stop  STATE_DIR   # cancel jobs, stop daemons (idempotent)
#
# Everything (slurm.conf, munge key and socket, spool/state dirs, logs, pid
# files) lives under STATE_DIR. Nothing is exported to the caller: client
# commands (sbatch, squeue, scontrol, sinfo, scancel) need
#   export SLURM_CONF=STATE_DIR/slurm.conf
# Each start wipes the previous job state (job ids start again at 1).
# Optional: SLURM_CLUSTER_PORT (default 6817; slurmd uses PORT+1),
# SLURM_START_TIMEOUT (default 60 s until the node is idle).
# Typical use:  trap 'tests/slurm/cluster.sh stop "$d"' EXIT; tests/slurm/cluster.sh start "$d"
set -euo pipefail

cmd=${1:-}; dir=${2:-}
if [[ $cmd != start && $cmd != stop || -z $dir ]]; then
  echo "usage: $0 start|stop STATE_DIR" >&2; exit 2
fi
[[ $cmd == stop && ! -d $dir ]] && { echo "no cluster in $dir"; exit 0; }
mkdir -p "$dir"; dir=$(cd "$dir" && pwd)
conf=$dir/slurm.conf; run=$dir/run; log=$dir/log; msock=$dir/munge/munge.socket.2
export SLURM_CONF=$conf   # for this script's own client calls only

# Is the process in pid file $1 alive and running executable $2? (Debian's
# slurm binaries are alternatives symlinks to slurmctld-wlm etc.)
alive() {
  local pid exe; pid=$(cat "$1" 2>/dev/null) || return 1
  exe=$(readlink "/proc/$pid/exe" 2>/dev/null) || return 1
  [[ $exe == */$2 || $exe == */$2-wlm ]]
}

# Is the process in pid file $1 still running (not a zombie), whatever it is
# exec-ing right now (setsid -> setpriv -> munged)?
running() {
  local pid; pid=$(cat "$1" 2>/dev/null) || return 1
  [[ -r /proc/$pid/stat && $(cut -d' ' -f3 "/proc/$pid/stat" 2>/dev/null) != Z ]]
}

# Stop the daemons named $@ (pid files $run/NAME.pid), all at once: TERM,
# KILL after 10 s, and wait (5 s more at most) until init has reaped them,
# so that pgrep no longer sees them.
stop_daemons() {
  local d pid pids=() i left
  for d; do
    alive "$run/$d.pid" "$d" || continue
    pid=$(cat "$run/$d.pid"); pids+=("$pid"); kill -TERM "$pid" 2>/dev/null || true
  done
  for ((i = 0; i < 150; i++)); do
    left=0; for pid in "${pids[@]}"; do [[ -e /proc/$pid ]] && left=1; done
    ((left)) || break
    if ((i == 100)); then
      for d; do if alive "$run/$d.pid" "$d"; then kill -KILL "$(cat "$run/$d.pid")" || true; fi; done
    fi
    sleep 0.1
  done
  for d; do rm -f "$run/$d.pid"; done
}

if [[ $cmd == stop ]]; then
  if alive "$run/slurmctld.pid" slurmctld && [[ -f $conf ]]; then
    # Cancel every job, then give slurmd up to 15 s to reap the job steps.
    timeout 10 scancel --partition=debug 2>/dev/null || true
    for ((i = 0; i < 30; i++)); do
      [[ -z $(timeout 5 squeue -h -o %i 2>/dev/null) ]] && break; sleep 0.5
    done
  fi
  # Job steps left behind (e.g. slurmctld was already dead): our slurmstepds
  # carry SLURM_CONF=$conf in their environment; kill each with its job tree.
  kill_tree() { local c; for c in $(pgrep -P "$1"); do kill_tree "$c"; done; kill -KILL "$1" 2>/dev/null || true; }
  for p in $(pgrep -f '^slurmstepd: '); do
    if [[ $(readlink "/proc/$p/exe" 2>/dev/null) == */slurmstepd* ]] &&
       tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$conf"; then
      kill_tree "$p"
    fi
  done
  stop_daemons slurmd slurmctld munged
  echo "slurm cluster in $dir stopped"
  exit 0
fi

# ---------------------------------------------------------------- start
t0=$(date +%s%3N)
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
   ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    slurmctld slurmd slurm-client munge >/dev/null
fi
for d in munged slurmctld slurmd; do
  alive "$run/$d.pid" "$d" && { echo "$d already running from $dir; stop it first" >&2; exit 1; }
done

# Fresh state each time. munged wants its dir owned by munge and o+x (for the
# socket), and every parent of it searchable (mktemp -d makes 0700 dirs).
rm -rf "$dir/state" "$dir/spool" "$dir/munge" "$run" "$log"
mkdir -p "$dir/state" "$dir/spool" "$dir/munge" "$run" "$log"
chmod 755 "$dir"
head -c 1024 /dev/urandom > "$dir/munge/munge.key"
chown -R munge:munge "$dir/munge"; chmod 755 "$dir/munge"; chmod 600 "$dir/munge/munge.key"
setpriv --reuid=munge --regid=munge --init-groups test -x "$dir/munge" ||
  { echo "user munge cannot reach $dir/munge: make its parent dirs o+x" >&2; exit 1; }

node=$(hostname -s)
# Hardware exactly as slurmd sees it (CPUs, Boards, Sockets, Cores, Threads,
# RealMemory); a node configured bigger than that would be drained.
hw=$(slurmd -C | head -1 | sed 's/^NodeName=[^ ]* //')
port=${SLURM_CLUSTER_PORT:-6817}
cat > "$conf" <<EOF
ClusterName=plunge-ci
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$msock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$run/slurmctld.slurm.pid
SlurmdPidFile=$run/slurmd.slurm.pid
SlurmctldLogFile=$log/slurmctld.log
SlurmdLogFile=$log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_min_interval=0,batch_sched_delay=0
ReturnToService=2
SlurmctldTimeout=60
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=600
# A job whose dependency can never be met (afterok on a failed job) is
# cancelled instead of pending forever.
DependencyParameters=kill_invalid_depend
MaxArraySize=10001
NodeName=$node NodeHostname=$node NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

# Daemons run in the foreground (-D/-F) in their own session, stdio to
# log/NAME.out (which then holds the whole log, fatal start-up errors too),
# so that $! is the daemon's pid and nothing holds the caller's pipes.
launch() {  # NAME CMD...
  local name=$1; shift
  setsid "$@" </dev/null >>"$log/$name.out" 2>&1 &
  echo $! > "$run/$name.pid"
}
fail() {
  echo "slurm cluster start failed: $*" >&2
  for f in "$log"/*.out; do echo "==> $f <==" >&2; tail -n 25 "$f" >&2; done
  exit 1
}
launch munged setpriv --reuid=munge --regid=munge --init-groups munged -F \
  --socket="$msock" --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
  --seed-file="$dir/munge/munged.seed"   # -F: logs go to stderr, i.e. log/munged.out
for ((i = 0; i < 100; i++)); do
  [[ -S $msock ]] && break; running "$run/munged.pid" || break
  sleep 0.1
done
munge -n --socket="$msock" | unmunge --socket="$msock" >/dev/null || fail "munged not answering"
launch slurmctld slurmctld -D -f "$conf"
launch slurmd slurmd -D -f "$conf" -N "$node"

deadline=$(($(date +%s) + ${SLURM_START_TIMEOUT:-60}))
until [[ $(timeout 5 sinfo -h -n "$node" -o %T 2>/dev/null) == idle ]]; do
  for d in munged slurmctld slurmd; do running "$run/$d.pid" || fail "$d exited"; done
  (($(date +%s) < deadline)) || fail "node $node not idle after ${SLURM_START_TIMEOUT:-60} s: $(sinfo 2>&1)"
  sleep 0.25
done
# Note: slurmctld's first scheduling pass comes ~3 s after it starts, later
# ones on a ~1 s tick (job submit/finish only flags the next tick), so a wave
# of jobs costs >= 1 s and the first job starts ~2 s after this returns.
ms=$(($(date +%s%3N) - t0))
printf 'slurm cluster up in %d.%03d s (node %s idle); use: export SLURM_CONF=%s\n' \
  $((ms / 1000)) $((ms % 1000)) "$node" "$conf"
