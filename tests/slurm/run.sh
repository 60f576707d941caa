#!/usr/bin/env bash
# A real SLURM run of the smoke workflow (or of any config) through workflow/profiles/slurm.
#
#   bash tests/slurm/run.sh [REFERENCE_DIR]
#   STO_SLURM_CONFIG=config/robots_smoke.yaml STO_SLURM_TARGETS="robots robots_map" \
#       bash tests/slurm/run.sh
#
# 1. installs Debian's slurm-wlm and munge (apt-get; needs root) unless already there;
# 2. starts a single-node cluster on this machine, every daemon in the foreground of a
#    background job so that its process id is known: munged (private key and socket),
#    slurmctld and slurmd (accounting off, MinJobAge one day, so the executor plugin's
#    status command is squeue). The plugin clears every SLURM_* variable in its jobs, so
#    srun there reads the default /etc/slurm/slurm.conf: the script writes it (refusing
#    to replace one it did not write) and removes it at the end;
# 3. runs `snakemake --workflow-profile workflow/profiles/slurm --configfile
#    $STO_SLURM_CONFIG $STO_SLURM_TARGETS` in a temporary copy of the workflow;
# 4. checks that its tables equal those of a local `snakemake -j2` run of the same config
#    (REFERENCE_DIR: the work directory of such a run, e.g. the e2e test's; without it the
#    local run is made here) with tests/slurm/compare_tables.py;
# 5. stops every daemon it started, by process id (trap on EXIT); interrupted, it first stops
#    Snakemake and cancels the cluster's jobs, and last kills what the jobs left (slurmstepd
#    and job steps outlive slurmd): the processes holding a socket of the cluster's spool
#    directory or working in the run's directory.
#
# Environment: STO_PYTHON (default: python3 on PATH, which must import sto and snakemake),
# STO_SLURM_CONFIG (the config file, default config/smoke.yaml; the local reference run
# uses it too), STO_SLURM_TARGETS (space-separated targets, default: the config's default),
# STO_SLURM_PORT (slurmctld port, default 6817; slurmd uses the next one), STO_SLURM_KEEP=1
# keeps the temporary directory (logs) for inspection, STO_SLURM_WORKDIR=DIR runs the
# workflow copy in DIR (new or empty; kept, so that its outputs can be compared further:
# tests/e2e/test_reproducible.py compares every byte). Exit status 0: the tables agree.
set -euo pipefail

REPO="$(cd "$(dirname "$0")/../.." && pwd)"
PY="${STO_PYTHON:-python3}"
PORT="${STO_SLURM_PORT:-6817}"
CONFIG="${STO_SLURM_CONFIG:-config/smoke.yaml}"
read -r -a TARGETS <<<"${STO_SLURM_TARGETS:-}"
REFERENCE="${1:-}"
T0=$(date +%s)

say() { echo "[slurm-run $(($(date +%s) - T0)) s] $*" >&2; }

if [ "$(id -u)" != 0 ]; then
    echo "tests/slurm/run.sh: needs root (apt-get, munged, slurmd)" >&2
    exit 2
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq slurm-wlm munge >/dev/null
fi

WORK="$(mktemp -d /tmp/sto-slurm.XXXXXX)"
PIDS=()
SMK_PID=
SLURM_CONF_PATH=/etc/slurm/slurm.conf
MARK="# written by sto tests/slurm/run.sh"
CONF_WRITTEN=
cleanup() {
    local rc=$?
    # a second INT or TERM (a user pressing Ctrl-C again, a test's timeout after a kill)
    # must not cut the cleanup short and leave the daemons running
    trap '' INT TERM
    # interrupted (or failed) with the workflow still running: stop Snakemake, then cancel
    # the cluster's jobs (their processes belong to slurmstepd, not to this script, and
    # would outlive the daemons), then the daemons
    if [ -n "$SMK_PID" ] && kill -0 "$SMK_PID" 2>/dev/null; then
        kill "$SMK_PID" 2>/dev/null || true
        for _ in $(seq 100); do kill -0 "$SMK_PID" 2>/dev/null || break; sleep 0.2; done
        kill -9 "$SMK_PID" 2>/dev/null || true
    fi
    if [ "${#PIDS[@]}" -ge 3 ]; then
        squeue -h -t PENDING,RUNNING,SUSPENDED,CONFIGURING -o %i 2>/dev/null \
            | xargs -r scancel --full 2>/dev/null || true
        for _ in $(seq 50); do
            [ -z "$(squeue -h -t RUNNING,COMPLETING -o %i 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    # stop the daemons we started, newest first, by process id only
    for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
        kill "${PIDS[i]}" 2>/dev/null || true
    done
    for pid in "${PIDS[@]}"; do
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    done
    # what the cancelled jobs left running (slurmstepd and the job steps can outlive
    # slurmd): every process holding a socket of this cluster's spool directory (each
    # slurmstepd listens on one there), or working in the run's own directory (new or
    # empty at the start)
    local socks
    socks=" $(awk -v d="$WORK/spool/" 'index($8, d) == 1 {printf "socket:[%s] ", $7}' \
        /proc/net/unix 2>/dev/null) "
    for proc in /proc/[0-9]*; do
        local hit= cwd fd link
        cwd="$(readlink "$proc/cwd" 2>/dev/null)" || continue
        case "$cwd" in "${RUN_DIR:-/nonexistent}" | "${RUN_DIR:-/nonexistent}"/*) hit=1 ;; esac
        for fd in "$proc"/fd/*; do
            link="$(readlink "$fd" 2>/dev/null)" || continue
            case "$link" in socket:\[*\]) ;; *) continue ;; esac
            case "$socks" in *" $link "*) hit=1 ;; esac
        done 2>/dev/null
        if [ -n "$hit" ]; then kill -9 "${proc#/proc/}" 2>/dev/null || true; fi
    done
    if [ "$rc" != 0 ]; then
        for f in "$WORK"/slurmctld.log "$WORK"/slurmd.log "$WORK"/snakemake-slurm.log \
            $(find "${RUN_DIR:-$WORK/slurm}/.snakemake/slurm_logs" -name '*.log' 2>/dev/null | head -n 2); do
            [ -f "$f" ] && { echo "== $f" >&2; tail -n 40 "$f" >&2; }
        done
    fi
    if [ -n "$CONF_WRITTEN" ]; then rm -f "$SLURM_CONF_PATH"; fi
    if [ "${STO_SLURM_KEEP:-0}" = 1 ]; then say "kept $WORK"; else rm -rf "$WORK"; fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# -- munge: own key and socket, so a system munged (if any) is left alone ------------------
mkdir -p "$WORK/munge" "$WORK/state" "$WORK/spool"
chmod 700 "$WORK" "$WORK/munge"
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
SOCK="$WORK/munge/munge.socket"
munged --foreground --force --key-file="$WORK/munge/munge.key" --socket="$SOCK" \
    --pid-file="$WORK/munge/munged.pid" --seed-file="$WORK/munge/munged.seed" \
    --log-file="$WORK/munge/munged.log" 2>"$WORK/munged.stderr" &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$SOCK" ] && break; sleep 0.1; done
[ -S "$SOCK" ] || { echo "munged did not start" >&2; exit 1; }

# -- slurm.conf: one node (this machine as slurmd -C sees it), accounting off ---------------
NODE_LINE="$(slurmd -C | head -n 1)"
NODE="$(hostname -s)"
if [ -e "$SLURM_CONF_PATH" ] && ! grep -qF "$MARK" "$SLURM_CONF_PATH"; then
    echo "tests/slurm/run.sh: $SLURM_CONF_PATH exists and is not ours; not replacing it" >&2
    exit 2
fi
mkdir -p "$(dirname "$SLURM_CONF_PATH")"
CONF_WRITTEN=1
cat >"$SLURM_CONF_PATH" <<EOF
$MARK (removed at its end)
ClusterName=sto-test
SlurmctldHost=$NODE
SlurmUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# finished jobs stay visible to squeue for a day: the plugin's squeue status command
MinJobAge=86400
ReturnToService=2
$NODE_LINE
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i 2>"$WORK/slurmctld.stderr" &
PIDS+=($!)
slurmd -D 2>"$WORK/slurmd.stderr" &
PIDS+=($!)
for _ in $(seq 100); do
    state="$(sinfo -h -N -o %t 2>/dev/null | head -n 1 || true)"
    [ "$state" = idle ] && break
    sleep 0.2
done
[ "$state" = idle ] || { echo "node not idle (sinfo: '$state')" >&2; exit 1; }
say "cluster up: node $NODE idle, MinJobAge $(scontrol show config | awk '/^MinJobAge/ {print $3}') s"

# -- the smoke workflow through the profile ----------------------------------------------
copy() {
    mkdir -p "$1"
    cp -r "$REPO/Snakefile" "$REPO/config" "$REPO/workflow" "$1/"
}
RUN_DIR="$(realpath -m "${STO_SLURM_WORKDIR:-$WORK/slurm}")"
if [ -n "${STO_SLURM_WORKDIR:-}" ] && [ -n "$(ls -A "$RUN_DIR" 2>/dev/null)" ]; then
    echo "tests/slurm/run.sh: STO_SLURM_WORKDIR=$RUN_DIR is not empty" >&2
    exit 2
fi
copy "$RUN_DIR"
[ -f "$REPO/$CONFIG" ] || { echo "tests/slurm/run.sh: no config $REPO/$CONFIG" >&2; exit 2; }
say "snakemake --workflow-profile workflow/profiles/slurm --configfile $CONFIG ${TARGETS[*]}"
# in the background and waited for, so that a TERM reaches the trap at once
(
    cd "$RUN_DIR"
    MPLBACKEND=Agg exec "$PY" -m snakemake --workflow-profile workflow/profiles/slurm \
        --configfile "$CONFIG" --slurm-no-account \
        --default-resources slurm_partition=debug mem_mb=1000 runtime=30 \
        ${TARGETS[@]+-- "${TARGETS[@]}"} >"$WORK/snakemake-slurm.log" 2>&1
) &
SMK_PID=$!
wait "$SMK_PID"
SMK_PID=
T_SLURM=$(($(date +%s) - T0))
NJOBS="$(squeue -h --states=all -o %i | wc -l)"
say "slurm run done: $NJOBS SLURM jobs"

if [ -z "$REFERENCE" ]; then
    copy "$WORK/local"
    say "local reference: snakemake -j2 --configfile $CONFIG ${TARGETS[*]}"
    (cd "$WORK/local" && MPLBACKEND=Agg "$PY" -m snakemake -j2 --configfile "$CONFIG" \
        --quiet ${TARGETS[@]+-- "${TARGETS[@]}"} >"$WORK/snakemake-local.log" 2>&1)
    REFERENCE="$WORK/local"
fi
"$PY" "$REPO/tests/slurm/compare_tables.py" "$REFERENCE" "$RUN_DIR"
T_LOCAL=$(($(date +%s) - T0 - T_SLURM))
say "tables agree with the local run (slurm part ${T_SLURM} s, local part ${T_LOCAL} s, total $(($(date +%s) - T0)) s)"
