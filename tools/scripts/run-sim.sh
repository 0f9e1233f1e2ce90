#!/usr/bin/env bash
# Quick start: build headingd and show the product on the simulated LSM303 (config/sim.conf):
#   1. calibrate as a user would: the simulated robot is tumbled (fast, so it takes seconds)
#      while `headingd calibrate` shows its coverage bar, fits and applies the result;
#   2. drive: the daemon restarts on the same calibration with the simulated robot driving
#      about, and `headingd watch` shows the headings beside the simulator's true heading and
#      the error. Ctrl-C stops it.
# HEADINGD_RUN_SECONDS=N stops the watch after N seconds (for scripted use);
# HEADINGD_SIM_SKIP_BUILD=1 uses the existing build/headingd (tests).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
if [ -z "${HEADINGD_SIM_SKIP_BUILD:-}" ]; then
	"$top/tools/scripts/install-deps.sh"
	"$top/tools/scripts/build.sh" release >/dev/null
fi
bin=${HEADINGD_BIN:-$top/build/headingd}
rundir=$(mktemp -d /tmp/headingd-sim.XXXXXX)
sock="$rundir/headingd.sock"
daemon=

stop_daemon() {
	if [ -n "$daemon" ]; then
		kill "$daemon" 2>/dev/null || true
		wait "$daemon" 2>/dev/null || true
		daemon=
	fi
}
cleanup() { stop_daemon; rm -rf "$rundir"; }
trap cleanup EXIT
trap 'exit 130' INT TERM

# config/sim.conf with this run's calibration file and socket, and the motion given.
sim_config() { # motion output
	sed -e "s|^motion = .*|motion = $1|" \
		-e "s|^file = .*|file = $rundir/calibration.json|" \
		-e "s|^path = .*|path = $sock|" \
		-e "s|^tumble_rate_dps = .*|tumble_rate_dps = 240|" \
		"$top/config/sim.conf" >"$2"
}

start_daemon() { # config log
	"$bin" run --config "$1" --socket "$sock" --state-dir "$rundir" >"$2" 2>&1 &
	daemon=$!
	for _ in $(seq 50); do [ -S "$sock" ] && return 0; sleep 0.1; done
	echo "run-sim: the daemon did not open $sock:" >&2
	cat "$2" >&2
	exit 1
}

sim_config tumble "$rundir/tumble.conf"
sim_config drive "$rundir/drive.conf"

echo "== 1. calibration: the simulated robot tumbles; headingd calibrate collects, fits and applies"
start_daemon "$rundir/tumble.conf" "$rundir/tumble.log"
if ! "$bin" calibrate --socket "$sock" --yes --timeout 60 </dev/null; then
	echo "run-sim: calibration failed; the daemon said:" >&2
	cat "$rundir/tumble.log" >&2
	exit 1
fi
stop_daemon
rm -f "$sock"

echo
echo "== 2. driving on that calibration: heading, the simulator's truth and the error (Ctrl-C stops)"
start_daemon "$rundir/drive.conf" "$rundir/drive.log"
if [ -n "${HEADINGD_RUN_SECONDS:-}" ]; then
	timeout "$HEADINGD_RUN_SECONDS" "$bin" watch --socket "$sock" || true
else
	"$bin" watch --socket "$sock"
fi
