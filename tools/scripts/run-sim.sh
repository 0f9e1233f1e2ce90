#!/usr/bin/env bash
# Quick start: build headingd and run the daemon on the simulated LSM303 (config/sim.conf),
# showing live headings with `headingd watch`. Ctrl-C stops both.
# HEADINGD_RUN_SECONDS=N stops after N seconds (for scripted use).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
"$top/tools/scripts/install-deps.sh"
"$top/tools/scripts/build.sh" release >/dev/null
bin="$top/build/headingd"
rundir=$(mktemp -d /tmp/headingd-sim.XXXXXX)
sock="$rundir/headingd.sock"

"$bin" run --config "$top/config/sim.conf" --socket "$sock" --state-dir "$rundir" &
daemon=$!
cleanup() { kill "$daemon" 2>/dev/null || true; wait "$daemon" 2>/dev/null || true; rm -rf "$rundir"; }
trap cleanup EXIT INT TERM

for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
if [ ! -S "$sock" ]; then
	echo "run-sim: the daemon did not open $sock; see its messages above" >&2
	exit 1
fi
if [ -n "${HEADINGD_RUN_SECONDS:-}" ]; then
	timeout "$HEADINGD_RUN_SECONDS" "$bin" watch --socket "$sock" || true
else
	"$bin" watch --socket "$sock"
fi
