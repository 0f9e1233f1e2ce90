#!/bin/bash
# Data safety of the calibration file.
# 1. kill -9 loops during save (tests/soak/calib_kill_loop.py): live recalibrations on a
#    tumbling simulator, SIGKILL at random moments of the save (and of the whole protocol,
#    and after it); after every kill the file is byte-for-byte the old or the new content,
#    the .bak the previous one, and the next start loads it. HEADINGD_KILL_ITERATIONS (10;
#    5 under a sanitizer build).
# 2. A corrupt file at start-up (empty, torn in half, one digit changed so the checksum
#    fails, binary garbage, valid JSON of the wrong shape) with [calibration] require = true:
#    the daemon starts and keeps serving, refuses the file with a message in the log
#    ("calibration refused: ...") and in status last_error, reports calibrated = false,
#    flags every HEADING invalid with "uncalibrated" in reject, leaves the file untouched,
#    and exits 0 on SIGTERM. The good file (the control) loads and gives valid headings.
# Runs as root (calibration commands need an authorised peer: root or the daemon's user;
# both hold here since the test starts the daemon itself).
set -uo pipefail

BIN=${HEADINGD_BIN:?HEADINGD_BIN must point at the headingd binary}
SRC=${HEADINGD_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}
if ldd "$BIN" 2>/dev/null | grep libasan >/dev/null; then
	ITER=${HEADINGD_KILL_ITERATIONS:-5}
else
	ITER=${HEADINGD_KILL_ITERATIONS:-10}
fi
# Not on tmpfs when avoidable: fsync and rename should be the real thing.
WORK=$(mktemp -d "${HEADINGD_BINARY_DIR:-/tmp}/headingd-data-safety.XXXXXX")
DPID=
cleanup() {
	[ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
	rm -rf "$WORK"
}
trap cleanup EXIT
status=0
fail() {
	echo "FAIL: $*" >&2
	status=1
}

# --- 1. kill -9 during save ---
mkdir -p "$WORK/kill"
if python3 "$SRC/tests/soak/calib_kill_loop.py" --bin "$BIN" --dir "$WORK/kill" --iterations "$ITER" --seed 1 \
	>"$WORK/kill.json" 2>"$WORK/kill.err"; then
	echo "kill loop: $(cat "$WORK/kill.json")"
else
	echo "kill loop: $(cat "$WORK/kill.json" 2>/dev/null)"
	cat "$WORK/kill.err" >&2
	tail -n 20 "$WORK/kill/daemon.log" >&2
	fail "kill -9 during save"
fi
if grep -Eq "AddressSanitizer|runtime error|LeakSanitizer" "$WORK/kill/daemon.log"; then
	fail "kill loop: sanitizer report in the daemon log"
fi
GOOD="$WORK/kill/calibration.json"
[ -s "$GOOD" ] || { fail "the kill loop left no calibration file to use as the control"; exit 1; }

# --- 2. corrupt files at start-up ---
# probe SOCKET: status, then 60 HEADINGs; prints one JSON line of what it saw.
probe() {
	python3 - "$1" <<'EOF'
import json, socket, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.connect(sys.argv[1])
s.settimeout(5)
f = s.makefile("rb")
s.sendall(b'{"cmd":"status"}\n{"cmd":"watch"}\n')
st, n, valid, uncal = None, 0, 0, 0
while n < 60:
    o = json.loads(f.readline())
    if o.get("class") == "STATUS":
        st = o
    elif o.get("class") == "HEADING":
        n += 1
        valid += bool(o["valid"])
        uncal += "uncalibrated" in o["reject"]
print(json.dumps({"calibrated": st["calibration"]["calibrated"], "sensor_state": st["sensor_state"],
                  "last_error": st["last_error"], "headings": n, "valid": valid, "uncalibrated": uncal}))
EOF
}

# run_case NAME CONTENT_FILE good|bad
run_case() {
	local name=$1 content=$2 expect=$3
	local dir="$WORK/case-$name"
	mkdir -p "$dir"
	cp "$content" "$dir/calibration.json"
	cp "$content" "$dir/original"
	cat >"$dir/conf" <<EOF
[sensor]
bus = sim
rate_hz = 50
[sim]
motion = static
hard_iron_ut = 12, -7, 4
soft_iron = 1.03, 0.02, 0, 0.02, 0.98, 0.01, 0, 0.01, 1.0
[socket]
path = $dir/s.sock
[calibration]
file = $dir/calibration.json
require = true
EOF
	"$BIN" run --config "$dir/conf" --lcm-url memq:// --seconds 30 >"$dir/log" 2>&1 &
	DPID=$!
	for _ in $(seq 250); do
		[ -S "$dir/s.sock" ] && break
		kill -0 "$DPID" 2>/dev/null || break
		sleep 0.02
	done
	if ! kill -0 "$DPID" 2>/dev/null; then
		fail "$name: headingd did not survive start-up: $(tail -n 3 "$dir/log")"
		DPID=
		return
	fi
	local seen
	seen=$(probe "$dir/s.sock") || { fail "$name: no status/headings from the daemon"; }
	echo "$name: $seen"
	kill -TERM "$DPID"
	wait "$DPID"
	local rc=$?
	DPID=
	[ "$rc" -eq 0 ] || fail "$name: exit status $rc after SIGTERM"
	cmp -s "$dir/original" "$dir/calibration.json" || fail "$name: the daemon changed the calibration file"
	if grep -Eq "AddressSanitizer|runtime error|LeakSanitizer" "$dir/log"; then
		fail "$name: sanitizer report: $(grep -E -m1 "AddressSanitizer|runtime error|LeakSanitizer" "$dir/log")"
	fi
	python3 - "$expect" "$seen" "$dir/log" "$name" <<'EOF' || status=1
import json, sys
expect, seen, log, name = sys.argv[1], json.loads(sys.argv[2]), open(sys.argv[3]).read(), sys.argv[4]
bad = []
if seen["sensor_state"] != "ok":
    bad.append("sensor_state %r" % seen["sensor_state"])
if expect == "good":
    if not seen["calibrated"]:
        bad.append("the good file was not loaded: %r" % seen["last_error"])
    if seen["valid"] < seen["headings"] - 5:
        bad.append("only %d of %d headings valid with a good calibration" % (seen["valid"], seen["headings"]))
    if "calibration refused" in log:
        bad.append("the good file was refused")
else:
    if seen["calibrated"]:
        bad.append("a corrupt file was accepted")
    if not seen["last_error"]:
        bad.append("status last_error is empty")
    if "calibration refused" not in log:
        bad.append("the log does not say 'calibration refused'")
    if seen["valid"] != 0:
        bad.append("%d headings valid while uncalibrated with require = true" % seen["valid"])
    if seen["uncalibrated"] != seen["headings"]:
        bad.append("%d of %d headings name 'uncalibrated'" % (seen["uncalibrated"], seen["headings"]))
for b in bad:
    print("FAIL: %s: %s" % (name, b), file=sys.stderr)
if expect != "good":
    refused = [l for l in log.splitlines() if "calibration refused" in l]
    print("  %s: %s" % (name, refused[0][:200] if refused else "(no refusal line)"))
sys.exit(1 if bad else 0)
EOF
}

BAD="$WORK/bad"
mkdir -p "$BAD"
: >"$BAD/empty"
size=$(stat -c %s "$GOOD")
head -c $((size / 2)) "$GOOD" >"$BAD/torn"
# One digit of the first number after "offset" changed: valid JSON, wrong checksum.
python3 - "$GOOD" "$BAD/digit" <<'EOF'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r'\d', t[t.index('"offset'):])
i = t.index('"offset') + m.start()
d = t[i]
open(sys.argv[2], "w").write(t[:i] + ("1" if d != "1" else "2") + t[i + 1:])
EOF
python3 -c 'import random, sys; r = random.Random(6); sys.stdout.buffer.write(bytes(r.randrange(256) for _ in range(700)))' >"$BAD/garbage"
echo '{"hello": "world"}' >"$BAD/shape"

run_case good "$GOOD" good
for c in empty torn digit garbage shape; do
	run_case "$c" "$BAD/$c" bad
done

[ "$status" -eq 0 ] && echo "PASS: data safety"
exit "$status"
