#!/usr/bin/env bash
# The cluster path, proven on a real scheduler: stands up a one-machine Slurm
# cluster (this host, its cores; state, spool and logs in a temporary folder),
# submits scripts/slurm-sweep.sh as a 4-task array for a grid study and for a
# Sobol study, waits for their merge jobs, checks that each merged folder holds
# the same results as an unsharded run (`cabsweep compare`: configurations,
# sensitivity evaluations and sensitivity.parquet, bit for bit), and stops every
# daemon it started.
#
#   sudo scripts/slurm-local-test.sh [CABSWEEP_BINARY]   # default target/release/cabsweep
#
# Needs root (slurmd runs jobs as root here); installs Debian's slurmctld,
# slurmd, slurm-client and munge when they are missing. GRID and SOBOL name the
# studies (defaults: studies/seat-tuning.toml, 297 configurations, and the tests'
# Sobol study of 6144 evaluations); TASKS the array size (4).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-${CABSWEEP:-$repo/target/release/cabsweep}}")
grid=$(realpath "${GRID:-$repo/studies/seat-tuning.toml}")
sobol=$(realpath "${SOBOL:-$repo/crates/cabsweep/tests/data/sobol-small.toml}")
tasks=${TASKS:-4}
timeout_s=${TIMEOUT:-900}

say() { echo "slurm-local-test: $*" >&2; }
[[ $EUID -eq 0 ]] || { say "run as root (the daemons and jobs run as root)"; exit 2; }
[[ -x $bin ]] || { say "no cabsweep binary at $bin; build it first"; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
    ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurmctld slurmd slurm-client munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

work=$(mktemp -d /tmp/cabsweep-slurm.XXXXXX)
mkdir -p "$work"/{state,spool,log,run,single}
host=$(hostname -s)
cpus=$(nproc)
conf=$work/slurm.conf
cat >"$conf" <<EOF
ClusterName=cabsweep-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host CPUs=$cpus RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$conf

munge_pid=""
stop() {
    local rc=$?
    for f in "$work/slurmd.pid" "$work/slurmctld.pid"; do
        [[ -s $f ]] && kill "$(cat "$f")" 2>/dev/null || true
    done
    [[ -n $munge_pid ]] && kill "$munge_pid" 2>/dev/null || true
    sleep 1
    if [[ $rc -ne 0 ]]; then
        say "failed; logs in $work/log and $work/run"
        tail -n 20 "$work"/log/*.log "$work"/run/*.log 2>/dev/null >&2 || true
    else
        rm -rf "$work"
    fi
}
trap stop EXIT

# munge: use a running munged, else start one with the key in /etc/munge.
if ! (munge -n | unmunge) >/dev/null 2>&1; then
    if [[ ! -s /etc/munge/munge.key ]]; then
        install -d -o munge -g munge -m 700 /etc/munge
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
    install -d -o munge -g munge /run/munge /var/log/munge /var/lib/munge
    rm -f /run/munge/munged.pid
    su -s /bin/sh munge -c "/usr/sbin/munged --pid-file=/run/munge/munged.pid"
    for _ in $(seq 50); do [[ -s /run/munge/munged.pid ]] && break; sleep 0.1; done
    munge_pid=$(cat /run/munge/munged.pid)
    (munge -n | unmunge) >/dev/null || { say "munged does not answer"; exit 1; }
fi

slurmctld -f "$conf"
slurmd -f "$conf"
for _ in $(seq 120); do
    state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1 || true)
    [[ $state == idle* ]] && break
    sleep 0.5
done
[[ $state == idle* ]] || { say "the node did not come up (state '${state:-none}')"; exit 1; }
say "cluster up: $host, $cpus CPUs"

cd "$work/run"
for study in "$grid" "$sobol"; do
    sbatch --array=0-$((tasks - 1)) --cpus-per-task=1 --mem=500M \
        --export=ALL,CABSWEEP="$bin" "$repo/scripts/slurm-sweep.sh" "$study" >/dev/null
done
deadline=$((SECONDS + timeout_s))
# The array tasks, then the merge jobs they submit: wait until the queue is empty
# and both merged folders are complete.
names=()
for study in "$grid" "$sobol"; do
    names+=("$(sed -n 's/^name *= *"\(.*\)".*/\1/p' "$study" | head -n 1)")
done
while true; do
    pending=$(squeue -h | wc -l)
    done_count=0
    for n in "${names[@]}"; do
        grep -q '"complete": true' "results/$n/manifest.json" 2>/dev/null && done_count=$((done_count + 1))
    done
    [[ $pending -eq 0 && $done_count -eq ${#names[@]} ]] && break
    if [[ $pending -eq 0 && $done_count -lt ${#names[@]} && -n ${idle_since:-} && $SECONDS -gt $((idle_since + 20)) ]]; then
        say "the queue is empty but not every merge finished"; exit 1
    fi
    [[ $pending -eq 0 ]] && idle_since=${idle_since:-$SECONDS} || idle_since=""
    ((SECONDS < deadline)) || { say "timed out after ${timeout_s} s"; squeue >&2; exit 1; }
    sleep 1
done
say "merged: ${names[*]}"

status=0
for i in 0 1; do
    study=$([[ $i -eq 0 ]] && echo "$grid" || echo "$sobol")
    n=${names[$i]}
    ls -d results/"$n"-shard-*-of-"$tasks" >/dev/null
    "$bin" run "$study" --out "$work/single/$n" --quiet --no-plots >/dev/null
    if "$bin" compare "results/$n" "$work/single/$n"; then
        say "$n: the merge of $tasks Slurm tasks equals an unsharded run"
    else
        status=1
    fi
done
[[ -d results/${names[0]}/plots ]] || { say "the merge drew no plots"; status=1; }
exit $status
