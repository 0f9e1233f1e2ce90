#!/usr/bin/env bash
# `headingd probe`: the first command a user runs. On the simulator (noise-free truth: a level
# sensor facing magnetic north in the default field (20, 0, 45) uT NED, i.e. (20, 0, -45) uT in
# the FLU sensor frame, and +9.81 m/s^2 on z) each part is detected and one sample is within
# a few noise sigmas (0.3 uT, 0.02 m/s^2) of the truth; a missing bus is a clear error.
set -euo pipefail
bin=${HEADINGD_BIN:?}
fails=0
passes=0
check() { # description python-condition json
	if python3 -c "import json,sys; d=json.loads(sys.argv[2]); sys.exit(0 if ($1) else 1)" "$1" "$2"; then
		echo "PASS: $3"; passes=$((passes + 1))
	else
		echo "FAIL: $3: $1 (got $2)"; fails=$((fails + 1))
	fi
}
near='abs(d["mag"]["ut"][0]-20)<1.5 and abs(d["mag"]["ut"][1])<1.5 and abs(d["mag"]["ut"][2]+45)<1.5 and abs(d["accel"]["mps2"][2]-9.80665)<0.15 and abs(d["accel"]["mps2"][0])<0.15'
for part in lsm303dlhc lsm303agr; do
	out=$("$bin" probe --bus sim --sim-part "$part" --json)
	check "d[\"part\"] == \"$part\" and d[\"accel\"][\"valid\"] and d[\"mag\"][\"valid\"]" "$out" "$part detected with valid readings"
	check "$near" "$out" "$part sample matches the simulator's truth"
done
out=$("$bin" probe --bus sim --sim-part lsm303agr --part lsm303dlhc 2>&1 || true)
if grep -qi "lsm303dlhc" <<<"$out" && grep -qi "lsm303agr" <<<"$out"; then
	echo "PASS: configured part that disagrees names both"; passes=$((passes + 1))
else
	echo "FAIL: part mismatch message: $out"; fails=$((fails + 1))
fi
set +e
out=$("$bin" probe --bus /dev/i2c-99 2>&1)
rc=$?
set -e
if [ $rc -eq 1 ] && grep -q "modprobe i2c-dev" <<<"$out"; then
	echo "PASS: missing bus: $out"; passes=$((passes + 1))
else
	echo "FAIL: missing bus: rc=$rc $out"; fails=$((fails + 1))
fi
echo "$passes passed, $fails failed"
[ $fails -eq 0 ]
