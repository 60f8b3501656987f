#!/usr/bin/env bash
# A full-page screenshot of RESULTS/report.html in headless Chromium, for a look at
# what a design review will see; fails on a console error, an uncaught exception,
# or any request the page makes beyond its own file (it must open offline).
#
#   scripts/report-screenshot.sh RESULTS [OUT.png] [WIDTH]
#
# OUT defaults to RESULTS/report.png, WIDTH to 1280 CSS pixels. Installs what it
# needs when missing: Debian's chromium (apt-get, as root) and websocket-client
# (pip), the one Python package scripts/report_screenshot.py uses.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ $# -lt 1 ] || [ $# -gt 3 ]; then
    sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
results=$1
out=${2:-$results/report.png}
width=${3:-1280}
[ -f "$results/report.html" ] || { echo "report-screenshot: no $results/report.html (cabsweep report $results writes it)" >&2; exit 2; }

if ! command -v chromium >/dev/null 2>&1; then
    echo "report-screenshot: installing chromium (Debian package)" >&2
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
python3 -c 'import websocket' 2>/dev/null \
    || python3 -m pip install -q --break-system-packages -r scripts/requirements-report.txt 2>/dev/null \
    || python3 -m pip install -q -r scripts/requirements-report.txt
python3 scripts/report_screenshot.py "$results/report.html" "$out" "$width"
