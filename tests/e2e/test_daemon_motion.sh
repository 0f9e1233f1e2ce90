#!/usr/bin/env bash
# test_daemon_motion: the robot's odometry over LCM ([motion] channel) reaches the heading
# engine and is taken out of the accelerometer, against ground truth. The simulator holds the
# robot still and level at heading 0 (it really does not accelerate), so whatever
# acceleration tools/examples/publish_motion.py reports must show up, inverted, as an apparent tilt:
# the engine subtracts (dv/dt, v * yaw rate, 0) from the specific force (motion.h), and
#   pitch = asin(a_x / |a|), roll = atan2(a_y, a_z)        (tilt.h)
#  1. speed 0.5 + 1.0 t m/s, yaw rate unknown: a = (1, 0, 0): pitch -5.82 deg, roll 0
#  2. 1 m/s turning left at 30 deg/s: a = (0, 0.524, 0): pitch 0, roll -3.06 deg
#  3. reports stop: back to level within [motion] max_age_s (0.25 s)
#  4. multicast not looped back: reported in status, the loop never blocked (see below)
# Means over each window (from 0.3 s after it starts to 0.1 s before it ends) within 0.2 deg
# (the static noise is ~0.1 deg per sample); status counts the reports and the corrected
# samples. Inside a private network namespace (lo, 224.0.0.0/4 via lo). Skipped (exit 0 with
# SKIP) when namespaces are not permitted or PyPI's lcm is unavailable.
set -euo pipefail
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"
e2e_lcm_netns "LCM odometry" "$0" "$@"
py=$E2E_PY
pub="$E2E_SRC/tools/examples/publish_motion.py"

e2e_write_config "$E2E_WORK/motion.conf" 50 sim.motion=static sim.heading_deg=0 sim.pitch_deg=0 sim.roll_deg=0 \
	motion.channel=MOTION
e2e_start "$E2E_WORK/motion.conf" 20
[ "$(e2e_status_field motion.state)" = ok ] || fail "status motion.state is not ok: $(e2e_status_field motion)"
timeout 30 "$HEADINGD_BIN" watch --json --count 650 --socket "$E2E_SOCK" >"$E2E_WORK/w.jsonl" &
wpid=$!
sleep 1.5
timeout 10 "$py" "$pub" --channel MOTION --rate 50 --seconds 3 --speed 0.5 --accel 1.0 >"$E2E_WORK/p1.json" ||
	fail "publish_motion (accelerating) failed"
timeout 10 "$py" "$pub" --channel MOTION --rate 50 --seconds 3 --speed 1.0 --yaw-rate 30 >"$E2E_WORK/p2.json" ||
	fail "publish_motion (turning) failed"
sleep 1.5
kill "$wpid" 2>/dev/null || true
wait "$wpid" 2>/dev/null || true
e2e_status >"$E2E_WORK/status.json"

python3 - "$E2E_WORK/w.jsonl" "$E2E_WORK/p1.json" "$E2E_WORK/p2.json" "$E2E_WORK/status.json" <<'PY' ||
import json, math, sys

rows = []
for line in open(sys.argv[1]):
    try:
        m = json.loads(line)
    except ValueError:
        continue  # the last line may be cut by the kill
    if m.get("class") == "HEADING" and m.get("pitch") is not None:
        rows.append(m)
p1, p2 = json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
status = json.load(open(sys.argv[4]))
g = 9.80665

def window(t0, t1):
    sel = [r for r in rows if t0 <= r["t"] <= t1]
    if len(sel) < 20:
        sys.exit(f"FAIL: only {len(sel)} samples in {t0:.2f}..{t1:.2f}")
    return (sum(r["pitch"] for r in sel) / len(sel), sum(r["roll"] for r in sel) / len(sel), len(sel))

cases = [
    ("level, before", window(p1["start"] - 1.2, p1["start"] - 0.1), 0.0, 0.0),
    ("accelerating 1 m/s^2", window(p1["start"] + 0.3, p1["end"] - 0.1),
     math.degrees(math.asin(-1.0 / math.hypot(1.0, g))), 0.0),
    ("turning left 30 deg/s at 1 m/s", window(p2["start"] + 0.3, p2["end"] - 0.1),
     0.0, math.degrees(math.atan2(-1.0 * math.radians(30.0), g))),
    ("level, after", window(p2["end"] + 0.3, p2["end"] + 1.3), 0.0, 0.0),
]
bad = False
for name, (pitch, roll, n), want_pitch, want_roll in cases:
    ok = abs(pitch - want_pitch) <= 0.2 and abs(roll - want_roll) <= 0.2
    bad |= not ok
    print(f"{name}: {n} samples, pitch {pitch:.3f} (expect {want_pitch:.3f}), roll {roll:.3f} "
          f"(expect {want_roll:.3f}) {'ok' if ok else 'WRONG'}")
mo = status["motion"]
sent = p1["messages"] + p2["messages"]
print(f"status motion: {mo}; published {sent}")
if mo["state"] != "ok" or mo["channel"] != "MOTION":
    bad = True
# everything sent arrives on loopback; corrected: ~6 s of 50 Hz samples plus max_age after each stop
if not (0.95 * sent <= mo["reports"] <= sent) or mo["bad"] != 0:
    bad = True
if not (250 <= mo["corrected"] <= 340):
    bad = True
sys.exit(1 if bad else 0)
PY
	fail "odometry was not taken out as expected"
kill -TERM "$daemon_pid"
e2e_wait_exit 5 || fail "daemon did not stop on SIGTERM"

# 4. A multicast route but no loopback (a firewall dropping the group, imitated by
# tests/e2e/drop_multicast.c): LCM's own udpm self-test would block the loop ~10 s per try
# when the subscription starts; the receiver's 50 ms probe says why and retries, and the
# daemon keeps answering and sampling. Not under a sanitizer build (the shim would have to
# come before its runtime).
ldd "$HEADINGD_BIN" >"$E2E_WORK/ldd.txt" 2>&1 || true
if grep -q 'libasan\|libubsan' "$E2E_WORK/ldd.txt" || ! command -v cc >/dev/null; then
	echo "(no-loopback case skipped: sanitizer build or no C compiler)"
else
	cc -shared -fPIC -o "$E2E_WORK/drop_multicast.so" "$E2E_SRC/tests/e2e/drop_multicast.c" -ldl ||
		fail "cannot build the drop_multicast shim"
	export LD_PRELOAD="$E2E_WORK/drop_multicast.so"
	e2e_start "$E2E_WORK/motion.conf" 10
	unset LD_PRELOAD
	sleep 2
	for i in 1 2 3 4 5; do
		t0=$(date +%s%N)
		e2e_status >"$E2E_WORK/nl$i.json" || fail "status did not answer with multicast not looped back"
		ms=$((($(date +%s%N) - t0) / 1000000))
		[ "$ms" -lt 1500 ] || fail "status took $ms ms: the loop was blocked"
		sleep 0.7
	done
	python3 - "$E2E_WORK/nl1.json" "$E2E_WORK/nl5.json" <<'PY' || fail "no-loopback state not as expected"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
state = b["motion"]["state"]
print(f"no loopback: motion.state = {state[:110]}...; samples {a['gates']['samples']} -> {b['gates']['samples']}")
ok = state.startswith("retrying:") and "not looped back" in state and "[motion] url" in state
ok = ok and "memq" not in state  # the publisher's fallback is no help to a listener
# 50 Hz for the ~2.8 s between the two: a blocked loop would add none for 10 s
ok = ok and b["gates"]["samples"] - a["gates"]["samples"] >= 100
sys.exit(0 if ok else 1)
PY
	grep -q "LCM self test failed" "$E2E_WORK/daemon.log" && fail "LCM's blocking self-test ran"
fi
echo "PASS: odometry over LCM is taken out of the accelerometer (pitch and roll as predicted, and back after); no loopback is reported without blocking"
