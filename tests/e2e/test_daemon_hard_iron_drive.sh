#!/usr/bin/env bash
# test_daemon_hard_iron_drive: hard-iron tracking through the daemon, against the simulator's truth
# (issue 15 item 1). The board is clean (no iron) and level-driving (drive tilt 0.5 deg, the
# drive run twice as fast, drive_time_scale 2: turns up to ~62 deg/s, so that the tracker sees
# its turns of headings in this test's ~45 s of wall time, not in the ~90 s of the default
# drive; the tracker's own settings are the defaults); its calibration is a planar fit
# (`headingd fit --method planar` of a synthetic level turn in the simulator's field), so
# [tracking] hard_iron = auto tracks. At STEP_AT_S of simulator time a payload adds STEP_UT
# (3, -4, 0 uT: 5 uT, in the plane) to the hard iron ([sim] hard_iron_step_ut / _at_s).
# Checked:
#  - before the step, status says hard_iron.state "tracking";
#  - the step is real: the recorded horizontal field |(mx, my)|, constant within 1 uT (1 sd)
#    on the level drive before it, swings with the heading by more than 2 uT (1 sd) after it;
#  - it is seen: a status poll says "suspect" (or the log says the field stopped fitting);
#  - it is applied and saved as a new calibration generation (status saves = 1, the log says
#    "saved the offset change"), the new file's offset minus the old one within 0.5 uT of
#    STEP_UT on each axis (replay's test and bench_hard_iron: within 0.1 uT), and status then
#    shows the tracker started afresh on the new file with < 0.5 uT left to correct;
#  - the watch stream against the truth (headings joined by t to `headingd record`'s rows):
#    from 2 s after the save to the rollback, >= 90 % valid and the mean |error| within
#    0.5 deg of the mean before the step (from 5 s to the step);
#  - `headingd calibrate --rollback` brings back the file's previous offset (within 1e-9).
# LCM on memq://. About 60 s of wall time: on a quiet machine the save comes about 36 s in (the
# step at 22 s, decided on half a turn, slewed in at 2 uT/s); RUN_S leaves 12 s more for a loaded one
# (a full -j2 ctest beside other builds once saw the slew still running at 40 s).
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

STEP_AT_S=22
RUN_S=58
RATE=50

# The planar calibration: a level turn (10 s a turn, 40 s) of the clean board in the
# simulator's default Earth field (20, 0, 45 uT NED: 49.24 uT, dip 66.0 deg), with its noise.
python3 - "$E2E_WORK/turn.csv" <<'PY'
import math, random, sys
random.seed(5)
f_n, f_d = 20.0, 45.0
with open(sys.argv[1], "w") as o:
    o.write("t,ax,ay,az,mx,my,mz\n")
    for i in range(2000):
        t = i * 0.02
        h = math.radians(36.0 * t)
        n = lambda s: random.gauss(0.0, s)
        # body FLU: the north component turns with the heading, down is -z
        o.write(f"{t:.3f},{n(0.02):.5f},{n(0.02):.5f},{9.80665 + n(0.02):.5f},"
                f"{f_n * math.cos(h) + n(0.3):.4f},{f_n * math.sin(h) + n(0.3):.4f},{-f_d + n(0.3):.4f}\n")
PY
timeout 30 "$HEADINGD_BIN" fit --input "$E2E_WORK/turn.csv" --output "$E2E_WORK/calibration.json" --method planar \
	--expected-field 49.244 >"$E2E_WORK/fit.txt" 2>&1 || { cat "$E2E_WORK/fit.txt"; fail "headingd fit --method planar failed"; }
cp "$E2E_WORK/calibration.json" "$E2E_WORK/calibration.before.json"

e2e_write_config "$E2E_WORK/drive.conf" $RATE sim.motion=drive sim.heading_deg=40 sim.drive_tilt_deg=0.5 \
	sim.drive_time_scale=2 "sim.hard_iron_step_ut=3, -4, 0" sim.hard_iron_step_at_s=$STEP_AT_S \
	"calibration.file=$E2E_WORK/calibration.json"
e2e_start "$E2E_WORK/drive.conf" $((RUN_S + 5)) --lcm-url memq://
t_start=$(date +%s.%N)
timeout $((RUN_S + 10)) "$HEADINGD_BIN" watch --json --count $(((RUN_S + 5) * RATE)) --socket "$E2E_SOCK" \
	>"$E2E_WORK/w.jsonl" 2>/dev/null &
wpid=$!
timeout $((RUN_S + 10)) "$HEADINGD_BIN" record --output "$E2E_WORK/rec.csv" --duration $RUN_S --socket "$E2E_SOCK" \
	>/dev/null 2>&1 &
rpid=$!
E2E_PIDS+=("$wpid" "$rpid")
[ "$(e2e_status_field hard_iron.state)" = tracking ] || fail "before the step status hard_iron is $(e2e_status_field hard_iron)"

# Poll status until the change is saved (or RUN_S - 8 s have gone), then roll it back.
saved=0
: >"$E2E_WORK/status.jsonl"
while python3 -c "import sys,time; sys.exit(0 if time.time() - $t_start < $RUN_S - 8 else 1)"; do
	e2e_status | python3 -c 'import json,sys,time; s=json.load(sys.stdin); print(json.dumps({"wall": time.time(), "hard_iron": s["hard_iron"]}))' \
		>>"$E2E_WORK/status.jsonl" || fail "status failed"
	if [ "$(tail -n 1 "$E2E_WORK/status.jsonl" | python3 -c 'import json,sys; print(json.load(sys.stdin)["hard_iron"]["saves"])')" -ge 1 ]; then
		saved=1
		break
	fi
	sleep 0.4
done
[ $saved = 1 ] || fail "no hard-iron save within $((RUN_S - 8)) s: last status $(tail -n 1 "$E2E_WORK/status.jsonl")"
t_saved=$(python3 -c "import time; print(time.time() - $t_start)")
cp "$E2E_WORK/calibration.json" "$E2E_WORK/calibration.saved.json"
sleep 1
e2e_status >"$E2E_WORK/status.after.json"
# the headings after the save, to judge, before the rollback
sleep 6
t_rollback=$(python3 -c "import time; print(time.time() - $t_start)")
timeout 10 "$HEADINGD_BIN" calibrate --rollback --socket "$E2E_SOCK" >"$E2E_WORK/rollback.txt" 2>&1 ||
	{ cat "$E2E_WORK/rollback.txt"; fail "calibrate --rollback failed"; }
wait "$rpid" || fail "headingd record failed"
kill "$wpid" 2>/dev/null || true
wait "$wpid" 2>/dev/null || true
grep -q "hard iron: saved the offset change" "$E2E_WORK/daemon.log" || fail "the log does not say the change was saved"

python3 - "$E2E_WORK" "$STEP_AT_S" "$t_saved" "$t_rollback" <<'PY' || fail "hard-iron tracking through the daemon"
import bisect, csv, json, math, sys
work, step_at, t_saved, t_rollback = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
STEP = (3.0, -4.0, 0.0)
bad = []
print(f"step at {step_at:.0f} s; saved at ~{t_saved:.1f} s, rolled back at ~{t_rollback:.1f} s (wall time from the start)")

def off(name):
    return json.load(open(f"{work}/{name}"))["mag"]["offset_ut"]

before, saved, now = off("calibration.before.json"), off("calibration.saved.json"), off("calibration.json")
change = [s - b for s, b in zip(saved, before)]
print("saved offset change %.3f, %.3f, %.3f uT (true step %s, tolerance 0.5 uT)" % (*change, STEP))
if any(abs(c - s) > 0.5 for c, s in zip(change, STEP)):
    bad.append("the saved offset change is not the step")
if any(abs(n - b) > 1e-9 for n, b in zip(now, before)):
    bad.append(f"after the rollback the offset is {now}, not {before}")
print("after rollback offset", [round(v, 4) for v in now], "previous", [round(v, 4) for v in before])

polls = [json.loads(l)["hard_iron"] for l in open(f"{work}/status.jsonl")]
states = [p["state"] for p in polls]
log = open(f"{work}/daemon.log").read()
print("status states polled:", " ".join(dict.fromkeys(states)), f"({len(polls)} polls)")
if "suspect" not in states and "the field stopped fitting" not in log:
    bad.append("the step was never seen (no suspect state, no log line)")
after = json.load(open(f"{work}/status.after.json"))["hard_iron"]
# after the save: the tracker starts afresh from the new generation (little unsaved), and
# offset_change_ut still says the whole change since the fit (the step's 5 uT; body frame,
# so its length is what is compared)
left = math.sqrt(sum(v * v for v in after["unsaved_change_ut"]))
since_fit = math.sqrt(sum(v * v for v in after["offset_change_ut"]))
print("status after the save:", after)
if after["saves"] != 1 or after["state"] not in ("tracking", "applied") or left > 0.5:
    bad.append(f"after the save status hard_iron is {after}")
if abs(since_fit - math.sqrt(sum(v * v for v in STEP))) > 0.5:
    bad.append(f"after the save status offset_change_ut is {after['offset_change_ut']}, not the step's 5 uT")

# Headings joined to the recorded truth by t; the daemon's t is its monotonic time: the
# simulator's clock starts with the daemon, so sim time = t - the first sample's t (+ its
# first period, a few ms: immaterial at these bounds).
rows = list(csv.DictReader(l for l in open(f"{work}/rec.csv") if not l.startswith("#")))
truth = sorted((float(r["t"]), float(r["true_heading_mag"])) for r in rows)
tt = [t for t, _ in truth]
heads = []
for line in open(f"{work}/w.jsonl"):
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("class") != "HEADING":
        continue
    i = bisect.bisect_left(tt, m["t"] - 50e-6)
    if i < len(tt) and abs(tt[i] - m["t"]) < 50e-6:
        heads.append((m["t"], m["valid"], m.get("heading_mag"), truth[i][1]))
if len(heads) < 0.8 * len(truth) or not heads:
    sys.exit(f"FAIL: only {len(heads)} headings matched {len(truth)} recorded rows")
t0 = heads[0][0] - 1.0 / 50  # the watch started with the daemon's first samples
# wall time (since the script's start) -> the daemon's t: both started within a second; the
# windows below keep 1-2 s off the events
def window(a, b):
    sel = [h for h in heads if a <= h[0] - t0 < b]
    errs = [abs((h[2] - h[3] + 180) % 360 - 180) for h in sel if h[1]]
    return sel, errs

sel, errs = window(5.0, step_at)
pre = sum(errs) / len(errs)
print(f"before the step: {len(errs)} of {len(sel)} valid, mean |error| {pre:.3f} deg")
def horizontal_sd(a, b):
    hs = [math.hypot(float(r["mx"]), float(r["my"])) for r in rows
          if r["mx"] and a <= float(r["t"]) - t0 < b]
    m = sum(hs) / len(hs)
    return math.sqrt(sum((h - m) ** 2 for h in hs) / len(hs))

sd_before, sd_after = horizontal_sd(5.0, step_at - 1.0), horizontal_sd(step_at + 1.0, step_at + 10.0)
print(f"recorded |(mx, my)| sd: {sd_before:.2f} uT before the step (bound 1), {sd_after:.2f} after (bound 2)")
if sd_before > 1.0 or sd_after < 2.0:
    bad.append("the simulator's step is not in the recorded field")
sel, errs = window(step_at + 0.1, step_at + 3.0)
print(f"the 3 s after the step: {len(errs)} of {len(sel)} published valid")
sel, errs = window(t_saved + 2.0, t_rollback - 1.0)
mean = sum(errs) / len(errs) if errs else float("inf")
print(f"after the save: {len(errs)} of {len(sel)} valid, mean |error| {mean:.3f} deg (bound {pre + 0.5:.3f})")
if len(sel) < 100 or len(errs) < 0.9 * len(sel) or mean > pre + 0.5:
    bad.append("the headings after the save are not back")
for b in bad:
    print("FAIL: " + b)
sys.exit(1 if bad else 0)
PY
kill -TERM "$daemon_pid"
e2e_wait_exit 5 || fail "daemon did not stop"
echo "PASS: the daemon tracked, applied, saved and rolled back a 5 uT hard-iron step"
