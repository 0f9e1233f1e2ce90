#!/bin/bash
# Fault injection through the simulator: `headingd run` on a spinning simulated LSM303DLHC
# (30 deg/s, no iron: the true heading is known at every instant) with scheduled faults,
# each judged by tests/soak/fault_watch.py against the schedule and the ground truth:
#   nack        NACK bursts: 0.3 s every 2.5 s
#   absent      the device disappears for 1.5 s every 4 s and returns
#   absent_long gone for 6 s (the retry backoff reaches its cap) and back
#   eio_init    EIO from the 3rd bus transfer (the middle of the driver's initialisation) for 1 s
#   reset       brown-outs (control registers back to reset values) every 3 s
#   saturation  a 1000 uT disruptor (the magnetometer clips) for 0.9 s every 3 s
#   stuck       outputs frozen with data-ready set for 1.5 s every 4 s
#   cycles      the device gone for 0.4 s every second, for CYCLES_S (30) seconds
# In every scenario: status keeps being served (<= 0.6 s between replies), no valid HEADING
# during a fault, every valid HEADING from data as new as its stamp (its sample's truth within
# 0.5 deg of the spin at its t) and within the magnetometer noise of that truth (6 sigma, 5.2
# deg; mean and scatter by the noise model), valid again at most 2.0 s after the device
# answers again, the daemon exits 0 on SIGTERM. In the cycles scenario also:
# descriptors (/proc/PID/fd) exactly equal after warm-up (5 s) and at the end; VmRSS at the
# end at most 256 kB above its peak between 3 and 8 s (under ASan, whose quarantine grows RSS
# by design, LeakSanitizer at the daemon's exit takes the place of the RSS check).
# The scenarios run in parallel (light: 50 Hz each).
set -uo pipefail

BIN=${HEADINGD_BIN:?HEADINGD_BIN must point at the headingd binary}
SRC=${HEADINGD_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}
WATCH="$SRC/tests/soak/fault_watch.py"
SANITIZED=0
if ldd "$BIN" 2>/dev/null | grep libasan >/dev/null; then
	SANITIZED=1
	CYCLES_S=${HEADINGD_FAULT_CYCLES_SECONDS:-18}
else
	CYCLES_S=${HEADINGD_FAULT_CYCLES_SECONDS:-30}
fi
RSS_TOL_KB=256

WORK=$(mktemp -d /tmp/headingd-faults.XXXXXX)
PIDS=()
cleanup() {
	for p in "${PIDS[@]}"; do
		kill -9 "$p" 2>/dev/null || true
	done
	rm -rf "$WORK"
}
trap cleanup EXIT

# scenario NAME RECORD_S SIM_KEYS WATCH_ARGS...
scenario() {
	local name=$1 record_s=$2 sim_keys=$3
	shift 3
	local dir="$WORK/$name"
	mkdir -p "$dir"
	{
		echo "[sensor]"
		echo "bus = sim"
		echo "rate_hz = 50"
		echo "verify_interval_s = 1"
		echo "[sim]"
		echo "motion = spin"
		echo "spin_rate_dps = 30"
		echo "heading_deg = 10"
		echo "seed = 3"
		printf '%b\n' "$sim_keys"
		echo "[socket]"
		echo "path = $dir/s.sock"
		echo "[calibration]"
		echo "file = $dir/calibration.json"
	} >"$dir/conf"
	(
		"$BIN" run --config "$dir/conf" --lcm-url memq:// --seconds $((record_s + 20)) >"$dir/log" 2>&1 &
		pid=$!
		echo "$pid" >"$dir/pid"
		for _ in $(seq 200); do
			[ -S "$dir/s.sock" ] && break
			sleep 0.02
		done
		if [ "$name" = cycles ]; then
			# Every second while the watcher is connected: seconds, fds, VmRSS kB.
			(
				for t in $(seq 1 $((record_s - 1))); do
					sleep 1
					echo "$t $(ls "/proc/$pid/fd" | wc -l) $(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status")"
				done
			) >"$dir/samples" &
		fi
		python3 "$WATCH" --socket "$dir/s.sock" --seconds "$record_s" "$@" >"$dir/summary" 2>"$dir/fails"
		echo $? >"$dir/watch_rc"
		if kill -0 "$pid" 2>/dev/null; then
			kill -TERM "$pid"
			wait "$pid"
			echo $? >"$dir/daemon_rc"
		else
			wait "$pid"
			echo "died:$?" >"$dir/daemon_rc"
		fi
	) &
	PIDS+=($!)
}

scenario nack 12 "fault = nack\nfault_start_s = 2\nfault_duration_s = 0.3\nfault_period_s = 2.5" \
	--fault-start-s 2 --fault-duration-s 0.3 --fault-period-s 2.5 --min-windows 3 --expect-not-ok
scenario absent 12 "fault = absent\nfault_start_s = 2\nfault_duration_s = 1.5\nfault_period_s = 4" \
	--fault-start-s 2 --fault-duration-s 1.5 --fault-period-s 4 --min-windows 2 --expect-not-ok
scenario absent_long 11 "fault = absent\nfault_start_s = 1.5\nfault_duration_s = 6" \
	--fault-start-s 1.5 --fault-duration-s 6 --min-windows 1 --expect-not-ok
scenario eio_init 8 "fault = eio\nfault_after_transfers = 3\nfault_start_s = 0\nfault_duration_s = 3" \
	--fault-start-s 0 --fault-duration-s 3 --min-windows 1 --expect-not-ok
scenario reset 12 "fault = reset\nfault_start_s = 2.4\nfault_duration_s = 0.01\nfault_period_s = 3" \
	--fault-start-s 2.4 --fault-duration-s 0 --fault-period-s 3 --reset --min-windows 3
scenario saturation 12 "disruptor_ut = 1000, 1000, 1000\ndisruptor_period_s = 3\ndisruptor_duty = 0.3" \
	--fault-start-s 0 --fault-duration-s 0.9 --fault-period-s 3 --reject saturated --min-windows 3
scenario stuck 12 "fault = stuck\nfault_start_s = 2\nfault_duration_s = 1.5\nfault_period_s = 4" \
	--fault-start-s 2 --fault-duration-s 1.5 --fault-period-s 4 --detect-s 0.5 --min-windows 2
scenario cycles "$CYCLES_S" "fault = absent\nfault_start_s = 1\nfault_duration_s = 0.4\nfault_period_s = 1" \
	--fault-start-s 1 --fault-duration-s 0.4 --fault-period-s 1 --min-windows $((CYCLES_S - 4)) --expect-not-ok

for p in "${PIDS[@]}"; do
	wait "$p"
done
PIDS=()

status=0
for dir in "$WORK"/*/; do
	name=$(basename "$dir")
	rc=$(cat "$dir/watch_rc" 2>/dev/null || echo missing)
	drc=$(cat "$dir/daemon_rc" 2>/dev/null || echo missing)
	echo "$name: $(cat "$dir/summary" 2>/dev/null)"
	if [ "$rc" != 0 ]; then
		sed "s/^/  $name: /" "$dir/fails" >&2
		status=1
		if [ "$name" = stuck ]; then
			echo "  stuck: frozen outputs are published as valid headings: the daemon must judge the" \
				"values (include/headingd/sensor/stuck_detector.h: feed every sample in sensor_link_poll" \
				"and treat a stuck verdict as a sensor failure)" >&2
		fi
	fi
	if [ "$drc" != 0 ]; then
		echo "FAIL: $name: headingd exit status $drc" >&2
		status=1
	fi
	if grep -Eq "AddressSanitizer|runtime error|LeakSanitizer" "$dir/log"; then
		echo "FAIL: $name: sanitizer report" >&2
		grep -E -A5 "AddressSanitizer|runtime error|LeakSanitizer" "$dir/log" | head -20 >&2
		status=1
	fi
	if [ "$rc" != 0 ] || [ "$drc" != 0 ]; then
		tail -n 8 "$dir/log" | sed "s/^/  $name log: /" >&2
	fi
done

# The initialisation interrupted by EIO (the 3rd transfer is a configuration write) is
# logged with its cause, and the sensor comes up after the window.
if ! grep -q "configuring the LSM303.*Input/output error" "$WORK/eio_init/log"; then
	echo "FAIL: eio_init: the log does not show the configuration failing with an I/O error" >&2
	status=1
fi
grep -q "recovered" "$WORK/eio_init/log" || grep -q "sensor: LSM303DLHC on sim" "$WORK/eio_init/log" || {
	echo "FAIL: eio_init: the sensor never came up after the EIO window" >&2
	status=1
}

# Leaks across the cycles.
c="$WORK/cycles"
if [ "$(wc -l <"$c/samples" 2>/dev/null || echo 0)" -ge 10 ]; then
	fd_warm=$(awk '$1 == 5 { print $2 }' "$c/samples")
	fd_end=$(tail -n 1 "$c/samples" | awk '{ print $2 }')
	rss_warm=$(awk '$1 >= 3 && $1 <= 8 && $3 > m { m = $3 } END { print m + 0 }' "$c/samples")
	rss_end=$(tail -n 1 "$c/samples" | awk '{ print $3 }')
	growth=$((rss_end - rss_warm))
	echo "cycles: fds $fd_warm after warm-up, $fd_end at the end; VmRSS warm-up peak $rss_warm kB, end $rss_end kB (growth $growth kB, tolerance $RSS_TOL_KB)"
	[ "$fd_end" -eq "$fd_warm" ] || { echo "FAIL: descriptors leaked across fault cycles" >&2; status=1; }
	if [ "$SANITIZED" = 1 ]; then
		# ASan's quarantine keeps freed memory out of reuse, so RSS grows by design; its
		# LeakSanitizer, run at the daemon's exit (checked in the log above), is the leak test.
		echo "cycles: RSS tolerance not applied under ASan (quarantine); LeakSanitizer checked at exit"
	elif [ "$growth" -gt "$RSS_TOL_KB" ]; then
		echo "FAIL: memory grew by $growth kB across fault cycles" >&2
		status=1
	fi
else
	echo "FAIL: cycles: fd/RSS samples missing" >&2
	status=1
fi
[ "$status" -eq 0 ] && echo "PASS: fault injection"
exit "$status"
