#!/usr/bin/env bash
# compare_daemon_outputs.sh: are two builds' daemon outputs byte for byte the same?
#   tools/bench/compare_daemon_outputs.sh BUILD_A BUILD_B [SECONDS]   (default 10)
# For a change meant to leave every output alone (a cost cut): each build's headingd runs on
# the simulator at 100 Hz for SECONDS under tools/bench/vclock_shim.c (CLOCK_MONOTONIC and
# CLOCK_REALTIME advance one period per sample-timer read, so samples have the same times in
# both runs), with a watcher, a raw watcher and lcm-logger (LCM udpm in a private network
# namespace, HEADING and HEADING_RAW); the HEADING lines, RAW lines and LCM messages are then
# compared by sample time. Worlds: the default DLHC drive; an AGR with misalignment,
# manoeuvre, vibration, a disruptor and an uncompensated temperature drift; a hard-iron step;
# a static pose; a tumble; a tilted spin; a drive with a [location] (true and grid north).
# COMPARE_WORLDS="default agr ..." picks some; COMPARE_NO_RAW=1 leaves the raw watcher out (the
# daemon then asks the simulator for no truth). Prints one line per world and output; exit 1
# when anything differs or fewer than 300 samples of an output were seen in both runs.
set -euo pipefail
a=$(cd "$1" && pwd)
b=$(cd "$2" && pwd)
secs=${3:-10}
src=$(cd "$(dirname "$0")/../.." && pwd)
# a private network namespace (as its own user namespace's root: multicast on lo needs it)
[ -n "${COMPARE_IN_NETNS:-}" ] || exec unshare -r -n env COMPARE_IN_NETNS=1 bash "$0" "$a" "$b" "$secs"
ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo
work=$(mktemp -d /tmp/headingd-compare.XXXXXX)
trap 'rm -rf "$work"' EXIT
cc -O2 -shared -fPIC -o "$work/vclock_shim.so" "$src/tools/bench/vclock_shim.c" -ldl
# the WMM for the [location] world: the first build's converted model, else the second's
magnetic="$a/data/magnetic"
[ -d "$magnetic" ] || magnetic="$b/data/magnetic"
declare -A worlds=(
	[default]=$'part = lsm303dlhc\nmotion = drive'
	[agr]=$'part = lsm303agr\nmotion = drive\nmisalignment_deg = 0.2, -0.1, 0.3\nlinear_accel_mps2 = 0.4\nvibration_mps2 = 0.3\ndisruptor_ut = 4, -3, 2\ndisruptor_period_s = 3\ndisruptor_duty = 0.3\nagr_uncomp_tempco_ut_per_c = 0.1\ntemperature_c = 31'
	[step]=$'part = lsm303dlhc\nmotion = drive\nhard_iron_ut = 12, -7, 4\nhard_iron_step_ut = 5, -4, 3\nhard_iron_step_at_s = 6'
	[static]=$'part = lsm303dlhc\nmotion = static\nheading_deg = 30'
	[tumble]=$'part = lsm303agr\nmotion = tumble'
	[spin]=$'part = lsm303dlhc\nmotion = spin\npitch_deg = 3\nroll_deg = -2'
	[location]=$'part = lsm303dlhc\nmotion = drive\n[location]\nlatitude_deg = -33.9\nlongitude_deg = 151.2\nheight_m = 60\nmodel_dir = '"$magnetic"
)
cat >"$work/watch.py" <<'PY'
import socket, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.connect(sys.argv[1])
s.sendall(b'{"cmd":"watch","raw":true}\n' if sys.argv[3] == "1" else b'{"cmd":"watch"}\n')
with open(sys.argv[2], "wb") as f:
    while True:
        data = s.recv(65536)
        if not data:
            break
        f.write(data)
PY
run_one() { # build outdir world
	local out=$2 run
	run=$(mktemp -d "$work/run.XXXXXX")
	mkdir -p "$out"
	printf '[sensor]\nbus = sim\nrate_hz = 100\naccel_odr_hz = 100\n[lcm]\nurl = udpm://239.255.76.67:7667?ttl=0\nraw_channel = HEADING_RAW\n[log]\nlevel = warning\n[sim]\n%s\n' \
		"${worlds[$3]}" >"$run/c.conf"
	lcm-logger -q --lcm-url='udpm://239.255.76.67:7667?ttl=0' "$out/lcm.log" >/dev/null 2>&1 &
	local logger=$!
	sleep 0.5
	VCLOCK_PERIOD_NS=10000000 LD_PRELOAD="$work/vclock_shim.so" "$1/headingd" run --config "$run/c.conf" \
		--socket "$run/s.sock" --state-dir "$run" --seconds "$secs" 2>"$out/daemon.log" &
	local daemon=$!
	for _ in $(seq 100); do [ -S "$run/s.sock" ] && break; sleep 0.05; done
	python3 "$work/watch.py" "$run/s.sock" "$out/heading.jsonl" 0 &
	local w1=$! w2=""
	: >"$out/raw.jsonl"
	if [ -z "${COMPARE_NO_RAW:-}" ]; then
		python3 "$work/watch.py" "$run/s.sock" "$out/raw.jsonl" 1 &
		w2=$!
	fi
	wait "$daemon" || true
	wait $w1 $w2 || true
	sleep 0.5
	kill "$logger" 2>/dev/null || true
	wait "$logger" 2>/dev/null || true
}
rc=0
for world in ${COMPARE_WORLDS:-default agr step static tumble spin location}; do
	run_one "$a" "$work/A-$world" "$world"
	run_one "$b" "$work/B-$world" "$world"
	python3 - "$work/A-$world" "$work/B-$world" "$world" "${COMPARE_NO_RAW:-}" <<'PY' || rc=1
import json, struct, sys
def lines(path, cls):
    d = {}
    for line in open(path, "rb"):
        try:
            j = json.loads(line)
        except ValueError:
            continue
        if j.get("class") == cls:
            d[j["t"]] = line
    return d
def lcm(path):
    d, data, i = {}, open(path, "rb").read(), 0
    while i + 28 <= len(data):
        _, _, _, cl, dl = struct.unpack(">IqqII", data[i:i + 28])
        i += 28
        channel = data[i:i + cl].decode()
        msg = data[i + cl:i + cl + dl]
        i += cl + dl
        d[(channel, struct.unpack(">q", msg[8:16])[0])] = msg  # after the fingerprint: utime
    return d
a, b, world, no_raw = sys.argv[1:5]
outputs = [("HEADING", lambda p: lines(p + "/heading.jsonl", "HEADING")), ("LCM", lambda p: lcm(p + "/lcm.log"))]
if not no_raw:
    outputs.insert(1, ("RAW", lambda p: lines(p + "/raw.jsonl", "RAW")))
bad = 0
for name, read in outputs:
    da, db = read(a), read(b)
    both = set(da) & set(db)
    differ = sorted(k for k in both if da[k] != db[k])
    true_north = sum(b'"heading_true":null' not in da[k] for k in both) if name == "HEADING" else 0
    print(f"{world}: {name}: {len(both)} samples in both runs, {len(differ)} differ" +
          (f" ({true_north} with a true heading)" if name == "HEADING" else ""))
    for k in differ[:2]:
        print(f"  A {da[k][:240]!r}\n  B {db[k][:240]!r}")
    bad += len(differ) + (len(both) < 300)
sys.exit(1 if bad else 0)
PY
done
exit $rc
