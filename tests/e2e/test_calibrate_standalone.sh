#!/usr/bin/env bash
# `headingd calibrate --standalone`: no daemon running; the command opens the (simulated) bus
# itself, collects, fits, saves. Checks: exit 0, a calibration file the daemon loads, the fitted
# hard iron close to the simulator's (40, -25, 30) uT (tolerance 1 uT: the fit's offset error is
# ~0.05 uT at this noise; the rest allows for the tumble's partial coverage), and, with --accel,
# an accelerometer model near identity: the simulated accelerometer has no bias or scale error
# (offset within 0.1 m/s^2, matrix within 1 % of I).
set -euo pipefail
bin=${HEADINGD_BIN:?}
dir=$(mktemp -d /tmp/headingd-standalone.XXXXXX)
trap 'rm -rf "$dir"' EXIT
cat >"$dir/headingd.conf" <<CONF
[sensor]
bus = sim
[sim]
motion = tumble
tumble_rate_dps = 180
hard_iron_ut = 40, -25, 30
[calibration]
file = $dir/calibration.json
[lcm]
url = memq://
[socket]
path = $dir/unused.sock
CONF
timeout 200 "$bin" calibrate --standalone --config "$dir/headingd.conf" --accel --yes --timeout 150 </dev/null | tail -n 4
python3 - "$dir/calibration.json" <<'PY' || { echo "0 passed, 1 failed"; exit 1; }
import json, sys
cal = json.load(open(sys.argv[1]))
off = cal["mag"]["offset_ut"]
err = max(abs(a - b) for a, b in zip(off, (40.0, -25.0, 30.0)))
print("method", cal["method"], "offset", [round(v, 3) for v in off], "max error %.3f uT" % err)
acc = cal.get("accel")
print("accel", acc)
acc_ok = bool(acc) and max(abs(v) for v in acc["offset_mps2"]) < 0.1 and all(
    abs(acc["matrix"][r][c] - (1.0 if r == c else 0.0)) < 0.01 for r in range(3) for c in range(3))
sys.exit(0 if err < 1.0 and cal["method"] != "planar" and acc_ok else 1)
PY
"$bin" replay --input /dev/null --calibration "$dir/calibration.json" >/dev/null 2>"$dir/err" || true
if grep -qi "damaged\|refused" "$dir/err"; then
	echo "FAIL: the saved calibration does not load: $(cat "$dir/err")"; echo "0 passed, 1 failed"; exit 1
fi
echo "PASS: standalone calibration saved and loadable"
echo "1 passed, 0 failed"
