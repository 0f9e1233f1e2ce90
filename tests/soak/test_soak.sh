#!/bin/bash
# Bounded soak: `headingd run` on the simulator at 200 Hz for HEADINGD_SOAK_SECONDS (default
# 120) with 50 socket clients connecting, watching, stalling, leaving and sending malformed
# lines (tests/soak/soak_clients.py). Pass criteria:
#   - the daemon runs to the end and exits 0 by itself (--seconds), no crash;
#   - every well-behaved client received every HEADING in order (soak_clients.py: exact
#     match against a reference client whose own completeness is checked against the
#     daemon's sample counter), t strictly increasing, no step over 0.25 s less the daemon's
#     wait for a CPU read around it (a loaded release run showed 0.279 s);
#   - the rate, from the daemon's own accounting between ref0's first and last STATUS:
#     samples + the timer ticks it counted as missed at most 200 Hz x its uptime + 1 % (no
#     timer faster than configured; fewer are ticks that found no new data, which late
#     ticks bunched on a loaded machine make: -0.18 % in release, -4.1 % under ASan), and
#     the samples at least 200 Hz x (span - W) - 5 % (the old
#     5 % bound), where W is the time its loop thread waited runnable for a CPU
#     (/proc/PID/schedstat, measured by soak_clients.py): a tick that passes while the
#     scheduler does not run the daemon is the machine's, not the daemon's. A loop blocked
#     by a client is on the CPU or asleep, not waiting, and still fails. On a loaded 2-core
#     machine (CI: two ctest -j2 and other stages) the reference saw 157.7 Hz, failing the
#     former wall-clock 200 Hz +- 5 %. A run whose daemon waited for a CPU more than half the
#     time proves too little and fails as such;
#   - open descriptors (/proc/PID/fd) exactly equal before the clients come and after they
#     left; VmRSS at the end at most SOAK_RSS_TOLERANCE_KB (256) above its peak during the
#     first 30 s of client churn (the warm-up: every behaviour has happened by then).
# Under a sanitizer build (the binary links libasan) the default duration is 20 s, which
# keeps the suite's per-test budget, and the RSS bound is replaced by LeakSanitizer at the
# daemon's exit (ASan's quarantine grows RSS by design); HEADINGD_SOAK_SECONDS overrides.
set -euo pipefail

BIN=${HEADINGD_BIN:?HEADINGD_BIN must point at the headingd binary}
SRC=${HEADINGD_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}
SANITIZED=0
if ldd "$BIN" 2>/dev/null | grep libasan >/dev/null; then
	SANITIZED=1
	DEFAULT_SECONDS=20
else
	DEFAULT_SECONDS=120
fi
SECONDS_SOAK=${HEADINGD_SOAK_SECONDS:-$DEFAULT_SECONDS}
RSS_TOL_KB=${SOAK_RSS_TOLERANCE_KB:-256}
RATE_HZ=200
WARMUP_S=30
if [ "${SECONDS_SOAK%.*}" -lt 60 ]; then
	WARMUP_S=$((${SECONDS_SOAK%.*} / 3))
fi

WORK=$(mktemp -d /tmp/headingd-soak.XXXXXX)
PID=
cleanup() {
	if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
		kill -9 "$PID" 2>/dev/null || true
	fi
	[ -n "${SAMPLER:-}" ] && kill "$SAMPLER" 2>/dev/null || true
	rm -rf "$WORK"
}
trap cleanup EXIT

fail() {
	echo "FAIL: $*" >&2
	echo "--- daemon log (tail) ---" >&2
	tail -n 40 "$WORK/daemon.log" >&2 || true
	exit 1
}

cat >"$WORK/soak.conf" <<EOF
[sensor]
bus = sim
rate_hz = $RATE_HZ
accel_odr_hz = 400
mag_odr_hz = 220
[sim]
part = lsm303dlhc
motion = drive
seed = 7
hard_iron_ut = 12, -7, 4
[socket]
path = $WORK/soak.sock
max_clients = 64
[calibration]
file = $WORK/calibration.json
[log]
level = warning
EOF

# --seconds bounds the daemon even if this script dies; it is stopped with SIGTERM below.
RUN_S=$((${SECONDS_SOAK%.*} + 30))
"$BIN" run --config "$WORK/soak.conf" --lcm-url memq:// --seconds "$RUN_S" >"$WORK/daemon.log" 2>&1 &
PID=$!
for _ in $(seq 100); do
	[ -S "$WORK/soak.sock" ] && break
	kill -0 "$PID" 2>/dev/null || fail "headingd exited at start-up"
	sleep 0.05
done
[ -S "$WORK/soak.sock" ] || fail "no socket after 5 s"
sleep 1

fd_count() { ls "/proc/$PID/fd" | wc -l; }
rss_kb() { awk '/^VmRSS:/ { print $2 }' "/proc/$PID/status"; }

FD_BEFORE=$(fd_count)
RSS_START=$(rss_kb)

# RSS every second, with seconds since the clients started.
(
	t=0
	while kill -0 "$PID" 2>/dev/null; do
		echo "$t $(awk '/^VmRSS:/ { print $2 }' "/proc/$PID/status" 2>/dev/null || echo 0)"
		sleep 1
		t=$((t + 1))
	done
) >"$WORK/rss.log" &
SAMPLER=$!

set +e
python3 "$SRC/tests/soak/soak_clients.py" --socket "$WORK/soak.sock" --seconds "$SECONDS_SOAK" \
	--clients 50 --seed 1 --pid "$PID" >"$WORK/summary.json" 2>"$WORK/clients.err"
CLIENTS_RC=$?
set -e
kill -0 "$PID" 2>/dev/null || fail "headingd died during the soak"
sleep 1
FD_AFTER=$(fd_count)
RSS_END=$(rss_kb)
kill "$SAMPLER" 2>/dev/null || true
SAMPLER=

python3 - "$WORK/summary.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
st = s.get("last_status") or {}
print("soak: reference %d HEADINGs over %.1f s (%.1f Hz, largest gap %.3f s); %d verified sessions, "
      "%d verified messages; %d connects; %d bad lines, %d ERROR replies; %d slow readers dropped "
      "(expected), %d unexpected drops; %d polls" % (
          s["reference_messages"], s["reference_span_s"], s["reference_rate_hz"], s["reference_max_gap_s"],
          s["verified_sessions"], s["verified_messages"], s["connects"], s["bad_lines"], s["error_replies"],
          s["expected_drops"], s["unexpected_drops"], s["poll_requests"]))
print("daemon status: clients_dropped %s, clients_refused %s, sensor_errors %s" % (
    st.get("clients_dropped"), st.get("clients_refused"), st.get("sensor_errors")))
print("daemon accounting over %.1f s of uptime: %d samples, %d ticks missed; its loop waited %.2f s for a CPU" % (
    s["status_span_s"], s["status_samples"], s["status_ticks_missed"], s["daemon_wait_s"]))
EOF
echo "fds before $FD_BEFORE after $FD_AFTER; VmRSS start $RSS_START kB, end $RSS_END kB"
[ "$CLIENTS_RC" -eq 0 ] || { cat "$WORK/clients.err" >&2; fail "client checks failed"; }

python3 - "$WORK/summary.json" "$RATE_HZ" "$SECONDS_SOAK" <<'EOF' || fail "rate or gap out of tolerance"
import json, sys
s = json.load(open(sys.argv[1]))
rate = float(sys.argv[2])
span, samples, missed, wait = s["status_span_s"], s["status_samples"], s["status_ticks_missed"], s["daemon_wait_s"]
ticks = rate * span
floor = rate * (span - wait) * 0.95
print("samples + ticks missed %d of %.0f (%+.2f %%, at most +1 %%); samples %d, at least %.0f "
      "(200 Hz x (%.1f s - %.2f s waiting for a CPU) - 5 %%)" % (
          samples + missed, ticks, 100 * (samples + missed - ticks) / ticks, samples, floor, span, wait))
if wait > 0.5 * span:
    print("FAIL: the daemon waited for a CPU %.1f s of %.1f s: too loaded a machine to judge its rate" % (wait, span))
ok = wait <= 0.5 * span and span > 0.5 * float(sys.argv[3]) and samples + missed <= 1.01 * ticks
print("largest step %.3f s, %.3f s less the daemon's wait for a CPU around it (bound 0.25 s)" % (
    s["reference_max_gap_s"], s["reference_max_gap_less_wait_s"]))
ok = ok and floor <= samples <= 1.01 * ticks and s["reference_max_gap_less_wait_s"] < 0.25
st = s.get("last_status") or {}
ok = ok and st.get("clients_refused") == 0 and st.get("sensor_errors") == 0
sys.exit(0 if ok else 1)
EOF

[ "$FD_AFTER" -eq "$FD_BEFORE" ] || fail "descriptors leaked: $FD_BEFORE before the clients, $FD_AFTER after"
RSS_WARM=$(awk -v w="$WARMUP_S" '$1 <= w && $2 > m { m = $2 } END { print m + 0 }' "$WORK/rss.log")
GROWTH=$((RSS_END - RSS_WARM))
echo "VmRSS peak in the first ${WARMUP_S} s of churn $RSS_WARM kB, at the end $RSS_END kB: growth $GROWTH kB (tolerance $RSS_TOL_KB)"
if [ "$SANITIZED" = 1 ]; then
	# ASan's quarantine keeps freed memory out of reuse: RSS grows by design. LeakSanitizer
	# at the daemon's exit (the log check below) is the leak test there.
	echo "RSS tolerance not applied under ASan; LeakSanitizer checks at exit"
elif [ "$GROWTH" -gt "$RSS_TOL_KB" ]; then
	fail "memory grew by $GROWTH kB after warm-up"
fi

# SIGTERM: a clean stop, exit status 0.
kill -TERM "$PID"
set +e
wait "$PID"
RC=$?
set -e
PID=
[ "$RC" -eq 0 ] || fail "headingd exited $RC"
if grep -Eq "AddressSanitizer|runtime error|LeakSanitizer" "$WORK/daemon.log"; then
	fail "sanitizer report in the daemon log"
fi
echo "PASS: soak ${SECONDS_SOAK} s at ${RATE_HZ} Hz"
