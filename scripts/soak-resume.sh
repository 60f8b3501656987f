#!/usr/bin/env bash
# The overnight grid killed at random moments, resumed each time, against an
# uninterrupted run: kill -9 at KILLS (default 20) random moments in a row, each
# followed by `--resume`, then one resume to the end; `cabsweep compare` must find
# the two folders the same. Not in CI (about 3 runs of the grid: ~8 min on 2 cores).
#
#   scripts/soak-resume.sh [STUDY] [KILLS]
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-studies/overnight-1e7.toml}
kills=${2:-20}
bin=target/release/cabsweep
[ -x "$bin" ] || cargo build --release --bin cabsweep
work=$(mktemp -d /tmp/soak-XXXXXX)
trap 'rm -rf "$work"' EXIT
full=$work/full soaked=$work/soaked

start=$(date +%s.%N)
"$bin" run "$study" --out "$full" -q --no-plots --no-report
whole=$(echo "$(date +%s.%N) - $start" | bc)
echo "uninterrupted run: ${whole} s"

# Moments spread over a whole run (the sweep and the finishing passes): each resume
# is killed after a random 0.5 s to twice the run's time over the kills, so that the
# kills together span about one run; each resume starts where the last one stopped.
for k in $(seq 1 "$kills"); do
  flag=--resume
  [ "$k" -eq 1 ] && flag=--force
  "$bin" run "$study" --out "$soaked" -q --no-plots --no-report "$flag" &
  pid=$!
  wait_s=$(python3 -c "import random; print(round(random.uniform(0.5, 2 * $whole / $kills), 2))")
  sleep "$wait_s"
  if kill -9 "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null || true
    done=$(python3 -c "import json; m=json.load(open('$soaked/manifest.json')); print(sum(p['rows'] for p in m['configs']['parts']))" 2>/dev/null || echo "?")
    echo "kill $k after ${wait_s} s: $done configurations saved"
  else
    wait "$pid" || true
    echo "kill $k after ${wait_s} s: the run had ended"
  fi
done
"$bin" run "$study" --out "$soaked" -q --no-plots --no-report --resume
"$bin" compare "$full" "$soaked"
