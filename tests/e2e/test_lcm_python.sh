#!/usr/bin/env bash
# test_lcm_python: LCM interoperability of the shipped pieces.
#  1. tools/bindings/lcm/{c,python} (shipped generated code) matches what lcm-gen makes from tools/bindings/lcm/*.lcm.
#  2. Inside a private network namespace (unshare -n; lo up with multicast, 224.0.0.0/4 via lo;
#     nothing reaches this machine's interfaces), tools/publish_heading_tool publishes a known
#     series over udpm through lcm_publisher (LCM 1.3.1, C) and both example subscribers, the C
#     tools/subscribe_heading_tool and the Python tools/examples/subscribe_heading.py (PyPI `lcm`), must
#     print every field exactly as published, NaN as null.
#  3. Both subscribers exit 1 on --timeout when nothing arrives.
# Python's `lcm` comes from the system if importable, else from a venv in the build directory
# (pip install lcm==1.5.3); with PyPI unreachable or namespaces not permitted, those parts are
# skipped with a message.
set -euo pipefail
src=${HEADINGD_SOURCE_DIR:?run through ctest (HEADINGD_SOURCE_DIR unset)}
bin=${HEADINGD_BINARY_DIR:?run through ctest (HEADINGD_BINARY_DIR unset)}
pub="$bin/tools/publish_heading_tool"
csub="$bin/tools/subscribe_heading_tool"
pysub="$src/tools/examples/subscribe_heading.py"
LCM_PIP_VERSION=1.5.3

skip() {
	echo "SKIP: $*"
	exit 0
}

echo "== shipped bindings are current"
"$src/tools/scripts/gen-lcm-bindings.sh" --check

for tool in "$pub" "$csub"; do
	[ -x "$tool" ] || { echo "FAIL: $tool not built" >&2; exit 1; }
done

echo "== Python lcm module"
# From / and with lcm.LCM: in a source tree, the lcm/ directory of .lcm files would otherwise
# import as an empty namespace package.
has_lcm() { (cd / && "$1" -c 'import lcm; lcm.LCM') 2>/dev/null; }
py=""
if has_lcm python3; then
	py=python3
else
	venv="$bin/lcm-venv"
	if ! has_lcm "$venv/bin/python"; then
		rm -rf "$venv"
		python3 -m venv "$venv" || skip "python3 -m venv failed (install python3-venv); C parts checked only by test_lcm_publisher"
		if ! timeout 180 "$venv/bin/pip" install --quiet --disable-pip-version-check "lcm==$LCM_PIP_VERSION"; then
			rm -rf "$venv"
			skip "pip install lcm==$LCM_PIP_VERSION failed (PyPI unreachable?): Python subscriber not tested"
		fi
	fi
	py="$venv/bin/python"
fi
"$py" -c 'import lcm, sys; print("python", sys.version.split()[0], "lcm module", getattr(lcm, "__file__", "?"))'

echo "== udpm inside a private network namespace"
netns=(unshare -n)
if ! unshare -n true 2>/dev/null; then
	netns=(unshare -r -n)
	unshare -r -n true 2>/dev/null || skip "unshare -n not permitted here: udpm interop not tested (memq covered by test_lcm_publisher)"
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export pub csub pysub py work
"${netns[@]}" bash -euo pipefail -c '
	ip link set lo up multicast on
	ip route add 224.0.0.0/4 dev lo
	url="udpm://239.255.76.67:7667?ttl=0"
	"$csub" --url "$url" --count 6 --timeout 15 >"$work/c.jsonl" 2>"$work/c.err" &
	cpid=$!
	"$py" "$pysub" --url "$url" --count 6 --timeout 15 >"$work/py.jsonl" 2>"$work/py.err" &
	ppid=$!
	# Let both subscribe before the first message; the publisher keeps going long enough
	# that a slow start only shifts which messages are seen, and each line is checked on its own.
	sleep 1
	"$pub" --url "$url" --count 40 --interval 0.05 >"$work/pub.out"
	status=0
	wait $cpid || { echo "C subscriber failed: $(cat "$work/c.err")" >&2; status=1; }
	wait $ppid || { echo "Python subscriber failed: $(cat "$work/py.err")" >&2; status=1; }
	# Nothing is published on NOBODY: both must give up with status 1.
	if "$csub" --url "$url" --channel NOBODY --count 1 --timeout 0.5 >/dev/null 2>&1; then
		echo "C subscriber ignored --timeout" >&2; status=1
	fi
	if "$py" "$pysub" --url "$url" --channel NOBODY --count 1 --timeout 0.5 >/dev/null 2>&1; then
		echo "Python subscriber ignored --timeout" >&2; status=1
	fi
	exit $status
'
cat "$work/pub.out"

# Recompute tools/publish_heading_tool's series (documented in its header) and compare exactly.
python3 - "$work/c.jsonl" "$work/py.jsonl" <<'PY'
import json, math, sys
BASE = 1700000000000000
NAMES = ["field", "dip", "gravity", "rate", "disruptor", "saturated", "holdoff", "sensor", "uncalibrated", "tilt"]

def expected(i):
    located = i % 2 == 0
    mag = math.fmod(37.5 * i, 360.0) + 0.125
    valid = i % 3 == 0
    reject = 0 if valid else 1 << (i % 9)
    true = mag + 2.5 if located else None
    return {
        "channel": "HEADING", "utime": BASE + i, "heading_mag": mag,
        "heading_true": true, "heading_grid": true - 1.25 if located else None,
        "declination": 2.5 if located else None, "convergence": 1.25 if located else None,
        "pitch": -1.5 * i, "roll": 0.25 * i, "field": 48.0 + i / 64.0, "dip": 66.5,
        "valid": valid, "reject": reject,
        "reject_names": [n for b, n in enumerate(NAMES) if reject & (1 << b)],
        "age_us": 0 if valid else 1000 * i,
    }

failed = 0
for path in sys.argv[1:]:
    lines = [l for l in open(path) if l.strip()]
    if len(lines) != 6:
        print(f"FAIL {path}: {len(lines)} messages, want 6"); failed += 1
    for line in lines:
        got = json.loads(line)
        i = got["utime"] - BASE
        want = expected(i)
        if not 0 <= i < 40 or got != want:
            print(f"FAIL {path}: message {i}:\n  got  {got}\n  want {want}"); failed += 1
    print(f"{path}: {len(lines)} messages checked field by field")
sys.exit(1 if failed else 0)
PY
echo "PASS: C and Python subscribers decode headingd.heading_t from LCM udpm (netns) exactly"
