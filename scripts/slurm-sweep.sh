#!/usr/bin/env bash
# Run one cabsweep study as a Slurm job array: task I of N evaluates shard I/N
# of the grid into results/<study>-shard-I-of-N. When every task is done, join
# them with the merge job this script submits (it waits on the array).
#
#   sbatch --array=0-15 scripts/slurm-sweep.sh studies/overnight-1e7.toml
#
# Each task resumes its own shard if it is re-run (a requeued or failed task
# continues where it stopped). Set CABSWEEP to the binary if it is not on PATH.
#SBATCH --job-name=cabsweep
#SBATCH --cpus-per-task=8
#SBATCH --mem=2G
#SBATCH --time=12:00:00
#SBATCH --output=cabsweep-%A_%a.log
set -euo pipefail

study=${1:?usage: sbatch --array=0-(N-1) scripts/slurm-sweep.sh STUDY.toml}
bin=${CABSWEEP:-cabsweep}

if [[ -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    echo "not a Slurm array task: submit with sbatch --array=0-(N-1) $0 $study" >&2
    exit 2
fi

# --resume continues a shard that an earlier attempt left unfinished, and starts
# afresh where there is nothing yet; exit codes 3 (some configurations failed) and
# 4 (the verification corrected some) are completed shards.
set +e
"$bin" run "$study" --shard slurm --resume --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet
rc=$?
set -e
if [[ $rc -ne 0 && $rc -ne 3 && $rc -ne 4 ]]; then
    exit $rc
fi

# The lowest task submits the merge, to run once every task of the array is done.
if [[ "${SLURM_ARRAY_TASK_ID}" == "${SLURM_ARRAY_TASK_MIN:-0}" ]]; then
    name=$(sed -n 's/^name *= *"\(.*\)".*/\1/p' "$study" | head -n 1)
    count=${SLURM_ARRAY_TASK_COUNT:?}
    sbatch --dependency="afterany:${SLURM_ARRAY_JOB_ID}" --job-name=cabsweep-merge \
        --output="cabsweep-merge-%j.log" \
        --wrap="$bin merge results/${name}-shard-*-of-${count} --out results/${name} --force"
fi
