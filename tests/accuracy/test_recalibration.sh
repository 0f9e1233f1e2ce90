#!/usr/bin/env bash
# Recalibration end to end on the simulator (issue "Recalibration", item 7): a deliberately
# miscalibrated sensor tumbling; heading error before and after `headingd calibrate`; the
# refusal of an unauthorised user; the timeout and cancel paths; rollback. Ground truth is the
# simulator's (RAW objects and recorded true_* columns). Tolerances are stated with each check.
set -euo pipefail
bin=${HEADINGD_BIN:?}
src=${HEADINGD_SOURCE_DIR:?}
check="python3 $src/tests/accuracy/heading_check.py"
dir=$(mktemp -d /tmp/headingd-recal.XXXXXX)
sock="$dir/headingd.sock"
cal="$dir/calibration.json"
daemon=""
failures=0
passes=0

cleanup() {
	[ -n "$daemon" ] && kill "$daemon" 2>/dev/null && wait "$daemon" 2>/dev/null
	rm -rf "$dir"
}
trap cleanup EXIT

pass() { echo "PASS: $*"; passes=$((passes + 1)); }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
expect() { # expect "description" python-condition json
	if python3 -c "import json,sys; d=json.loads(sys.argv[2]); sys.exit(0 if ($1) else 1)" "$1" "$2"; then
		pass "$3: $1 (measured $2)"
	else
		fail "$3: $1 (got $2)"
	fi
}

# A sensor far from calibrated: 40 uT of hard iron, rotated soft iron of up to ~10 %, and a
# 0.5 deg magnetometer-to-accelerometer misalignment. The site sets the WMM reference.
write_config() { # motion extra-sim-lines
	cat >"$dir/headingd.conf" <<CONF
[sensor]
bus = sim
rate_hz = 100
accel_odr_hz = 400
mag_odr_hz = 220
[sim]
part = lsm303dlhc
motion = $1
seed = 7
tumble_rate_dps = 60
spin_rate_dps = 20
pitch_deg = 12
roll_deg = -8
hard_iron_ut = 40, -25, 30
soft_iron = 1.08, 0.05, 0.02, 0.05, 0.93, -0.04, 0.02, -0.04, 1.01
misalignment_deg = 0.3, -0.25, 0.3
noise_ut = 0.3
[location]
latitude_deg = 42.7654
longitude_deg = -71.4676
[calibration]
file = $cal
require = true
[lcm]
url = memq://
[socket]
path = $sock
mode = 0666
[log]
level = info
CONF
}

ticks_missed() {
	"$bin" status --socket "$sock" --json | python3 -c "import json,sys; print(json.load(sys.stdin)['sample_ticks_missed'])"
}

# SIGHUP with the config just written; returns once the daemon logged the reload (a loaded
# machine may serve the signal late: a live check begun before it would score the old motion).
reload_daemon() {
	local before
	before=$(grep -c "^headingd: info: reloaded " "$dir/daemon.log" || true)
	kill -HUP "$daemon"
	for _ in $(seq 200); do
		[ "$(grep -c "^headingd: info: reloaded " "$dir/daemon.log" || true)" -gt "$before" ] && return 0
		sleep 0.1
	done
	echo "the daemon did not reload within 20 s:"; tail -n 5 "$dir/daemon.log"; exit 1
}

start_daemon() {
	"$bin" run --config "$dir/headingd.conf" >>"$dir/daemon.log" 2>&1 &
	daemon=$!
	for _ in $(seq 100); do [ -S "$sock" ] && return 0; sleep 0.05; done
	echo "daemon did not start:"; cat "$dir/daemon.log"; exit 1
}

write_config tumble
start_daemon

# 1. An unauthorised user is refused with a clear message, and nothing changes.
if command -v setpriv >/dev/null && [ "$(id -u)" -eq 0 ]; then
	set +e
	out=$(timeout 20 setpriv --reuid=65534 --regid=65534 --clear-groups "$bin" calibrate --socket "$sock" \
		--yes --timeout 5 </dev/null 2>&1)
	rc=$?
	set -e
	if [ $rc -eq 1 ] && grep -q "permission denied" <<<"$out" && [ ! -e "$cal" ]; then
		pass "unauthorised calibrate refused: $(grep -m1 'permission denied' <<<"$out")"
	else
		fail "unauthorised calibrate: rc=$rc out=$out"
	fi
else
	echo "SKIP: refusal check needs root and setpriv"
fi

# 2. Cancel: nothing is saved, the session is gone.
res=$($check start-cancel "$sock")
expect 'd["started"]["state"] == "collecting" and d["cancelled"]["state"] == "cancelled" and d["after"]["class"] == "ERROR"' "$res" "cancel"
[ ! -e "$cal" ] && pass "cancel leaves no calibration file" || fail "cancel wrote $cal"

# 3. Timeout with too little coverage: the fit is rejected (exit 2), nothing applied.
set +e
out=$(timeout 60 "$bin" calibrate --socket "$sock" --yes --timeout 2 </dev/null 2>&1)
rc=$?
set -e
if [ $rc -eq 2 ] && grep -q "REJECTED" <<<"$out" && [ ! -e "$cal" ]; then
	pass "2-s timeout: rejected ($(grep -m1 verdict <<<"$out"))"
else
	fail "2-s timeout: rc=$rc, cal exists: $([ -e "$cal" ] && echo yes || echo no); $out"
fi

# 4. Before: the uncalibrated heading error on a tumble recording, through replay with the
#    gates off (they would rightly hold every uncalibrated heading) and no accelerometer
#    low-pass (at 60 deg/s its lag, not the calibration, would dominate the error).
cat >"$dir/replay.conf" <<CONF
[filter]
accel_lowpass_hz = 0
[gates]
field_enabled = false
dip_enabled = false
gravity_enabled = false
rate_enabled = false
CONF
timeout 30 "$bin" record --socket "$sock" --output "$dir/tumble.csv" --count 1500 2>/dev/null
"$bin" replay --input "$dir/tumble.csv" --config "$dir/replay.conf" >"$dir/before.jsonl"
before=$($check replay "$dir/before.jsonl")
expect 'd["rms_deg"] > 5.0' "$before" "uncalibrated error is large (before)"

# 5. Calibrate: coverage goal reached, accepted, saved and applied live, SVG report written.
missed_before=$(ticks_missed)
set +e
out=$(timeout 150 "$bin" calibrate --socket "$sock" --yes --timeout 120 --report "$dir/report.svg" </dev/null 2>&1)
rc=$?
set -e
echo "$out" | tail -n 12
echo "sample ticks missed while calibrating: $(($(ticks_missed) - missed_before))"
if [ $rc -eq 0 ] && [ -s "$cal" ] && grep -q "ACCEPTED" <<<"$out"; then
	pass "calibrate accepted and applied"
else
	fail "calibrate: rc=$rc"
fi
python3 -c "import xml.dom.minidom,sys; xml.dom.minidom.parse(sys.argv[1])" "$dir/report.svg" &&
	pass "SVG report is well-formed XML" || fail "SVG report"
status=$("$bin" status --socket "$sock" --json)
expect 'd["calibration"]["calibrated"] is True and d["calibration"]["residual_pct"] > 0 and d["calibration"]["expected_error_deg"] < 2' "$status" "status after apply"

# 6. After, offline: the same tumble recording replayed with the new file.
"$bin" replay --input "$dir/tumble.csv" --config "$dir/replay.conf" --calibration "$cal" >"$dir/after.jsonl"
after=$($check replay "$dir/after.jsonl")
# Tilts to 60 deg while tumbling at 60 deg/s: 1-s windows average 100 noisy samples.
expect 'd["rms_deg"] < 0.5 and d["max_deg"] < 1.5' "$after" "calibrated error on the tumble recording"

# 7. After, live: slow spin at 12/-8 deg tilt, two turns (36 poses of 1 s); the systematic
#    error per 1-s window. The heading-engine targets (p95 <= 0.3 deg, max <= 0.5 deg) are
#    asserted for this path, deterministically, by test_recalibration_accuracy.sh (the same
#    driver, session, fit and engine on the simulator's virtual clock: p95 0.16-0.25, max
#    0.19-0.30 over 6 seeds). Live, with the daemon's real timing on a loaded machine, three
#    runs measured RMS 0.08-0.14, p95 0.17-0.28, max 0.19-0.33 deg from ~5300 samples; the
#    bounds here leave room for that spread (against > 5 deg RMS before): a broken fit,
#    alignment or apply path fails them by far. Each sample is scored against the truth of
#    the magnetometer outputs it was computed from, so the live timing does not enter the
#    score; the fit is what varies. On the virtual clock (bench_recalibration's driver with
#    timing faults put in, 100 seeds each, 2026-12-18) the fit shrugs off lost ticks (40 %
#    lost in bursts: p95 at most 0.39, 0.30 without) and poll jitter (0-8 ms: no change).
#    What moves it is an accelerometer and a magnetometer read at different instants while
#    tumbling at 60 deg/s (the loop preempted between the two reads): with 20 % of the
#    samples 0-20 ms apart the alignment comes out 0.60 instead of 0.49 deg, and p95 exceeds
#    0.4 in 22 of 100 seeds. Live runs fitted 0.48-0.57 deg (4 runs, 300 virtual seeds
#    0.45-0.54). The ticks missed while calibrating (printed above) and the fitted alignment
#    tell those cases apart. Every scored sample must be of the spin (true pitch and roll
#    constant): the live check begins after the daemon logged the reload.
write_config spin
reload_daemon
sleep 1.5
missed_before=$(ticks_missed)
live=$($check live "$sock" 36)
echo "sample ticks missed during the live check: $(($(ticks_missed) - missed_before))"
expect 'd["pose_spread_deg"] < 0.01' "$live" "every live sample is of the spin at 12/-8 deg"
expect 'd["valid_share"] > 0.95 and d["rms_deg"] <= 0.25 and d["p95_deg"] <= 0.4 and d["max_deg"] <= 0.5' "$live" "live error after calibration"

# 8. Rollback: calibrate again (the first file becomes the backup), then roll back to it.
cp "$cal" "$dir/first.json"
write_config tumble
reload_daemon
timeout 150 "$bin" calibrate --socket "$sock" --yes --timeout 120 </dev/null >/dev/null 2>&1 || true
if cmp -s "$cal" "$dir/first.json"; then
	fail "second calibration did not replace the first"
else
	timeout 20 "$bin" calibrate --socket "$sock" --rollback </dev/null
	cmp -s "$cal" "$dir/first.json" && pass "rollback restored the previous file byte for byte" ||
		fail "rollback did not restore the previous file"
	status=$("$bin" status --socket "$sock" --json)
	expect 'd["calibration"]["calibrated"] is True' "$status" "status after rollback"
fi

echo "$passes passed, $failures failed"
[ $failures -eq 0 ]
