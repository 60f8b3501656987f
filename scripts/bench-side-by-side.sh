#!/usr/bin/env bash
# cabsweep against the straightforward NumPy dense-grid approach, on the same
# grid, in one run, one after the other on the same machine; prints the ratio
# of configurations per second with all cores busy on both sides.
#
#   scripts/bench-side-by-side.sh [STUDY] [N]
#
# STUDY defaults to studies/design-grid.toml, N (configurations evaluated by
# each side, median of several rounds) to 4000. Then cabsweep alone on a 10^6-configuration grid
# (MILLION=0 skips it). cabsweep computes the full metric set (modes, five
# refined peaks, every drum point, ISO weighting); the baseline only the five
# road peaks on a 2000-point grid.
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-studies/design-grid.toml}
n=${2:-4000}
procs=$(nproc)

python3 -c 'import numpy' 2>/dev/null || python3 -m pip install -q -r scripts/requirements.txt
cargo build --release --quiet --bin cabsweep

# Both sides report the median of several timed rounds (a shared machine's other
# tenants only ever slow a round down, at random).
ours=$(target/release/cabsweep bench "$study" --limit "$n" --rounds 5)
echo "$ours"
theirs=$(python3 scripts/numpy_baseline.py "$study" --procs "$procs" --limit "$n" --rounds 3)
echo "$theirs"

a=$(sed -n "s/^sweep, $procs thread(s): \([0-9.]*\) configurations\/s.*/\1/p" <<<"$ours")
b=$(sed -n 's/.*, \([0-9.]*\) configurations\/s$/\1/p' <<<"$theirs")
python3 -c "print(f'ratio, all {int($procs)} cores each: cabsweep {float($a):.0f} / numpy {float($b):.1f} configurations/s = {float($a) / float($b):.1f}x')"

# The same sweep on a 10^6-configuration grid (the first 10^6 of the overnight study).
if [[ "${MILLION:-1}" == 1 ]]; then
    target/release/cabsweep bench studies/overnight-1e7.toml --limit 1000000 --rounds 1 | grep "^sweep"
fi
