#!/usr/bin/env bash
# test_daemon_e2e: the whole chain against ground truth. The daemon runs on the simulator
# with motion = drive (wandering heading, tilts up to 5 deg) and the default, clean sensor
# (no hard/soft iron, no misalignment, so no calibration is needed). For ~5 s,
# `headingd record` captures the raw samples with the simulator's true_heading_mag and
# `headingd watch --json` the headings; every heading is joined to its sample by t and the
# error RMS must stay within 1.3 x hypot(sigma, lag) + 0.1 deg, sigma = 0.3 uT / 20 uT rad
# (+ accel, tests/e2e/e2e_check.py) and lag = 30 deg/s (the drive's turn rate bound) / 75 Hz;
# the mean error is bounded by the lag + 4 sigma/sqrt(N). Then `headingd replay` of the
# recording must reproduce the same accuracy offline.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

N=250 # 5 s at 50 Hz
e2e_write_config "$E2E_WORK/drive.conf" 50 sim.motion=drive sim.heading_deg=250
e2e_start "$E2E_WORK/drive.conf" 10 --lcm-url memq://
timeout 20 "$HEADINGD_BIN" watch --json --count $((N + 20)) --socket "$E2E_SOCK" >"$E2E_WORK/w.jsonl" &
wpid=$!
sleep 0.2
timeout 20 "$HEADINGD_BIN" record --output "$E2E_WORK/rec.csv" --count $N --socket "$E2E_SOCK" ||
	fail "headingd record failed"
wait $wpid || fail "headingd watch failed"
head -n 3 "$E2E_WORK/rec.csv"
python3 "$E2E_CHECK" truth --rate-dps 30 --min-n $((N - 10)) --watch "$E2E_WORK/w.jsonl" --record "$E2E_WORK/rec.csv" ||
	fail "live headings do not match the simulator's truth"
# The truth must move, or this would only be the static test again.
python3 - "$E2E_WORK/rec.csv" <<'PY' || fail "the drive did not turn"
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
h = [float(r["true_heading_mag"]) for r in rows]
span = max(((b - a + 180) % 360 - 180) for a, b in zip(h, h[1:]))
turn = sum(abs((b - a + 180) % 360 - 180) for a, b in zip(h, h[1:]))
print(f"truth turned {turn:.1f} deg in total over {len(h)} samples")
sys.exit(0 if turn > 5 else 1)
PY
# Offline: replay of the recording through the same engine reproduces the live headings
# (after 0.5 s, when the accelerometer low-pass has forgotten its different start; the CSV
# keeps 8 significant digits, so within 0.05 deg) and so the truth.
timeout 20 "$HEADINGD_BIN" replay --input "$E2E_WORK/rec.csv" --config "$E2E_WORK/drive.conf" >"$E2E_WORK/replay.jsonl" ||
	fail "headingd replay failed"
python3 - "$E2E_WORK/replay.jsonl" "$E2E_WORK/w.jsonl" <<'PY' || fail "replay differs from the live daemon"
import bisect, json, math, sys
rep = [json.loads(l) for l in open(sys.argv[1])]
live = sorted((m["t"], m) for m in map(json.loads, open(sys.argv[2])))
lt = [t for t, _ in live]
diffs, errs = [], []
for r in rep:
    if r["t"] < rep[0]["t"] + 0.5 or not r["valid"]:
        continue
    errs.append((r["heading_mag"] - r["true_heading_mag"] + 180) % 360 - 180)
    i = bisect.bisect_left(lt, r["t"] - 50e-6)
    if i < len(lt) and abs(lt[i] - r["t"]) < 50e-6 and live[i][1]["valid"]:
        diffs.append(abs((r["heading_mag"] - live[i][1]["heading_mag"] + 180) % 360 - 180))
rms = math.sqrt(sum(e * e for e in errs) / len(errs))
print(f"replay: {len(diffs)} samples matched to live, largest difference {max(diffs):.4f} deg (bound 0.05); "
      f"replay error RMS vs truth {rms:.3f} deg over {len(errs)} (bound 1.347)")
sys.exit(0 if len(diffs) > 150 and max(diffs) <= 0.05 and rms <= 1.347 else 1)
PY
kill -TERM "$daemon_pid"
e2e_wait_exit 3 || fail "daemon did not stop"
echo "PASS: daemon headings match the simulator's truth while driving"
