#!/usr/bin/env bash
# cabsweep's speed as a user sees it, against the straightforward NumPy
# dense-grid approach, in one run on one machine; every figure of
# docs/benchmarks.md's side-by-side tables comes from one run of this script.
#
#   scripts/bench-side-by-side.sh
#
# 1. The machine: CPU, cores, the vector instructions the kernel can use.
# 2. `cabsweep bench` on design-grid: the FRF kernel against its flop-count
#    limit on each instruction set, and the sweep in memory as written, with
#    rubber element laws, with a driver's day (three operations), and both.
# 3. PAIRS turns (default 5) on studies/speed-400k.toml (388311
#    configurations), each turn three commands back to back: `cabsweep bench
#    --plain` on the whole grid in memory; the NumPy baseline on its first N
#    configurations (default 4000; scripts/numpy_baseline.py, one process per
#    core, the five road peaks on a 2000-point grid); `cabsweep run` of the
#    whole grid from start to finish (sweep, Parquet parts, verification,
#    ranks, Pareto front, curves, summary; --no-plots --no-report). Printed per
#    turn and as medians: run / bench, bench / NumPy, run / NumPy.
# 4. DAY_PAIRS turns (default 3) on studies/speed-day.toml (12800 configurations
#    of the daily-exposure day), each turn two commands back to back: the NumPy
#    A(8) script on its first N_DAY configurations (default 2000;
#    scripts/numpy_a8.py, one process per core, 500 log-spaced points, trapezoid in
#    ln f) and `cabsweep run` of the whole study from start to finish. Printed per
#    turn and as the median: run / NumPy.
# 5. FIT_ROUNDS rounds (default 3) of studies/fit-your-roller.toml from start to
#    finish (the measurements phase's fit, then the grid on the fitted roller):
#    the median wall time.
# 6. The 10^7-configuration studies/overnight-1e7.toml run from start to
#    finish: wall time, peak RSS, size on disk (OVERNIGHT=0 skips it, ~4 min).
#
# Everything printed is also written, dated, into BENCH_DOC (default
# docs/benchmarks.md) as its section "## The latest run of the script", in place
# of the one there (BENCH_DOC= leaves the file alone).
#
# cabsweep computes the full metric set (modes, five refined peaks, every drum
# point, ISO weighting, sags, strokes, bounds); the baseline only the five
# road peaks, as good as its grid spacing.
set -euo pipefail
cd "$(dirname "$0")/.."
doc=${BENCH_DOC-docs/benchmarks.md}
log=$(mktemp)
# Everything below, printed and kept for the document (the terminal kept on 3, 4).
exec 3>&1 4>&2 > >(tee "$log") 2>&1
tee_pid=$!
n=${N:-4000}
procs=$(nproc)
study=studies/speed-400k.toml
bin=target/release/cabsweep

python3 -c 'import numpy' 2>/dev/null || python3 -m pip install -q -r scripts/requirements.txt
cargo build --release --quiet --bin cabsweep

echo "== machine, $(date -u +%Y-%m-%dT%H:%MZ)"
echo "cpu: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1), $procs cores, $(free -g | awk '/^Mem:/ {print $2}') GiB"
flags=$(grep -m1 '^flags' /proc/cpuinfo)
isa=""
for f in avx2 fma avx512f; do [[ " $flags " == *" $f "* ]] && isa+="$f "; done
echo "vector instructions: ${isa:-none of avx2, fma, avx512f}"

echo "== cabsweep bench (design-grid, in memory; kernel, laws, operations)"
$bin bench --limit 4000 --rounds "${ROUNDS:-5}"

echo "== $study: bench (whole grid, in memory), NumPy, run (start to finish), in turns"
total=$($bin validate "$study" | sed -n 's/^grid: \([0-9]*\) configurations.*/\1/p')
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
runs=() benches=() ours=()
for pair in $(seq "${PAIRS:-5}"); do
    b=$($bin bench "$study" --plain --rounds 1 | sed -n "s/^sweep, $procs thread(s): \([0-9.]*\) configurations\/s.*/\1/p")
    theirs=$(python3 scripts/numpy_baseline.py "$study" --procs "$procs" --limit "$n" --rounds 1)
    np=$(sed -n 's/.*, \([0-9.]*\) configurations\/s$/\1/p' <<<"$theirs")
    rm -rf "$scratch/run" # a first run: no earlier results to remove
    start=$(date +%s.%N)
    $bin run "$study" --out "$scratch/run" --no-plots --no-report -q >/dev/null
    end=$(date +%s.%N)
    read -r secs r <<<"$(python3 -c "t = $end - $start; print(f'{t:.2f} {$total / t:.0f}')")"
    read -r rb bn rn <<<"$(python3 -c "print(f'{$r / $b * 100:.0f} {$b / $np:.1f} {$r / $np:.1f}')")"
    echo "turn $pair: bench $b/s; numpy $np/s ($n configurations); run $total in $secs s = $r/s; run/bench $rb %; bench/numpy ${bn}x; run/numpy ${rn}x"
    runs+=("$rb") benches+=("$bn") ours+=("$rn")
done
python3 - "${runs[*]}" "${benches[*]}" "${ours[*]}" <<'EOF'
import statistics, sys
for name, unit, xs in zip(["run / bench", "bench / numpy", "run / numpy"], [" %", "x", "x"], sys.argv[1:]):
    v = [float(x) for x in xs.split()]
    print(f"median {name}: {statistics.median(v):g}{unit} (turns: {', '.join(f'{x:g}{unit}' for x in v)})")
EOF

day=studies/speed-day.toml
n_day=${N_DAY:-2000}
echo "== $day: NumPy A(8), run (start to finish), in turns"
day_total=$($bin validate "$day" | sed -n 's/^grid: \([0-9]*\) configurations.*/\1/p')
days=()
for pair in $(seq "${DAY_PAIRS:-3}"); do
    theirs=$(python3 scripts/numpy_a8.py "$day" --procs "$procs" --limit "$n_day" --rounds 1)
    np=$(sed -n 's/.*, \([0-9.]*\) configurations\/s$/\1/p' <<<"$theirs")
    rm -rf "$scratch/day"
    start=$(date +%s.%N)
    $bin run "$day" --out "$scratch/day" --no-plots --no-report -q >/dev/null
    end=$(date +%s.%N)
    read -r secs r ratio <<<"$(python3 -c "t = $end - $start; r = $day_total / t; print(f'{t:.2f} {r:.0f} {r / $np:.1f}')")"
    echo "turn $pair: numpy a8 $np/s ($n_day configurations); run $day_total in $secs s = $r/s; run/numpy ${ratio}x"
    days+=("$ratio")
done
python3 - "${days[*]}" <<'EOF'
import statistics, sys
v = [float(x) for x in sys.argv[1].split()]
print(f"median run / numpy a8: {statistics.median(v):g}x (turns: {', '.join(f'{x:g}x' for x in v)})")
EOF

echo "== studies/fit-your-roller.toml (the fit of 5 parameters to a 10-minute record, a transmissibility and modes, then the grid on the fitted roller), start to finish, ${FIT_ROUNDS:-3} rounds"
fits=()
for round in $(seq 1 "${FIT_ROUNDS:-3}"); do
    start=$(date +%s.%N)
    $bin run studies/fit-your-roller.toml --out "$scratch/fit" --force --no-plots --no-report -q >/dev/null
    end=$(date +%s.%N)
    secs=$(python3 -c "print(f'{$end - $start:.2f}')")
    fit=$(python3 -c "import json; c = json.load(open('$scratch/fit/summary.json'))['calibration']; print(f\"{c['evaluations']} evaluations, Phi {c['phi_start']:.4g} -> {c['phi']:.4g}\")")
    echo "round $round: $secs s ($fit)"
    fits+=("$secs")
done
python3 - "${fits[*]}" <<'EOF2'
import statistics, sys
v = [float(x) for x in sys.argv[1].split()]
print(f"median fit-your-roller run: {statistics.median(v):g} s (rounds: {', '.join(f'{x:g} s' for x in v)})")
EOF2

if [[ "${OVERNIGHT:-1}" == 1 ]]; then
    echo "== studies/overnight-1e7.toml, start to finish"
    out="$scratch/overnight"
    /usr/bin/time -f "wall %e s, peak RSS %M KiB, CPU %P" \
        $bin run studies/overnight-1e7.toml --out "$out" --no-plots --no-report -q 2>&1 >/dev/null | tail -1
    python3 -c "import json; c = json.load(open('$out/summary.json'))['compute']; print(f\"sweep {c['wall_time_s']:.1f} s on {c['threads']} threads\")"
    echo "on disk: $(du -sh "$out" | cut -f1), $(ls "$out/configs" | wc -l) parts"
fi

# The run into the document: its section replaced (or added at the end), the
# rest of the file as it was; once tee has written all of it.
exec 1>&3 2>&4
wait "$tee_pid"
if [[ -n "$doc" ]]; then
    python3 scripts/bench_into_doc.py "$doc" "$log"
fi
rm -f "$log"
