#!/usr/bin/env bash
# A one-node SLURM test cluster on this machine (127.0.0.1), for tests/cluster/test_slurm.py
# and for trying profiles/slurm by hand. Needs root (it installs packages and runs daemons).
#
#   tests/cluster/slurm-cluster.sh start    install slurm-wlm + munge if missing, write slurm.conf,
#                                           start munged, slurmctld, slurmd; wait for the node idle
#   tests/cluster/slurm-cluster.sh stop     stop the daemons this script started, remove its files
#   tests/cluster/slurm-cluster.sh status   exit 0 when the cluster answers, print sinfo
# Exit status 3: the packages are missing and apt-get could not install them (no registry).
#
# The config goes where every SLURM command looks, /etc/slurm/slurm.conf (a job's srun does not
# see a SLURM_CONF set at submission), marked as this script's: an existing slurm.conf of a
# real installation is never overwritten, and `stop` removes only its own. State, spool, logs
# and pid files live in $GSM_SLURM_DIR (default /tmp/gsm-slurm). The node offers the CPUs
# `nproc` reports and the memory `slurmd -C` detects; there is no accounting database (jobs
# are tracked with squeue).
set -euo pipefail

DIR=${GSM_SLURM_DIR:-/tmp/gsm-slurm}
CONF=/etc/slurm/slurm.conf
MARK="# Written by tests/cluster/slurm-cluster.sh"
NODE=gsmnode          # slurmd is started as this node whatever the host is called
PARTITION=debug       # the test cluster's only partition, the default one
MUNGE_SOCKET=/run/munge/munge.socket.2

die() { echo "slurm-cluster: $*" >&2; exit 1; }

install_packages() {
    local missing=()
    command -v slurmctld >/dev/null || missing+=(slurm-wlm)
    command -v munged >/dev/null || missing+=(munge)
    [ ${#missing[@]} -eq 0 ] && return 0
    command -v apt-get >/dev/null || die "slurm-wlm and munge are missing and there is no apt-get to install them"
    echo "slurm-cluster: installing ${missing[*]} with apt-get" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq "${missing[@]}" >"$DIR/apt.log" 2>&1 \
        || { apt-get update -qq >>"$DIR/apt.log" 2>&1 && apt-get install -y -qq "${missing[@]}" >>"$DIR/apt.log" 2>&1; } \
        || { echo "slurm-cluster: apt-get install ${missing[*]} failed: $(tail -n 3 "$DIR/apt.log")" >&2; exit 3; }
}

write_conf() {
    local cpus memory
    cpus=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)  # nproc obeys these; a caller's 1 made a 1-CPU node
    memory=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
    [ -n "$memory" ] || die "slurmd -C reported no RealMemory"
    if [ -f "$CONF" ] && ! grep -qx "$MARK" "$CONF"; then
        die "$CONF exists and is not this script's: not touching a real SLURM installation"
    fi
    mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$(dirname "$CONF")"
    cat >"$CONF" <<EOF
$MARK
# a one-node test cluster on 127.0.0.1, no accounting; files under $DIR
ClusterName=gsmtest
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
# no cgroups in a container: track processes by parent id, do not bind tasks
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# cores are the consumable: two 1-CPU jobs or one 2-task MPI job at a time
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# a fast test: finished jobs stay visible to squeue for 5 min, nodes are polled often
MinJobAge=300
SlurmdTimeout=30
# the node as this machine offers it (nproc may be fewer CPUs than the hardware has)
SlurmdParameters=config_overrides
NodeName=$NODE NodeAddr=127.0.0.1 NodeHostname=$NODE CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=$PARTITION Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

running() {  # pid file $1 names a live process
    [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

node_state() {
    sinfo -h -N -n "$NODE" -o %T 2>/dev/null || true
}

# MPICH's shared-memory segments that no live process maps: leftovers of MPI runs killed while
# starting (the reliability tests SIGKILL drivers; a live job's segment is unlinked once its ranks
# have attached). With 124 of them in /dev/shm, 2-rank srun steps failed in MPI_Init twice in a row
# ("message truncated", "invalid parameter" in the UCX address exchange); whether they are the
# cause is not established, but they are garbage either way.
remove_orphan_mpich_segments() {
    local mapped seg
    mapped=$(cat /proc/[0-9]*/maps 2>/dev/null | grep -o 'mpich_shm_[0-9a-f_]*' | sort -u || true)
    for seg in /dev/shm/mpich_shm_*; do
        [ -e "$seg" ] || continue
        grep -qx "$(basename "$seg")" <<<"$mapped" || rm -f "$seg"
    done
}

start() {
    [ "$(id -u)" -eq 0 ] || die "must run as root (it installs packages and starts daemons)"
    mkdir -p "$DIR"
    remove_orphan_mpich_segments
    install_packages
    write_conf
    if ! [ -S "$MUNGE_SOCKET" ] || ! munge -n </dev/null >/dev/null 2>&1; then
        install -d -o munge -g munge -m 0755 /run/munge
        runuser -u munge -- munged --pid-file=/run/munge/munged.pid
        echo started >"$DIR/munged.started"
    fi
    running "$DIR/slurmctld.pid" || slurmctld
    running "$DIR/slurmd.pid" || slurmd -N "$NODE"
    local state=""
    for _ in $(seq 60); do
        state=$(node_state)
        case $state in
            idle | mixed | allocated) break ;;
            drain* | down*) scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true ;;
        esac
        sleep 1
    done
    case $state in
        idle | mixed | allocated) ;;
        *) die "node $NODE is '${state:-not reported}' after 60 s; see $DIR/log/slurmctld.log and slurmd.log" ;;
    esac
    echo "slurm-cluster: node $NODE $state, partition $PARTITION ($CONF)" >&2
}

stop_daemon() {  # stop_daemon NAME PIDFILE: TERM, wait up to 20 s, then KILL
    local pid
    running "$2" || return 0
    pid=$(cat "$2")
    kill "$pid"
    for _ in $(seq 20); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 1
    done
    echo "slurm-cluster: $1 ($pid) ignored TERM; killing it" >&2
    kill -9 "$pid" 2>/dev/null || true
}

stop() {
    local ours=""
    [ -f "$CONF" ] && grep -qx "$MARK" "$CONF" && ours=yes
    [ -n "$ours" ] && { scancel --quiet --partition="$PARTITION" 2>/dev/null || true; }
    stop_daemon slurmd "$DIR/slurmd.pid"
    stop_daemon slurmctld "$DIR/slurmctld.pid"
    [ -f "$DIR/munged.started" ] && stop_daemon munged /run/munge/munged.pid
    [ -n "$ours" ] && rm -f "$CONF"
    rm -rf "$DIR"
}

case ${1:-} in
    start) start ;;
    stop) stop ;;
    status) scontrol ping >/dev/null 2>&1 && sinfo -N ;;
    *) die "usage: $0 start|stop|status" ;;
esac
