# vm-test.sh: runs inside the qemu VM (busybox sh, as root, PID 1's child) against Debian's
# own kernel: the real i2c-dev character device in front of i2c-stub, which emulates the two
# LSM303 I2C devices (accelerometer 0x19, magnetometer 0x1E) as plain 256-byte register files.
#
# Every result is one console line "QEMU-TEST PASS: ...", "QEMU-TEST FAIL: ..." or
# "QEMU-TEST NOTRUN: ..." (a check that could not be run); the host script fails on any
# FAIL and on a missing "QEMU-TEST DONE" from /init.
#
# i2c-stub facts this relies on (drivers/i2c/i2c-stub.c): SMBus only (byte-data reads and
# writes, I2C block reads); a block read at register R returns registers R, R+1, ...; the
# LSM303 accelerometer's auto-increment flag (SUB bit 7) is therefore just part of the
# register number, so every accelerometer register is written at R and at R|0x80, exactly
# as a real part answers both. The magnetometers increment by themselves (no SUB bit 7), so
# their registers exist only at R: a driver that set bit 7 there would read zeros and fail.
# A chip address not in chip_addr makes every transfer fail (the device "does not answer").
#
# Scenarios: LSM303DLHC (probe with defaults and with the daemon's settings; daemon: control
# registers, heading level and tilted, register changes followed, stale data-ready, brown-out
# re-initialisation, wrong WHO_AM_I, adapter removed, accelerometer address missing,
# recovery time), then LSM303AGR (probe, wrong configured part refused, daemon: control
# registers incl. offset cancellation, heading, roll, saturation and its hold-off), then the
# GPIO lines (gpio-test.sh: disruptor and data-ready lines on a mock gpiolib chip).

FAILS=0
PASSES=0
HEADINGD=/bin/headingd
SOCK=/tmp/headingd.sock
STUB=/lib/modules/i2c-stub.ko
BUS=
DAEMON_PID=

pass() { PASSES=$((PASSES + 1)); echo "QEMU-TEST PASS: $*"; }
fail() { FAILS=$((FAILS + 1)); echo "QEMU-TEST FAIL: $*"; }
notrun() { echo "QEMU-TEST NOTRUN: $*"; }
info() { echo "QEMU-TEST INFO: $*"; }
# Seconds since boot, centisecond resolution (busybox date has whole seconds only).
now_s() { cut -d' ' -f1 /proc/uptime; }
elapsed() { awk -v a="$1" -v b="$(now_s)" 'BEGIN { printf "%.2f", b - a }'; }
hex() { printf '0x%02x' $(($1 & 0xff)); }

# ---- JSON (compact, as headingd prints it) -----------------------------------------------
# The text after the first "KEY": of JSON (so nested objects can be chained).
jafter() { printf '%s' "$2" | awk -v k="\"$1\":" '{ i = index($0, k); if (i) print substr($0, i + length(k)) }'; }
# The first value of KEY: a number, true/false/null, a "string" (without quotes) or an [array].
jval() {
	jafter "$1" "$2" | awk '{
		if (substr($0, 1, 1) == "\"") { s = substr($0, 2); print substr(s, 1, index(s, "\"") - 1); exit }
		if (substr($0, 1, 1) == "[") { print substr($0, 1, index($0, "]")); exit }
		if (match($0, /^[-+0-9.eE]+|^true|^false|^null/)) print substr($0, 1, RLENGTH) }'
}
# |got - want| <= tol (plain numbers).
near() { awk -v g="$1" -v w="$2" -v t="$3" 'BEGIN { d = g - w; if (d < 0) d = -d; exit !(g != "" && d <= t) }'; }
# Same for angles in degrees, across 0/360.
near_deg() {
	awk -v g="$1" -v w="$2" -v t="$3" 'BEGIN { if (g == "" || g == "null") exit 1; d = g - w
		while (d > 180) d -= 360; while (d < -180) d += 360; if (d < 0) d = -d; exit !(d <= t) }'
}

# ---- ground truth: include/headingd/base/frames.h ----------------------------------------------
# Sensor frame = body frame here (identity mount). East = m x a, North = a x East (both
# normalised), heading = atan2(East.x, North.x) in [0, 360); pitch = asin(a_x / |a|). Inputs are raw
# right-justified counts and the datasheet sensitivities (accel per count; mag X/Y and Z
# per count), so the expectation is computed from the preload, not from headingd.
expect() {
	mathawk -v ax="$1" -v ay="$2" -v az="$3" -v sa="$4" -v mx="$5" -v my="$6" -v mz="$7" \
		-v sxy="$8" -v sz="$9" 'BEGIN {
		pi = atan2(0, -1)
		ax *= sa; ay *= sa; az *= sa; mx *= sxy; my *= sxy; mz *= sz
		ex = my * az - mz * ay; ey = mz * ax - mx * az; ez = mx * ay - my * ax
		nx = ay * ez - az * ey; ny = az * ex - ax * ez; nz = ax * ey - ay * ex
		# East and North are unit vectors in the formula (|North| = |a| |East|).
		ne = sqrt(ex * ex + ey * ey + ez * ez); nn = sqrt(nx * nx + ny * ny + nz * nz)
		h = atan2(ex / ne, nx / nn) * 180 / pi; if (h < 0) h += 360
		n = sqrt(ax * ax + ay * ay + az * az); s = ax / n
		p = atan2(s, sqrt(1 - s * s)) * 180 / pi
		printf "%.4f %.4f\n", h, p }'
}

# ---- i2c-stub ----------------------------------------------------------------------------
stub_bus() {
	for a in /sys/class/i2c-adapter/i2c-*; do
		[ -e "$a/name" ] || continue
		if grep -q "SMBus stub driver" "$a/name"; then
			echo "${a##*/i2c-}"
			return 0
		fi
	done
	return 1
}

# stub_load ADDRS: insmod i2c-stub with chip_addr=ADDRS; sets BUS and waits for /dev/i2c-BUS.
stub_load() {
	insmod "$STUB" chip_addr="$1" || return 1
	BUS=$(stub_bus) || return 1
	for _ in 1 2 3 4 5 6 7 8 9 10; do
		[ -c "/dev/i2c-$BUS" ] && return 0
		sleep 0.2
	done
	return 1
}

# rmmod fails while a process holds /dev/i2c-N open (i2c-dev pins the adapter's module);
# a retrying daemon opens it only briefly, so try for a while.
stub_unload() {
	t0=$(now_s)
	while ! rmmod i2c_stub 2>/dev/null; do
		near "$(elapsed "$t0")" 0 10 || return 1
		sleep 0.1
	done
	return 0
}

wr() { i2cset -y "$BUS" "$1" "$2" "$3" b >/dev/null 2>&1 || fail "i2cset $BUS $1 $2 $3"; }
rd() { i2cget -y "$BUS" "$1" "$2" b 2>/dev/null; }
# Accelerometer register at R and at R|0x80 (see the header comment).
acc() { wr 0x19 "$(hex "$1")" "$2"; wr 0x19 "$(hex $(($1 | 0x80)))" "$2"; }
mag() { wr 0x1e "$(hex "$1")" "$2"; }
# 16-bit word at REG..REG+1: acc16/mag16 REG VALUE le|be
acc16() {
	if [ "$3" = le ]; then acc "$1" "$(hex "$2")"; acc $(($1 + 1)) "$(hex $(($2 >> 8)))"
	else acc "$1" "$(hex $(($2 >> 8)))"; acc $(($1 + 1)) "$(hex "$2")"; fi
}
mag16() {
	if [ "$3" = le ]; then mag "$1" "$(hex "$2")"; mag $(($1 + 1)) "$(hex $(($2 >> 8)))"
	else mag "$1" "$(hex $(($2 >> 8)))"; mag $(($1 + 1)) "$(hex "$2")"; fi
}

# Both parts' accelerometers: WHO_AM_I_A (0Fh) = 0x33; STATUS_REG_A (27h) = 0x0F (ZYXDA and
# each axis' new-data bit); OUT_X_L_A.. (28h..2Dh) little-endian, 12-bit high-resolution
# counts left-justified in the 16-bit word.
accel_preload() {
	acc 0x0f 0x33
	acc 0x27 0x0f
	acc16 0x28 $(($1 << 4)) le
	acc16 0x2a $(($2 << 4)) le
	acc16 0x2c $(($3 << 4)) le
}

# LSM303DLHC magnetometer: IRA/IRB/IRC_REG_M (0Ah..0Ch) = 'H' '4' '3'; SR_REG_M (09h) DRDY;
# outputs from 03h in the order X, Z, Y, high byte first; TEMP_OUT_H/L_M (31h/32h).
dlhc_mag_preload() {
	mag 0x0a 0x48
	mag 0x0b 0x34
	mag 0x0c 0x33
	mag 0x09 0x01
	mag16 0x03 "$1" be
	mag16 0x05 "$3" be
	mag16 0x07 "$2" be
	mag16 0x31 $((200 << 4)) be
}

# LSM303AGR: WHO_AM_I_M (4Fh) = 0x40; STATUS_REG_M (67h) = 0x0F; OUTX_L_REG_M.. (68h..6Dh)
# X, Y, Z little-endian; accelerometer OUT_TEMP_L/H_A (0Ch/0Dh).
agr_mag_preload() {
	mag 0x4f 0x40
	mag 0x67 0x0f
	mag16 0x68 "$1" le
	mag16 0x6a "$2" le
	mag16 0x6c "$3" le
	acc16 0x0c $((2 << 8)) le
}

# Power-on reset values of the control registers the driver writes (DLHC Table 17, AGR
# register map), so every check below sees what the driver wrote, not what was there.
dlhc_ctrl_reset() {
	acc 0x20 0x07; acc 0x23 0x00
	mag 0x00 0x10; mag 0x01 0x20; mag 0x02 0x03
}
agr_ctrl_reset() {
	acc 0x1f 0x00; acc 0x20 0x07; acc 0x23 0x00
	mag 0x60 0x03; mag 0x61 0x00; mag 0x62 0x00
}

# check_regs WHAT "addr reg want name" ...: read back each control register with i2cget.
check_regs() {
	what=$1
	shift
	bad=
	for spec in "$@"; do
		set -- $spec
		got=$(rd "$1" "$2")
		[ "$got" = "$3" ] || bad="$bad $4($1:$2)=$got,want $3"
	done
	if [ -z "$bad" ]; then pass "$what: control registers match the datasheet values"
	else fail "$what: control registers:$bad"; fi
}

# A sanitizer build's report in a probe's stderr is a failure even if probe exited 0.
san_check() { # FILE WHAT
	if grep -qE 'runtime error:|AddressSanitizer|LeakSanitizer' "$1"; then
		fail "$2: sanitizer report: $(grep -m1 -E 'runtime error:|Sanitizer' "$1")"
	fi
}

# ---- daemon ---------------------------------------------------------------------------
# `status --json` is pretty-printed: fold it to one compact line for jval.
status_json() {
	timeout 10 "$HEADINGD" status --socket "$SOCK" --json 2>/dev/null | tr '\n' ' ' |
		sed 's/^ *//; s/": /":/g; s/\([[{,]\) *"/\1"/g; s/ *\([]}]\)/\1/g'
}
# One HEADING message from the socket.
heading_json() {
	timeout 10 "$HEADINGD" watch --socket "$SOCK" --count "${1:-1}" --json 2>/dev/null |
		grep '"class":"HEADING"' | tail -n1
}

# wait_status KEY VALUE SECONDS: poll the status until KEY reads VALUE.
wait_status() {
	t0=$(now_s)
	while :; do
		ST=$(status_json)
		[ "$(jval "$1" "$ST")" = "$2" ] && return 0
		near "$(elapsed "$t0")" 0 "$3" || return 1
		sleep 0.2
	done
}

# Heading and pitch tolerance. The preload is exact counts, so once the accelerometer
# low-pass has settled the only error left is floating point: 0.05 deg is tight enough to
# catch a wrong sensitivity, axis order or sign, and loose enough to never flake.
TOL_DEG=0.05

# wait_heading WANT_HEADING WANT_PITCH SECONDS: until a valid heading within TOL_DEG (and
# pitch within TOL_DEG) arrives; HJ holds the last message, WAITED the time it took.
wait_heading() {
	t0=$(now_s)
	while :; do
		HJ=$(heading_json 1)
		if [ "$(jval valid "$HJ")" = true ] && near_deg "$(jval heading_mag "$HJ")" "$1" "$TOL_DEG" &&
			near "$(jval pitch "$HJ")" "$2" "$TOL_DEG"; then
			WAITED=$(elapsed "$t0")
			return 0
		fi
		WAITED=$(elapsed "$t0")
		near "$WAITED" 0 "$3" || return 1
		sleep 0.1
	done
}

# wait_invalid SECONDS: until a HEADING flagged invalid arrives (HJ holds it).
wait_invalid() {
	t0=$(now_s)
	while :; do
		HJ=$(heading_json 1)
		[ "$(jval valid "$HJ")" = false ] && return 0
		near "$(elapsed "$t0")" 0 "$1" || return 1
		sleep 0.1
	done
}

# check_stream WHAT WANT_HEADING WANT_PITCH: `watch --count 3`: three HEADING messages, in
# time order, each valid and at the expected heading and pitch.
check_stream() {
	timeout 10 "$HEADINGD" watch --socket "$SOCK" --count 3 --json 2>&1 | grep '"class":"HEADING"' >/tmp/stream.log
	n=0 bad= last=0
	while read -r line; do
		n=$((n + 1))
		t=$(jval t "$line")
		near "$t" 0 "$last" && bad="$bad message $n not after the previous (t $t);"
		last=$t
		[ "$(jval valid "$line")" = true ] && near_deg "$(jval heading_mag "$line")" "$2" "$TOL_DEG" &&
			near "$(jval pitch "$line")" "$3" "$TOL_DEG" || bad="$bad message $n: $line;"
	done </tmp/stream.log
	[ "$n" -eq 3 ] || bad="$bad $n HEADING messages, want 3;"
	if [ -z "$bad" ]; then pass "$1: watch --count 3: three valid headings in order at $2"
	else fail "$1: watch --count 3:$bad"; fi
}

daemon_start() { # CONFIG
	rm -f "$SOCK"
	mkdir -p /tmp/state
	"$HEADINGD" run --config "$1" --state-dir /tmp/state >/tmp/daemon.log 2>&1 &
	DAEMON_PID=$!
}

daemon_stop() { # WHAT
	[ -n "$DAEMON_PID" ] || return 0
	kill -TERM "$DAEMON_PID" 2>/dev/null
	t0=$(now_s)
	while kill -0 "$DAEMON_PID" 2>/dev/null; do
		if ! near "$(elapsed "$t0")" 0 5; then
			fail "$1: daemon still running 5 s after SIGTERM"
			kill -KILL "$DAEMON_PID"
			break
		fi
		sleep 0.1
	done
	wait "$DAEMON_PID"
	rc=$?
	if [ $rc -eq 0 ]; then pass "$1: daemon exits 0 on SIGTERM"
	else fail "$1: daemon exit status $rc on SIGTERM"; fi
	DAEMON_PID=
	# A sanitizer build reports and carries on (UBSan) or exits non-zero (ASan, LSan).
	if grep -qE 'runtime error:|AddressSanitizer|LeakSanitizer' /tmp/daemon.log; then
		fail "$1: sanitizer report in the daemon log: $(grep -m1 -E 'runtime error:|Sanitizer' /tmp/daemon.log)"
	fi
	sed 's/^/QEMU-TEST LOG: daemon: /' /tmp/daemon.log | tail -n 25
}

write_config() { # FILE, extra [sensor] lines on stdin
	{
		echo "[sensor]"
		echo "bus = /dev/i2c-$BUS"
		cat
		echo "verify_interval_s = 1"
		# i2c-stub's registers hold still between i2cset calls, exactly what a frozen part
		# looks like; the stuck-output detector has its own tests (test_stuck_detector,
		# test_fault_injection), so it is off here.
		echo "stuck_readings = 0"
		echo "[gates]"
		# Register steps are not rotations: the turn-rate gate would rightly call a jump of
		# 100 degrees between two samples implausible, and the local field gates a step of
		# |m| and dip that no rotation makes (those gates have their own tests, test_gates).
		echo "rate_enabled = false"
		echo "local_enabled = false"
		echo "[calibration]"
		echo "file = /tmp/state/calibration.json"
		echo "[lcm]"
		echo "url = memq://"
		echo "[socket]"
		echo "path = $SOCK"
		echo "[log]"
		echo "level = debug"
	} >"$1"
}

# ===========================================================================================
info "kernel $(uname -r), $(nproc) cpu"
mathawk 'BEGIN { exit !(atan2(0, -1) > 3.14159) }' || fail "no /bin/mathawk with atan2: expected headings cannot be computed"

for m in $(cat /lib/modules/load-order); do
	[ "$m" = i2c-stub ] && continue
	insmod "/lib/modules/$m.ko" || fail "insmod $m"
done
if ! stub_load 0x19,0x1e; then
	fail "kernel: i2c-stub with chip_addr=0x19,0x1e did not give a /dev/i2c-N"
	ls -l /sys/class/i2c-adapter/ /dev/i2c-* 2>&1 | sed 's/^/QEMU-TEST LOG: /'
	echo "QEMU-TEST SUMMARY: $PASSES passed, $FAILS failed"
	exit 1
fi
BUS0=$BUS
pass "kernel: i2c-dev + i2c-stub (chip_addr=0x19,0x1e) on /dev/i2c-$BUS"
acc 0x0f 0x33
got=$(rd 0x19 0x0f)
if [ "$got" = 0x33 ]; then pass "kernel: i2cset/i2cget round trip through i2c-dev"
else fail "kernel: wrote 0x33 at 0x19:0x0f, read back '$got'"; fi

# ===========================================================================================
# LSM303DLHC. Level, field 22.4 uT forward-ish, 14.9 uT left, 50 uT down.
dlhc_ctrl_reset
accel_preload 0 0 500
dlhc_mag_preload 150 100 -300

P=$(timeout 20 "$HEADINGD" probe --bus "/dev/i2c-$BUS" --json 2>/tmp/probe.err)
rc=$?
san_check /tmp/probe.err "dlhc probe"
info "dlhc probe: $P"
if [ $rc -ne 0 ]; then
	fail "dlhc probe: exit $rc: $(cat /tmp/probe.err)"
else
	[ "$(jval part "$P")" = lsm303dlhc ] && pass "dlhc probe: detected part lsm303dlhc" ||
		fail "dlhc probe: part '$(jval part "$P")', want lsm303dlhc"
	ar=$(jval raw "$(jafter accel "$P")")
	mr=$(jval raw "$(jafter mag "$P")")
	[ "$ar" = "[0,0,500]" ] && [ "$mr" = "[150,100,-300]" ] &&
		pass "dlhc probe: raw counts accel $ar mag $mr as preloaded" ||
		fail "dlhc probe: raw accel $ar (want [0,0,500]) mag $mr (want [150,100,-300])"
fi
# Probe defaults (lsm303_settings_defaults): accel 100 Hz +-2 g, mag 75 Hz +-1.9 G.
# CTRL_REG1_A = ODR 0101 (100 Hz) | Zen Yen Xen = 0x57; CTRL_REG4_A = BDU | FS 00 | HR = 0x88;
# CRA_REG_M = TEMP_EN | DO 110 (75 Hz) = 0x98; CRB_REG_M = GN 010 (1.9 G) = 0x40;
# MR_REG_M = 00 continuous.
check_regs "dlhc probe defaults" "0x19 0x20 0x57 CTRL_REG1_A" "0x19 0x23 0x88 CTRL_REG4_A" \
	"0x1e 0x00 0x98 CRA_REG_M" "0x1e 0x01 0x40 CRB_REG_M" "0x1e 0x02 0x00 MR_REG_M"

# The daemon's settings below, given to probe: SI values. Accel +-4 g: 2 mg/count (DLHC
# Table 3); mag +-2.5 G: 670 LSB/G X/Y, 600 LSB/G Z (DLHC Table 75); 1 G = 100 uT.
SA=$(awk 'BEGIN { print 2e-3 * 9.80665 }')
SXY=$(awk 'BEGIN { print 100 / 670 }')
SZ=$(awk 'BEGIN { print 100 / 600 }')
dlhc_ctrl_reset
P=$(timeout 20 "$HEADINGD" probe --bus "/dev/i2c-$BUS" --json --accel-odr 200 --accel-range 4 \
	--mag-odr 30 --mag-range 2.5 2>/tmp/probe.err)
rc=$?
san_check /tmp/probe.err "dlhc probe (4 g, 2.5 G)"
if [ $rc -ne 0 ]; then
	fail "dlhc probe (4 g, 2.5 G): exit $rc: $(cat /tmp/probe.err)"
else
	a=$(jval mps2 "$(jafter accel "$P")")
	m=$(jval ut "$(jafter mag "$P")")
	set -- $(echo "$a $m" | tr -d '[]' | tr ',' ' ')
	if [ $# -eq 6 ] && near "$3" "$(awk -v s="$SA" 'BEGIN { print 500 * s }')" 0.001 && near "$1" 0 1e-9 &&
		near "$4" "$(awk -v s="$SXY" 'BEGIN { print 150 * s }')" 0.001 &&
		near "$5" "$(awk -v s="$SXY" 'BEGIN { print 100 * s }')" 0.001 &&
		near "$6" "$(awk -v s="$SZ" 'BEGIN { print -300 * s }')" 0.001; then
		pass "dlhc probe (4 g, 2.5 G): SI values accel $a m/s^2, mag $m uT match the datasheet scales"
	else
		fail "dlhc probe (4 g, 2.5 G): accel $a m/s^2 mag $m uT; want z $(awk -v s="$SA" 'BEGIN { print 500 * s }'), mag 22.39,14.93,-50"
	fi
fi

# ---- the daemon on the DLHC ----
dlhc_ctrl_reset
write_config /tmp/dlhc.conf <<EOF
part = auto
rate_hz = 50
accel_odr_hz = 200
accel_range_g = 4
mag_odr_hz = 30
mag_range_gauss = 2.5
EOF
daemon_start /tmp/dlhc.conf
if wait_status sensor_state ok 20; then
	pass "dlhc run: daemon up, sensor_state ok (part $(jval part "$ST"))"
	[ "$(jval part "$ST")" = LSM303DLHC ] || fail "dlhc run: status part '$(jval part "$ST")', want LSM303DLHC"
	# CTRL_REG1_A = ODR 0110 (200 Hz) | XYZ = 0x67; CTRL_REG4_A = BDU | FS 01 (4 g) | HR = 0x98;
	# CRA_REG_M = TEMP_EN | DO 101 (30 Hz) = 0x94; CRB_REG_M = GN 011 (2.5 G) = 0x60.
	check_regs "dlhc run" "0x19 0x20 0x67 CTRL_REG1_A" "0x19 0x23 0x98 CTRL_REG4_A" \
		"0x1e 0x00 0x94 CRA_REG_M" "0x1e 0x01 0x60 CRB_REG_M" "0x1e 0x02 0x00 MR_REG_M"

	set -- $(expect 0 0 500 "$SA" 150 100 -300 "$SXY" "$SZ")
	if wait_heading "$1" "$2" 5; then
		pass "dlhc run: heading $(jval heading_mag "$HJ") deg, want $1 (level, preloaded field) +-$TOL_DEG"
		check_stream "dlhc run" "$1" "$2"
	else
		fail "dlhc run: heading message $HJ; want valid heading_mag $1 pitch $2 (+-$TOL_DEG)"
	fi

	# Nose up 20 degrees (|a| = 1 g) and a new field: the heading must follow.
	accel_preload 171 0 470
	dlhc_mag_preload -120 -160 -250
	set -- $(expect 171 0 470 "$SA" -120 -160 -250 "$SXY" "$SZ")
	if wait_heading "$1" "$2" 5; then
		pass "dlhc run: follows changed registers: heading $(jval heading_mag "$HJ") (want $1), pitch $(jval pitch "$HJ") (want $2) after ${WAITED} s"
	else
		fail "dlhc run: after changing the registers: $HJ; want heading_mag $1 pitch $2 (+-$TOL_DEG)"
	fi
	HEAD2=$1 PITCH2=$2

	# Stuck part: data-ready never set again (STATUS_REG_A, SR_REG_M = 0). The last reading
	# must not be passed on as current: headings go invalid, and come back with the data.
	acc 0x27 0x00
	mag 0x09 0x00
	if wait_invalid 4; then
		pass "dlhc stale: no new data: heading flagged invalid (reject $(jval reject "$HJ"), age $(jval age "$HJ") s)"
	else
		fail "dlhc stale: 4 s without data-ready, heading still $HJ"
	fi
	acc 0x27 0x0f
	mag 0x09 0x01
	if wait_heading "$HEAD2" "$PITCH2" 4; then
		pass "dlhc stale: data-ready again: valid heading after ${WAITED} s"
	else
		fail "dlhc stale: data-ready again, but heading $HJ"
	fi

	# Brown-out: the part forgets its configuration (power-on values) while the bus works.
	acc 0x20 0x07
	mag 0x02 0x03
	t0=$(now_s)
	while [ "$(rd 0x19 0x20)" != 0x67 ] || [ "$(rd 0x1e 0x02)" != 0x00 ]; do
		near "$(elapsed "$t0")" 0 5 || break
		sleep 0.2
	done
	if [ "$(rd 0x19 0x20)" = 0x67 ] && [ "$(rd 0x1e 0x02)" = 0x00 ]; then
		pass "dlhc run: lost configuration (brown-out) rewritten by the verify after $(elapsed "$t0") s"
	else
		fail "dlhc run: CTRL_REG1_A $(rd 0x19 0x20), MR_REG_M $(rd 0x1e 0x02) 5 s after a simulated brown-out; want 0x67, 0x00"
	fi
	# The log must say which register changed, what it read and what was expected.
	if grep -q 'CTRL_REG1_A.*0x07.*0x67' /tmp/daemon.log; then
		pass "dlhc run: brown-out logged naming the register: $(grep -m1 'CTRL_REG1_A.*0x07.*0x67' /tmp/daemon.log)"
	else
		fail "dlhc run: brown-out log line does not name CTRL_REG1_A, 0x07 read, 0x67 expected: $(grep -m1 -i 'configuration' /tmp/daemon.log)"
	fi

	# The accelerometer stops being an LSM303 (WHO_AM_I 0x00: a stuck bus) and loses its
	# configuration: the re-initialisation fails, the daemon retries with the bus closed.
	acc 0x0f 0x00
	acc 0x20 0x07
	if wait_status sensor_state retrying 5; then
		pass "dlhc fault: wrong WHO_AM_I: sensor_state retrying; last_error: $(jval last_error "$ST")"
		jval last_error "$ST" | grep -q "0x19" ||
			fail "dlhc fault: last_error does not name the accelerometer address 0x19"
	else
		fail "dlhc fault: after WHO_AM_I_A = 0x00, status still $ST"
	fi
	HJ=$(heading_json 1)
	[ "$(jval valid "$HJ")" = false ] && pass "dlhc fault: headings published while down are flagged invalid (reject $(jval reject "$HJ"))" ||
		fail "dlhc fault: heading while the sensor is down: $HJ"

	# The adapter goes away altogether.
	if stub_unload; then
		pass "dlhc fault: i2c-stub removed while the daemon runs"
		sleep 2.5
		ST=$(status_json)
		if [ "$(jval sensor_state "$ST")" = retrying ] && jval last_error "$ST" | grep -q "/dev/i2c-$BUS"; then
			pass "dlhc fault: adapter gone: last_error: $(jval last_error "$ST")"
		else
			fail "dlhc fault: adapter gone: status $ST"
		fi
	else
		fail "dlhc fault: rmmod i2c-stub kept failing for 10 s (the daemon keeps /dev/i2c-$BUS open while retrying?)"
	fi

	# Wrong address: only the magnetometer answers.
	if ! lsmod | grep -q '^i2c_stub' && stub_load 0x1e; then
		[ "$BUS" = "$BUS0" ] || fail "dlhc fault: the stub came back as /dev/i2c-$BUS, not /dev/i2c-$BUS0"
		dlhc_mag_preload -120 -160 -250
		sleep 2.5
		ST=$(status_json)
		if [ "$(jval sensor_state "$ST")" = retrying ] && jval last_error "$ST" | grep -q "0x19"; then
			pass "dlhc fault: nothing at 0x19: last_error: $(jval last_error "$ST")"
		else
			fail "dlhc fault: nothing at 0x19: status $ST"
		fi
		stub_unload || fail "dlhc fault: rmmod i2c-stub (0x1e only) kept failing"
	else
		fail "dlhc fault: could not load i2c-stub with chip_addr=0x1e"
	fi

	# The device answers again: recovery within one retry period (2 s at most).
	if ! lsmod | grep -q '^i2c_stub' && stub_load 0x19,0x1e; then
		dlhc_ctrl_reset
		accel_preload 171 0 470
		dlhc_mag_preload -120 -160 -250
		t0=$(now_s)
		if wait_heading "$HEAD2" "$PITCH2" 8; then
			took=$(elapsed "$t0")
			if near "$took" 0 3; then pass "dlhc recovery: valid heading $(jval heading_mag "$HJ") again ${took} s after the device answered"
			else fail "dlhc recovery: took ${took} s (want <= 3 s: 2 s retry period + emulation slack)"; fi
		else
			fail "dlhc recovery: no valid heading 8 s after the device answered: $HJ"
		fi
		ST=$(status_json)
		[ "$(jval sensor_state "$ST")" = ok ] && [ "$(jval sensor_recoveries "$ST")" -ge 1 ] 2>/dev/null &&
			pass "dlhc recovery: status ok, sensor_recoveries $(jval sensor_recoveries "$ST"), sensor_errors $(jval sensor_errors "$ST")" ||
			fail "dlhc recovery: status $ST"
		check_regs "dlhc recovery" "0x19 0x20 0x67 CTRL_REG1_A" "0x19 0x23 0x98 CTRL_REG4_A" \
			"0x1e 0x00 0x94 CRA_REG_M" "0x1e 0x01 0x60 CRB_REG_M" "0x1e 0x02 0x00 MR_REG_M"
	else
		fail "dlhc recovery: could not reload i2c-stub with chip_addr=0x19,0x1e"
	fi
else
	fail "dlhc run: sensor_state not ok within 20 s: status '$ST'"
fi
daemon_stop "dlhc run"

# ===========================================================================================
# LSM303AGR: a fresh stub (all registers 0).
lsmod | grep -q '^i2c_stub' && { stub_unload || fail "agr: rmmod i2c-stub"; }
if stub_load 0x19,0x1e; then
	agr_ctrl_reset
	accel_preload 0 0 1020
	agr_mag_preload -100 173 -300
	P=$(timeout 20 "$HEADINGD" probe --bus "/dev/i2c-$BUS" --json 2>/tmp/probe.err)
	rc=$?
	san_check /tmp/probe.err "agr probe"
	info "agr probe: $P"
	if [ $rc -ne 0 ]; then
		fail "agr probe: exit $rc: $(cat /tmp/probe.err)"
	else
		[ "$(jval part "$P")" = lsm303agr ] && pass "agr probe: detected part lsm303agr" ||
			fail "agr probe: part '$(jval part "$P")', want lsm303agr"
		ar=$(jval raw "$(jafter accel "$P")")
		mr=$(jval raw "$(jafter mag "$P")")
		[ "$ar" = "[0,0,1020]" ] && [ "$mr" = "[-100,173,-300]" ] &&
			pass "agr probe: raw counts accel $ar mag $mr as preloaded" ||
			fail "agr probe: raw accel $ar (want [0,0,1020]) mag $mr (want [-100,173,-300])"
	fi
	# Defaults: TEMP_CFG_REG_A = TEMP_EN 11 = 0xC0; CTRL_REG4_A = 0x88; CTRL_REG1_A = 0x57;
	# CFG_REG_C_M = BDU = 0x10; CFG_REG_B_M = LPF = 0x01; CFG_REG_A_M = COMP_TEMP_EN |
	# ODR 11 (100 Hz: the lowest at or above 75) | MD 00 = 0x8C.
	check_regs "agr probe defaults" "0x19 0x1f 0xc0 TEMP_CFG_REG_A" "0x19 0x23 0x88 CTRL_REG4_A" \
		"0x19 0x20 0x57 CTRL_REG1_A" "0x1e 0x62 0x10 CFG_REG_C_M" "0x1e 0x61 0x01 CFG_REG_B_M" \
		"0x1e 0x60 0x8c CFG_REG_A_M"

	# A configured part that is not the one on the board: refused, naming both.
	if timeout 20 "$HEADINGD" probe --bus "/dev/i2c-$BUS" --part lsm303dlhc >/dev/null 2>/tmp/probe.err; then
		fail "agr probe --part lsm303dlhc: accepted on an LSM303AGR"
	elif grep -qi lsm303agr /tmp/probe.err && grep -qi lsm303dlhc /tmp/probe.err; then
		pass "agr probe --part lsm303dlhc: refused: $(head -c 300 /tmp/probe.err | tr '\n' ' ')"
	else
		fail "agr probe --part lsm303dlhc: message does not name both parts: $(cat /tmp/probe.err)"
	fi

	agr_ctrl_reset
	write_config /tmp/agr.conf <<EOF
part = lsm303agr
rate_hz = 50
accel_odr_hz = 50
mag_odr_hz = 0
mag_offset_cancellation = true
EOF
	daemon_start /tmp/agr.conf
	# AGR Table 3: accel 0.98 mg/count at +-2 g (high resolution); mag 0.15 uT/count.
	SA=$(awk 'BEGIN { print 0.98e-3 * 9.80665 }')
	if wait_status sensor_state ok 20; then
		pass "agr run: daemon up, sensor_state ok (part $(jval part "$ST"))"
		# CTRL_REG1_A = ODR 0100 (50 Hz) | XYZ = 0x47; CFG_REG_B_M = OFF_CANC | LPF = 0x03;
		# CFG_REG_A_M = COMP_TEMP_EN | ODR 10 (50 Hz: mag_odr 0 follows rate_hz) = 0x88.
		check_regs "agr run" "0x19 0x1f 0xc0 TEMP_CFG_REG_A" "0x19 0x23 0x88 CTRL_REG4_A" \
			"0x19 0x20 0x47 CTRL_REG1_A" "0x1e 0x62 0x10 CFG_REG_C_M" \
			"0x1e 0x61 0x03 CFG_REG_B_M" "0x1e 0x60 0x88 CFG_REG_A_M"
		set -- $(expect 0 0 1020 "$SA" -100 173 -300 0.15 0.15)
		if wait_heading "$1" "$2" 5; then
			pass "agr run: heading $(jval heading_mag "$HJ") deg, want $1 +-$TOL_DEG"
			check_stream "agr run" "$1" "$2"
		else
			fail "agr run: heading message $HJ; want valid heading_mag $1 pitch $2 (+-$TOL_DEG)"
		fi
		# Roll right side down 30 degrees and a new field.
		accel_preload 0 510 883
		agr_mag_preload 120 60 -280
		set -- $(expect 0 510 883 "$SA" 120 60 -280 0.15 0.15)
		if wait_heading "$1" "$2" 5; then
			pass "agr run: follows changed registers: heading $(jval heading_mag "$HJ") (want $1) after ${WAITED} s"
		else
			fail "agr run: after changing the registers: $HJ; want heading_mag $1 pitch $2 (+-$TOL_DEG)"
		fi
		HJ=$(heading_json 1)
		r=$(jval roll "$HJ")
		want_roll=$(mathawk 'BEGIN { print atan2(510, 883) * 180 / atan2(0, -1) }')
		near "$r" "$want_roll" "$TOL_DEG" && pass "agr run: roll $r (want $want_roll)" ||
			fail "agr run: roll '$r', want $want_roll"

		# Saturation: magnetometer X at the top of its 16-bit range is a clipped reading,
		# not a field; the heading is flagged, then valid again once X is back in range.
		mag16 0x68 32767 le
		if wait_invalid 4; then
			jval reject "$HJ" | grep -q saturated &&
				pass "agr saturation: mag X at +32767: heading invalid, reject $(jval reject "$HJ")" ||
				fail "agr saturation: heading invalid but reject $(jval reject "$HJ") does not say saturated"
		else
			fail "agr saturation: mag X at +32767, heading still $HJ"
		fi
		# Back in range: trusted again only after [gates] holdoff_s (0.5 s by default) of
		# clean samples. Timed from the message stream itself (each HEADING's "t" is the
		# sample's CLOCK_MONOTONIC time, /proc/uptime's clock here), not from polling.
		set -- $(expect 0 510 883 "$SA" 120 60 -280 0.15 0.15)
		timeout 10 "$HEADINGD" watch --socket "$SOCK" --count 100 --json >/tmp/watch.log 2>&1 &
		wpid=$!
		sleep 0.3
		ts=$(now_s)
		mag16 0x68 120 le
		wait "$wpid"
		first=$(grep '"class":"HEADING"' /tmp/watch.log | while read -r line; do
			t=$(jval t "$line")
			near "$t" 0 "$ts" && continue # before the write
			[ "$(jval valid "$line")" = true ] && near_deg "$(jval heading_mag "$line")" "$1" "$TOL_DEG" &&
				{ echo "$t"; break; }
		done)
		if [ -n "$first" ]; then
			took=$(awk -v a="$ts" -v b="$first" 'BEGIN { printf "%.3f", b - a }')
			pass "agr saturation: back in range: valid heading again ${took} s after the write"
			if near "$took" 0 0.48; then
				fail "agr saturation: trusted again ${took} s after the write, before the 0.5 s hold-off"
			else
				pass "agr saturation: hold-off respected (${took} s >= 0.5 s)"
			fi
		else
			fail "agr saturation: no valid heading ($1) within 2 s after the write: $(tail -n1 /tmp/watch.log)"
		fi
	else
		fail "agr run: sensor_state not ok within 20 s: status '$ST'"
	fi
	daemon_stop "agr run"
else
	fail "agr: could not load i2c-stub again"
fi

# ===========================================================================================
# GPIO: disruptor and data-ready lines through libgpiod against a real gpiolib chip
# (tests/vm/gpio-test.sh; same shell, so the helpers above and the counters are shared).
. /gpio-test.sh

echo "QEMU-TEST SUMMARY: $PASSES passed, $FAILS failed"
[ $FAILS -eq 0 ]
