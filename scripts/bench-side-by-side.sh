#!/usr/bin/env bash
# cabsweep against the straightforward NumPy dense-grid approach, on the same
# grid, in one run, one after the other on the same machine; prints the ratio
# of configurations per second with all cores busy on both sides.
#
#   scripts/bench-side-by-side.sh [STUDY] [N]
#
# STUDY defaults to studies/design-grid.toml, N (configurations evaluated by
# each side in memory) to 4000. Each pair also times `cabsweep run` on the whole
# study from start to finish (writing, ranking, summary; --no-plots), as a user
# sees it. Then cabsweep alone on a 10^6-configuration grid (MILLION=0 skips it).
# cabsweep computes the full metric set (modes, five refined peaks, every drum
# point, ISO weighting); the baseline only the five road peaks on a 2000-point
# grid.
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-studies/design-grid.toml}
n=${2:-4000}
procs=$(nproc)

python3 -c 'import numpy' 2>/dev/null || python3 -m pip install -q -r scripts/requirements.txt
cargo build --release --quiet --bin cabsweep

# The two sides take turns, PAIRS times (default 3), each turn the median of a few
# timed rounds, and the ratio of every pair is printed, then their median: a
# shared machine's other tenants slow one side or the other at random, and a pair
# measured back to back sees about the same load.
total=$(target/release/cabsweep validate "$study" | sed -n 's/^grid: \([0-9]*\) configurations.*/\1/p')
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
ratios=()
runs=()
for pair in $(seq "${PAIRS:-3}"); do
    ours=$(target/release/cabsweep bench "$study" --limit "$n" --rounds 15)
    theirs=$(python3 scripts/numpy_baseline.py "$study" --procs "$procs" --limit "$n" --rounds 1)
    if [[ $pair == 1 ]]; then echo "$ours"; else grep '^sweep' <<<"$ours"; fi
    echo "$theirs"
    a=$(sed -n "s/^sweep, $procs thread(s): \([0-9.]*\) configurations\/s.*/\1/p" <<<"$ours")
    b=$(sed -n 's/.*, \([0-9.]*\) configurations\/s$/\1/p' <<<"$theirs")
    r=$(python3 -c "print(f'{float($a) / float($b):.1f}')")
    echo "pair $pair: cabsweep $a / numpy $b configurations/s = ${r}x"
    ratios+=("$r")
    start=$(date +%s.%N)
    target/release/cabsweep run "$study" --out "$scratch/run" --force --no-plots -q >/dev/null
    end=$(date +%s.%N)
    e=$(python3 -c "print(f'{$total / ($end - $start):.0f}')")
    re=$(python3 -c "print(f'{float($e) / float($b):.1f}')")
    echo "pair $pair: cabsweep run, start to finish, $total configurations in $(python3 -c "print(f'{$end - $start:.2f}')") s: $e configurations/s = ${re}x numpy"
    runs+=("$re")
done
median() {
    python3 -c "import statistics, sys; r = sorted(map(float, sys.argv[2:])); print(f'{sys.argv[1]}, all $procs cores each, median of {len(r)} pairs: {statistics.median(r):.1f}x (pairs: ' + ', '.join(f'{x:.1f}x' for x in r) + ')')" "$@"
}
median "ratio in memory (bench)" "${ratios[@]}"
median "ratio end to end (run)" "${runs[@]}"

# The same sweep on a 10^6-configuration grid (the first 10^6 of the overnight study).
if [[ "${MILLION:-1}" == 1 ]]; then
    target/release/cabsweep bench studies/overnight-1e7.toml --limit 1000000 --rounds 1 | grep "^sweep"
fi
