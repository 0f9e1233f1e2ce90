#!/usr/bin/env bash
# test_daemon_lcm: headingd run on the simulator publishes over LCM udpm (the default URL,
# inside a private network namespace: lo up with multicast, 224.0.0.0/4 via lo, nothing
# leaves this process tree) and both example subscribers, C (tools/subscribe_heading_tool)
# and Python (tools/examples/subscribe_heading.py, PyPI lcm), receive headings that match the
# simulator's ground truth:
#  1. static at heading 123, pitch 5, roll -3, clean calibration: over >= 100 messages per
#     subscriber, mean error within 4 sigma/sqrt(N) + 0.1 deg and scatter 0.6..1.5 x the noise
#     model (sigma = noise_ut / B_h = 0.3 / 20 rad = 0.86 deg, + accel 0.15 deg in quadrature;
#     tests/e2e/e2e_check.py), pitch and roll means within 0.3 deg.
#  2. spin at 30 deg/s: each LCM message is traced by its utime to the socket HEADING of the
#     same sample (identical heading required) and by t to `headingd record`'s
#     true_heading_mag; error RMS within 1.3 x hypot(sigma, 30 deg/s / 75 Hz) + 0.1 deg.
# Skipped (exit 0 with SKIP) when namespaces are not permitted or PyPI's lcm is unavailable.
set -euo pipefail
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"
e2e_lcm_netns "LCM udpm end-to-end" "$0" "$@"
py=$E2E_PY

csub="$E2E_BIN/tools/subscribe_heading_tool"
pysub="$E2E_SRC/tools/examples/subscribe_heading.py"
[ -x "$csub" ] || fail "$csub not built"
url="udpm://239.255.76.67:7667?ttl=0"
N=100

echo "== static: heading 123, pitch 5, roll -3"
e2e_write_config "$E2E_WORK/static.conf" 50 sim.motion=static sim.heading_deg=123 sim.pitch_deg=5 sim.roll_deg=-3
e2e_start "$E2E_WORK/static.conf" 8
sleep 0.3 # the accelerometer low-pass settles on its first samples
timeout 20 "$csub" --url "$url" --count $N --timeout 10 >"$E2E_WORK/c.jsonl" 2>"$E2E_WORK/c.err" &
cpid=$!
timeout 20 "$py" "$pysub" --url "$url" --count $N --timeout 10 >"$E2E_WORK/py.jsonl" 2>"$E2E_WORK/py.err" &
ppid=$!
wait $cpid || fail "C subscriber: $(cat "$E2E_WORK/c.err")"
wait $ppid || fail "Python subscriber: $(cat "$E2E_WORK/py.err")"
grep -q "lcm_state.*ok" <(e2e_status) || fail "status lcm_state is not ok with a multicast route"
python3 "$E2E_CHECK" static --truth 123 --pitch 5 --roll -3 --min-n $N "$E2E_WORK/c.jsonl" "$E2E_WORK/py.jsonl" ||
	fail "static headings over LCM do not match the simulator"
kill -TERM "$daemon_pid"
e2e_wait_exit 5 || fail "daemon did not stop on SIGTERM"

echo "== spin at 30 deg/s"
e2e_write_config "$E2E_WORK/spin.conf" 50 sim.motion=spin sim.spin_rate_dps=30 sim.heading_deg=10
e2e_start "$E2E_WORK/spin.conf" 10
# The socket captures bracket the LCM ones so every LCM message finds its sample.
timeout 20 "$HEADINGD_BIN" watch --json --count 250 --socket "$E2E_SOCK" >"$E2E_WORK/w.jsonl" &
wpid=$!
timeout 20 "$HEADINGD_BIN" record --output "$E2E_WORK/rec.csv" --count 250 --socket "$E2E_SOCK" 2>/dev/null &
rpid=$!
sleep 0.5
timeout 20 "$csub" --url "$url" --count $N --timeout 10 >"$E2E_WORK/c2.jsonl" 2>"$E2E_WORK/c.err" &
cpid=$!
timeout 20 "$py" "$pysub" --url "$url" --count $N --timeout 10 >"$E2E_WORK/py2.jsonl" 2>"$E2E_WORK/py.err" &
ppid=$!
wait $cpid || fail "C subscriber: $(cat "$E2E_WORK/c.err")"
wait $ppid || fail "Python subscriber: $(cat "$E2E_WORK/py.err")"
wait $wpid || fail "headingd watch failed"
wait $rpid || fail "headingd record failed"
python3 "$E2E_CHECK" truth --rate-dps 30 --min-n $((N - 10)) --watch "$E2E_WORK/w.jsonl" --record "$E2E_WORK/rec.csv" \
	--lcm "$E2E_WORK/c2.jsonl" "$E2E_WORK/py2.jsonl" || fail "spinning headings over LCM do not match the simulator"
echo "PASS: C and Python LCM subscribers receive the simulator's true heading (static and spinning)"
