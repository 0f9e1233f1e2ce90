#!/usr/bin/env bash
# The quick start (tools/scripts/run-sim.sh, README's first command) shows the product: it
# calibrates the simulator through `headingd calibrate` (accepted and applied), then drives
# and `headingd watch` shows valid headings with the simulator's truth and the error beside
# them. Ground truth: the world model's heading. Tolerances: >= 90 % of the watch lines OK
# (the first after a restart settle); on the OK lines the per-sample noise at 0.3 uT in a
# 51 uT / 66 deg field is 0.8 deg (1 sigma) and the fit expects 0.8 deg more, so the RMS
# error <= 1.8 deg (1.5 x their sum in quadrature), the mean (systematic) error <= 1 deg
# and the worst <= 5 deg; the printed error equals estimate - truth (0.15 deg, rounding). A heading never held yet reads "never".
# LCM stays inside a private network namespace (sim.conf publishes on the default udpm).
set -euo pipefail
. "${HEADINGD_SOURCE_DIR:?}/tests/e2e/lib.sh"
E2E_NETNS_TIMEOUT_S=240 e2e_netns "run-sim.sh" "$0"
bin=$HEADINGD_BIN
src=$E2E_SRC
dir=$E2E_WORK

HEADINGD_SIM_SKIP_BUILD=1 HEADINGD_RUN_SECONDS=5 timeout 200 "$src/tools/scripts/run-sim.sh" \
	>"$dir/out" 2>&1 </dev/null || { cat "$dir/out"; echo "0 passed, 1 failed"; exit 1; }
python3 - "$dir/out" <<'PY'
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
fails = []
if "verdict: ACCEPTED" not in text or "applied and saved" not in text:
    fails.append("the calibration was not accepted and applied")
if "age -1" in text:
    fails.append("'age -1' printed")
lines = [l for l in text.splitlines() if l.startswith("mag ")]
ok = [l for l in lines if l.endswith("| OK")]
errs = []
for l in ok:
    m = re.search(r"mag +([-\d.]+)°.*sim truth +([-\d.]+)° err +([-+\d.]+)°", l)
    if not m:
        fails.append("no truth and error on: " + l)
        break
    est, truth, err = map(float, m.groups())
    diff = (est - truth + 180.0) % 360.0 - 180.0
    if abs(diff - err) > 0.15:
        fails.append("printed error %+.1f is not estimate - truth %+.2f: %s" % (err, diff, l))
    errs.append(err)
share = len(ok) / len(lines) if lines else 0.0
nan = float("nan")
mean = sum(errs) / len(errs) if errs else nan
rms = (sum(e * e for e in errs) / len(errs)) ** 0.5 if errs else nan
worst = max(abs(e) for e in errs) if errs else nan
print("watch lines %d, OK %.1f %%, error mean %+.2f deg, RMS %.2f deg, worst %.2f deg" % (len(lines),
      100 * share, mean, rms, worst))
if share < 0.9:
    fails.append("only %.1f %% of %d lines OK" % (100 * share, len(lines)))
if not (abs(mean) <= 1.0 and rms <= 1.8 and worst <= 5.0):
    fails.append("heading error mean %+.2f (limit 1), RMS %.2f (limit 1.8), worst %.2f deg (limit 5)" % (mean, rms, worst))
for f in fails:
    print("FAIL:", f)
sys.exit(1 if fails else 0)
PY
passes=1

# Never a good heading (a 300 uT hard iron saturates the magnetometer): "never", not an age.
cat >"$dir/held.conf" <<CONF
[sensor]
bus = sim
[sim]
motion = static
hard_iron_ut = 300, 0, 0
[lcm]
url = memq://
[socket]
path = $dir/held.sock
[calibration]
file = $dir/held-cal.json
CONF
"$bin" run --config "$dir/held.conf" --state-dir "$dir" >"$dir/held.log" 2>&1 &
E2E_PIDS+=($!)
for _ in $(seq 50); do [ -S "$dir/held.sock" ] && break; sleep 0.1; done
held=$(timeout 20 "$bin" watch --socket "$dir/held.sock" --count 3 || true)
if grep -q "HELD (saturated) last good: never" <<<"$held" && ! grep -q "age -1" <<<"$held"; then
	passes=$((passes + 1))
else
	echo "FAIL: a never-good heading: $held"
	echo "$passes passed, 1 failed"
	exit 1
fi
echo "$passes passed, 0 failed"
