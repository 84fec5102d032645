#!/usr/bin/env bash
# A one-node SLURM cluster on localhost, everything in a scratch folder (for tests and trials).
#
#   bash scripts/slurm_localhost.sh start DIR    # config DIR/slurm.conf, daemons started, waits for 'idle'
#   export SLURM_CONF=DIR/slurm.conf             # then sbatch / squeue / sinfo talk to that cluster
#   bash scripts/slurm_localhost.sh stop DIR     # cancels its jobs, stops the daemons it started
#
# Needs Debian's slurm-wlm and munge (scripts/setup.sh installs them as root) and root (SlurmUser
# and SlurmdUser are root; munged runs as user munge). No systemd: munged (reused when one already
# answers), slurmctld -D and slurmd -D run in the background; their PIDs are kept in DIR/pids/ and
# only those are stopped. Ports are picked free at start, so clusters in other folders can coexist.
# Exit status: 0 ok; 1 the cluster could not start (the reason on stderr, logs in DIR); 2 usage.
set -uo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
CMD=$1
mkdir -p "$2" 2>/dev/null || { echo "slurm_localhost: cannot create $2" >&2; exit 1; }
DIR=$(cd "$2" && pwd)
CONF="$DIR/slurm.conf"
PIDS="$DIR/pids"
export SLURM_CONF="$CONF"
TIMEOUT=${SLURM_LOCALHOST_TIMEOUT:-60}

log() { echo "slurm_localhost: $*"; }
fail() {
    echo "slurm_localhost: ERROR: $*" >&2
    for f in slurmctld.log slurmd.log munged.log; do
        [ -s "$DIR/$f" ] && { echo "--- last lines of $DIR/$f" >&2; tail -n 8 "$DIR/$f" >&2; }
    done
    stop_daemons
    exit 1
}

stop_daemons() {
    if [ -f "$PIDS/slurmctld" ] && command -v scancel >/dev/null 2>&1; then
        timeout 10 scancel --quiet --user "$(id -un)" >/dev/null 2>&1 || true   # only this cluster's jobs
        sleep 0.5
    fi
    local name pid i alive
    # TERM to all daemons we started at once (munged last would only matter for new requests), then wait.
    declare -A pids=()
    for name in slurmd slurmctld munged; do
        [ -f "$PIDS/$name" ] || continue
        pid=$(cat "$PIDS/$name")
        if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
            pids[$name]=$pid
            kill -TERM "$pid" 2>/dev/null || true
        fi
        rm -f "$PIDS/$name"
    done
    for i in $(seq 1 100); do
        alive=0
        for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
        [ "$alive" -eq 0 ] && break
        sleep 0.1
    done
    for name in "${!pids[@]}"; do
        pid=${pids[$name]}
        if kill -0 "$pid" 2>/dev/null; then
            kill -KILL "$pid" 2>/dev/null || true; log "$name ($pid) killed after 10 s"
        else
            log "$name ($pid) stopped"
        fi
    done
}

munge_ok() { command -v munge >/dev/null && munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

free_port() {
    /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

start() {
    local t0=$SECONDS missing=() b
    for b in slurmctld slurmd sbatch sinfo munged munge; do
        command -v "$b" >/dev/null 2>&1 || missing+=("$b")
    done
    [ ${#missing[@]} -eq 0 ] || { echo "slurm_localhost: ERROR: not installed: ${missing[*]} (apt-get install slurm-wlm munge)" >&2; exit 1; }
    [ "$(id -u)" -eq 0 ] || { echo "slurm_localhost: ERROR: needs root (SlurmdUser=root, munged as user munge)" >&2; exit 1; }
    if [ -f "$PIDS/slurmctld" ] && kill -0 "$(cat "$PIDS/slurmctld")" 2>/dev/null; then
        echo "slurm_localhost: ERROR: a cluster is already running from $DIR (stop it first)" >&2; exit 1
    fi
    mkdir -p "$PIDS" "$DIR/state" "$DIR/spool"

    # munge: reuse a running munged, else start one as user munge.
    if munge_ok; then
        log "munged: already running, reused"
    else
        [ -r /etc/munge/munge.key ] || fail "no /etc/munge/munge.key (reinstall munge)"
        install -d -o munge -g munge -m 0755 /run/munge
        : > "$DIR/munged.log"; chown munge:munge "$DIR/munged.log"
        setpriv --reuid=munge --regid=munge --clear-groups \
            /usr/sbin/munged -F --log-file="$DIR/munged.log" --pid-file=/run/munge/munged.pid \
            </dev/null >/dev/null 2>&1 &
        echo $! > "$PIDS/munged"
        for _ in $(seq 1 50); do munge_ok && break; sleep 0.1; done
        munge_ok || fail "munged did not start"
        log "munged: started (pid $(cat "$PIDS/munged"))"
    fi

    local node mem_kb mem ctl_port d_port
    node=$(hostname)
    mem_kb=$(awk '/^MemAvailable:/ {print $2}' /proc/meminfo)
    mem=$(( mem_kb / 1024 / 2 ))          # MB, well below the free memory
    [ "$mem" -ge 500 ] || mem=500
    ctl_port=$(free_port); d_port=$(free_port)
    while [ "$d_port" = "$ctl_port" ]; do d_port=$(free_port); done
    cat > "$CONF" <<EOF
# written by bie_mpi scripts/slurm_localhost.sh (one node on localhost)
ClusterName=bie_local
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool/slurmd-%n
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 Sockets=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
    slurmctld -D -c </dev/null >"$DIR/slurmctld.out" 2>&1 &
    echo $! > "$PIDS/slurmctld"
    slurmd -D -c -N "$node" </dev/null >"$DIR/slurmd.out" 2>&1 &
    echo $! > "$PIDS/slurmd"

    local state=""
    while [ $((SECONDS - t0)) -lt "$TIMEOUT" ]; do
        kill -0 "$(cat "$PIDS/slurmctld")" 2>/dev/null || fail "slurmctld exited: $(tail -n 3 "$DIR/slurmctld.out" | tr '\n' ' ')"
        kill -0 "$(cat "$PIDS/slurmd")" 2>/dev/null || fail "slurmd exited: $(tail -n 3 "$DIR/slurmd.out" | tr '\n' ' ')"
        state=$(timeout 5 sinfo -h -n "$node" -o %T 2>/dev/null | head -n 1)
        [ "$state" = idle ] && break
        sleep 0.3
    done
    [ "$state" = idle ] || fail "node $node not idle after $TIMEOUT s (state '${state:-none}')"
    log "cluster up in $((SECONDS - t0)) s: node $node idle, ports $ctl_port/$d_port, RealMemory=$mem MB"
    log "export SLURM_CONF=$CONF"
}

case "$CMD" in
    start) start ;;
    stop) stop_daemons; log "stopped ($DIR)" ;;
    *) usage ;;
esac
