# gpio-test.sh: sourced by vm-test.sh (same shell, same helpers: pass/fail, jval, write_config,
# daemon_start/daemon_stop, stub_load, ...) after the I2C checks. headingd's GPIO code
# (src/sensor/gpio_line_set.c and its backends through libgpiod) against the real gpiolib character device of Debian's
# kernel, with the test-only chip headingd_gpio_mock.ko (tests/vm/gpio-mock/: Debian's
# kernel ships no gpio-mockup or gpio-sim) whose input levels are set from debugfs:
#   echo 1 >/sys/kernel/debug/headingd-gpio-mock/<offset>
# Edges are raised synchronously by that write, so a time taken right before the write is
# the edge's time (to within the shell's own write).
#
# Checks: disruptor line by chip:offset (reject "disruptor" within 0.2 s of the edge; valid
# again after the 0.5 s hold-off; gate counter equals the rejected messages seen); by line
# name with :active-low through a SIGHUP reload (a line low at start counts as active);
# data-ready line (headings on rising edges only, on top of the 5 Hz housekeeping poll;
# about 5 Hz with no edges); a data-ready line that does not exist (error logged, timer
# polling at rate_hz).

GPIO_MOCK=/lib/modules/gpio/headingd_gpio_mock.ko
GPIO_DBG=/sys/kernel/debug/headingd-gpio-mock
# Default hold-off ([gates] holdoff_s): a disruptor going inactive is trusted again after it.
HOLDOFF_S=0.5

gpio_set() { echo "$2" >"$GPIO_DBG/$1"; }

# The gpiochipN of the mock: /sys/class/gpio/gpiochipBASE/label names it, its "device" link
# is the gpio device itself (the chip has no parent).
mock_chip_name() {
	for c in /sys/class/gpio/gpiochip*; do
		[ "$(cat "$c/label" 2>/dev/null)" = headingd-gpio-mock ] || continue
		basename "$(readlink -f "$c/device")"
		return 0
	done
	return 1
}

# rate_over N: headings per second over N consecutive HEADING messages (their "t" span).
rate_over() {
	timeout 15 "$HEADINGD" watch --socket "$SOCK" --count "$1" --json 2>/dev/null |
		grep '"class":"HEADING"' >/tmp/rate.log
	first=$(head -n1 /tmp/rate.log)
	last=$(tail -n1 /tmp/rate.log)
	n=$(wc -l </tmp/rate.log)
	awk -v a="$(jval t "$first")" -v b="$(jval t "$last")" -v n="$n" \
		'BEGIN { if (n < 2 || b <= a) print 0; else printf "%.2f", (n - 1) / (b - a) }'
}

# The HEADING messages of /tmp/gpio-watch.log as "t valid reject" lines (reject as
# name+name, "-" when empty) in /tmp/gpio-watch.tab: one awk pass, since a process per
# message and field costs seconds under emulation.
watch_table() {
	awk '/"class":"HEADING"/ {
		t = ""; v = ""; r = "-"
		if (match($0, /"t":[-+0-9.eE]+/)) t = substr($0, RSTART + 4, RLENGTH - 4)
		if (match($0, /"valid":(true|false)/)) v = substr($0, RSTART + 8, RLENGTH - 8)
		if (match($0, /"reject":\[[^]]*\]/)) {
			r = substr($0, RSTART + 10, RLENGTH - 11); gsub(/"/, "", r); gsub(/,/, "+", r)
			if (r == "") r = "-"
		}
		print t, v, r }' /tmp/gpio-watch.log >/tmp/gpio-watch.tab
}

# Messages with "t" in [A, B) (and, given, reject matching the regex R): count_between A B [R]
count_between() {
	awk -v a="$1" -v b="$2" -v re="${3:-.}" '$1 >= a && $1 < b && $3 ~ re { n++ } END { print n + 0 }' \
		/tmp/gpio-watch.tab
}

# First message at or after time A for which the awk condition on valid ($2) and reject
# ($3) holds: prints "t valid reject".
first_after() { # A AWK_CONDITION
	awk -v a="$1" "\$1 >= a && ($2) { print; exit }" /tmp/gpio-watch.tab
}

# Drive a watch in the background into /tmp/gpio-watch.log for up to S seconds.
watch_start() {
	timeout "$1" "$HEADINGD" watch --socket "$SOCK" --json >/tmp/gpio-watch.log 2>&1 &
	WATCH_PID=$!
	# Until the client streams (an ASan binary under TCG takes a while to start): checks that
	# count every flagged heading need it subscribed before the first edge.
	for _ in $(seq 100); do
		grep -q HEADING /tmp/gpio-watch.log 2>/dev/null && return 0
		sleep 0.05
	done
}
watch_stop() {
	kill "$WATCH_PID" 2>/dev/null
	wait "$WATCH_PID" 2>/dev/null
	watch_table
}

gpio_tests() {
	if [ ! -f "$GPIO_MOCK" ]; then
		notrun "gpio: no $GPIO_MOCK in the initramfs: $(cat /lib/modules/gpio/why 2>/dev/null || echo 'not built')"
		return 0
	fi
	mount -t debugfs none /sys/kernel/debug 2>/dev/null
	if ! insmod "$GPIO_MOCK" lines=8; then
		fail "gpio: insmod headingd_gpio_mock.ko failed"
		return 0
	fi
	CHIP=$(mock_chip_name)
	if [ -z "$CHIP" ] || [ ! -c "/dev/$CHIP" ] || [ ! -w "$GPIO_DBG/3" ]; then
		fail "gpio: mock chip loaded but no /dev/gpiochipN or $GPIO_DBG/3 (chip '$CHIP')"
		ls -l /dev/gpiochip* /sys/class/gpio "$GPIO_DBG" 2>&1 | sed 's/^/QEMU-TEST LOG: /'
		return 0
	fi
	pass "gpio: headingd_gpio_mock (8 lines) is /dev/$CHIP, $(cat /sys/class/gpio/gpiochip*/ngpio | head -n1) lines"

	# A fresh stub with the DLHC at rest (level, same field as above).
	lsmod | grep -q '^i2c_stub' && { stub_unload || fail "gpio: rmmod i2c-stub"; }
	if ! stub_load 0x19,0x1e; then
		fail "gpio: could not load i2c-stub"
		return 0
	fi
	dlhc_ctrl_reset
	accel_preload 0 0 500
	dlhc_mag_preload 150 100 -300
	SA=$(awk 'BEGIN { print 2e-3 * 9.80665 }')
	SXY=$(awk 'BEGIN { print 100 / 670 }')
	SZ=$(awk 'BEGIN { print 100 / 600 }')
	set -- $(expect 0 0 500 "$SA" 150 100 -300 "$SXY" "$SZ")
	GH=$1 GP=$2

	t_gpio=$(now_s)
	gpio_disruptor_tests
	gpio_drdy_tests
	gpio_drdy_missing_test
	info "gpio checks took $(elapsed "$t_gpio") s"
}

# gpio_config FILE [SENSOR_LINE]: the DLHC at 50 Hz, SENSOR_LINE added to [sensor], and the
# lines on stdin appended at the end (they may open new sections, e.g. [disruptors]).
gpio_config() {
	write_config "$1" <<EOF
part = lsm303dlhc
rate_hz = 50
accel_odr_hz = 200
accel_range_g = 4
mag_odr_hz = 30
mag_range_gauss = 2.5
${2:-}
EOF
	cat >>"$1"
}

# ---- disruptors ------------------------------------------------------------------------
gpio_disruptor_tests() {
	gpio_set 3 0
	gpio_set 4 0
	gpio_config /tmp/gpio-dis.conf <<EOF
[disruptors]
motor = $CHIP:3
EOF
	daemon_start /tmp/gpio-dis.conf
	if ! wait_status sensor_state ok 20 || ! wait_heading "$GH" "$GP" 5; then
		fail "gpio disruptor: daemon not up with a valid heading: status $ST, heading $HJ"
		daemon_stop "gpio disruptor"
		return 0
	fi
	if grep -qi 'disruptor lines:' /tmp/daemon.log; then
		fail "gpio disruptor: $CHIP:3 not opened: $(grep -m1 -i 'disruptor lines:' /tmp/daemon.log)"
	fi
	ST=$(status_json)
	before=$(jval disruptor "$(jafter rejected "$ST")")
	pass "gpio disruptor: daemon up with [disruptors] motor = $CHIP:3 (line low), valid heading $(jval heading_mag "$HJ")"

	watch_start 12
	t_on=$(now_s)
	gpio_set 3 1
	sleep 1
	t_off=$(now_s)
	gpio_set 3 0
	sleep 2
	watch_stop
	ST=$(status_json)
	after=$(jval disruptor "$(jafter rejected "$ST")")

	# Valid and unflagged right before the edge.
	pre_bad=$(awk -v a="$t_on" '$1 < a && $2 != "true" { print $1; exit }' /tmp/gpio-watch.tab)
	[ -z "$pre_bad" ] && pass "gpio disruptor: headings valid while the line is low" ||
		fail "gpio disruptor: invalid heading at t=$pre_bad before the line went high"

	r=$(first_after "$t_on" '$3 ~ /disruptor/ && $2 == "false"')
	if [ -n "$r" ]; then
		lat=$(awk -v a="$t_on" -v b="${r%% *}" 'BEGIN { printf "%.3f", b - a }')
		if near "$lat" 0 0.2; then
			pass "gpio disruptor: line high: heading invalid, reject '$(echo "$r" | cut -d' ' -f3)', ${lat} s after the edge (<= 0.2 s)"
		else
			fail "gpio disruptor: first disruptor reject ${lat} s after the edge (want <= 0.2 s)"
		fi
	else
		fail "gpio disruptor: line high for 1 s, no heading flagged 'disruptor': $(grep HEADING /tmp/gpio-watch.log | tail -n1)"
	fi
	# Every heading from 0.2 s after the edge until the line goes low carries the flag.
	t_chk=$(awk -v a="$t_on" 'BEGIN { print a + 0.2 }')
	n_on=$(count_between "$t_chk" "$t_off")
	n_on_flag=$(count_between "$t_chk" "$t_off" disruptor)
	if [ "$n_on" -gt 10 ] && [ "$n_on" -eq "$n_on_flag" ]; then
		pass "gpio disruptor: all $n_on headings while the line is high are flagged"
	else
		fail "gpio disruptor: $n_on_flag of $n_on headings while high flagged 'disruptor' (want all, > 10)"
	fi

	r=$(first_after "$t_off" '$2 == "true"')
	if [ -n "$r" ]; then
		took=$(awk -v a="$t_off" -v b="${r%% *}" 'BEGIN { printf "%.3f", b - a }')
		if near "$took" 0.95 0.55; then
			pass "gpio disruptor: line low: valid again ${took} s after the edge (hold-off ${HOLDOFF_S} s; want 0.4..1.5 s)"
		else
			fail "gpio disruptor: valid again ${took} s after the line went low (want 0.4..1.5 s: hold-off ${HOLDOFF_S} s)"
		fi
	else
		fail "gpio disruptor: no valid heading within 2 s after the line went low"
	fi

	# The status gate counter counts exactly the flagged headings (all of them were seen:
	# the watch ran from before the edge to after the recovery).
	seen=$(count_between 0 1e12 disruptor)
	delta=$((after - before))
	if [ "$delta" -eq "$seen" ] && [ "$seen" -gt 0 ]; then
		pass "gpio disruptor: status gates.rejected.disruptor $before -> $after (+$delta = flagged headings seen)"
	else
		fail "gpio disruptor: status gates.rejected.disruptor $before -> $after (+$delta), flagged headings seen $seen"
	fi

	# Reload: by line name, active-low. The line is low, so the disruptor is on at once
	# (the value is read when the line is requested, not only on edges).
	gpio_config /tmp/gpio-dis.conf <<EOF
[disruptors]
motor = hdg-mock-4:active-low
EOF
	kill -HUP "$DAEMON_PID"
	t0=$(now_s)
	ok=
	while near "$(elapsed "$t0")" 0 5; do
		HJ=$(heading_json 1)
		jval reject "$HJ" | grep -q disruptor && { ok=1; break; }
		sleep 0.1
	done
	if [ -n "$ok" ]; then
		pass "gpio disruptor: SIGHUP to hdg-mock-4:active-low (by name), line low = active: heading flagged $(jval reject "$HJ") after $(elapsed "$t0") s"
	else
		fail "gpio disruptor: after reloading with hdg-mock-4:active-low (line low), heading $HJ; log: $(grep -i 'disruptor\|reload' /tmp/daemon.log | tail -n2 | tr '\n' ' ')"
	fi
	watch_start 8
	t_off=$(now_s)
	gpio_set 4 1
	sleep 1.8
	t_on=$(now_s)
	gpio_set 4 0
	sleep 0.6
	watch_stop
	r=$(first_after "$t_off" '$2 == "true"')
	if [ -n "$r" ]; then
		took=$(awk -v a="$t_off" -v b="${r%% *}" 'BEGIN { printf "%.3f", b - a }')
		near "$took" 0.95 0.55 &&
			pass "gpio disruptor: active-low line driven high: valid again ${took} s later (0.4..1.5 s)" ||
			fail "gpio disruptor: active-low line driven high: valid again after ${took} s (want 0.4..1.5 s)"
	else
		fail "gpio disruptor: active-low line driven high (inactive) for 1.8 s: never valid"
	fi
	r=$(first_after "$t_on" '$3 ~ /disruptor/')
	if [ -n "$r" ]; then
		lat=$(awk -v a="$t_on" -v b="${r%% *}" 'BEGIN { printf "%.3f", b - a }')
		near "$lat" 0 0.2 && pass "gpio disruptor: active-low line driven low again: flagged ${lat} s after the edge" ||
			fail "gpio disruptor: active-low line driven low: flagged only ${lat} s after the edge (want <= 0.2 s)"
	else
		fail "gpio disruptor: active-low line driven low again: no heading flagged 'disruptor'"
	fi
	# The old line is released on reload: offset 3 no longer matters.
	gpio_set 4 1
	sleep 1
	gpio_set 3 1
	sleep 0.5
	HJ=$(heading_json 1)
	gpio_set 3 0
	[ "$(jval valid "$HJ")" = true ] && pass "gpio disruptor: after the reload the old line ($CHIP:3) no longer gates" ||
		fail "gpio disruptor: after the reload, $CHIP:3 high still gives $HJ"
	daemon_stop "gpio disruptor"
	gpio_set 4 0
}

# ---- data-ready --------------------------------------------------------------------------
gpio_drdy_tests() {
	gpio_set 5 0
	gpio_config /tmp/gpio-drdy.conf "drdy_line = $CHIP:5" </dev/null
	daemon_start /tmp/gpio-drdy.conf
	if ! wait_status sensor_state ok 20; then
		fail "gpio drdy: sensor_state not ok: $ST"
		daemon_stop "gpio drdy"
		return 0
	fi
	if grep -q "reading the sensor on rising edges of $CHIP:5" /tmp/daemon.log; then
		pass "gpio drdy: log: $(grep -m1 'reading the sensor on rising edges' /tmp/daemon.log | sed 's/^.*reading/reading/')"
	else
		fail "gpio drdy: no 'reading the sensor on rising edges of $CHIP:5' in the log: $(grep -i 'data-ready' /tmp/daemon.log | head -n1)"
	fi
	if wait_heading "$GH" "$GP" 5; then
		pass "gpio drdy: valid heading $(jval heading_mag "$HJ") (want $GH)"
	else
		fail "gpio drdy: no valid heading: $HJ"
	fi

	# No edges: only the 5 Hz housekeeping poll reads the sensor.
	r0=$(rate_over 11)
	if near "$r0" 5 1; then
		pass "gpio drdy: no edges: $r0 headings/s (housekeeping poll, want 5 +- 1)"
	else
		fail "gpio drdy: no edges: $r0 headings/s (want 5 +- 1: rate_hz 50 must not apply with a data-ready line)"
	fi

	# N rising edges at ~50 Hz (a 12 ms usleep plus the loop's own ~8 ms under TCG; the
	# rate is measured, not assumed): one heading per rising edge (falling edges are not
	# asked for: reading both would give ~2N) plus the housekeeping polls meanwhile.
	N=100
	watch_start 20
	t_a=$(now_s)
	i=0
	while [ $i -lt $N ]; do
		gpio_set 5 1
		gpio_set 5 0
		usleep 12000
		i=$((i + 1))
	done
	t_b=$(now_s)
	sleep 0.5
	watch_stop
	span=$(awk -v a="$t_a" -v b="$t_b" 'BEGIN { printf "%.2f", b - a }')
	got=$(count_between "$t_a" "$t_b")
	want=$(awk -v n="$N" -v s="$span" 'BEGIN { printf "%.0f", n + 5 * s }')
	rate=$(awk -v n="$got" -v s="$span" 'BEGIN { printf "%.1f", n / s }')
	edge_rate=$(awk -v n="$N" -v s="$span" 'BEGIN { printf "%.1f", n / s }')
	if near "$got" "$want" "$(awk -v w="$want" 'BEGIN { print 0.2 * w }')"; then
		pass "gpio drdy: $N rising edges in ${span} s ($edge_rate Hz): $got headings ($rate/s), want $want = edges + 5 Hz polls (+-20 %)"
	else
		fail "gpio drdy: $N rising edges in ${span} s ($edge_rate Hz): $got headings ($rate/s), want $want +-20 %"
	fi
	valid_n=$(grep '"class":"HEADING"' /tmp/gpio-watch.log | grep -c '"valid":true')
	all_n=$(grep -c '"class":"HEADING"' /tmp/gpio-watch.log)
	[ "$valid_n" -eq "$all_n" ] && pass "gpio drdy: all $all_n headings during the edges valid" ||
		fail "gpio drdy: $valid_n of $all_n headings during the edges valid: $(grep '"valid":false' /tmp/gpio-watch.log | head -n1)"

	# Back to no edges: back to the housekeeping rate.
	r1=$(rate_over 11)
	near "$r1" 5 1 && pass "gpio drdy: edges stopped: $r1 headings/s again" ||
		fail "gpio drdy: edges stopped: $r1 headings/s (want 5 +- 1)"

	# Opening a line that is already high. (On a real LSM303 the daemon's read right after
	# arming is what lets the line fall and rise again; the mock's level does not follow
	# sensor reads, so that part is not observable here: this checks only that a high line
	# at request time is accepted and headings flow.)
	daemon_stop "gpio drdy"
	gpio_set 5 1
	daemon_start /tmp/gpio-drdy.conf
	if wait_status sensor_state ok 20 && wait_heading "$GH" "$GP" 5; then
		pass "gpio drdy: opened with the line already high: valid heading after ${WAITED} s"
	else
		fail "gpio drdy: started with the line already high: $HJ"
	fi
	gpio_set 5 0
	daemon_stop "gpio drdy (line high at start)"
}

gpio_drdy_missing_test() {
	gpio_config /tmp/gpio-nodrdy.conf "drdy_line = gpiochip9:1" </dev/null
	daemon_start /tmp/gpio-nodrdy.conf
	if ! wait_status sensor_state ok 20; then
		fail "gpio drdy missing: sensor_state not ok: $ST"
		daemon_stop "gpio drdy missing"
		return 0
	fi
	sleep 0.5
	line=$(grep -m1 'gpiochip9' /tmp/daemon.log)
	if echo "$line" | grep -q 'polling on the timer at 50 Hz'; then
		pass "gpio drdy missing: gpiochip9:1 logged: $(echo "$line" | sed 's/^.*data-ready/data-ready/')"
	else
		fail "gpio drdy missing: no error naming gpiochip9 and the timer fallback in the log: '$line'"
	fi
	jval last_error "$(status_json)" | grep -q gpiochip9 &&
		pass "gpio drdy missing: status last_error names gpiochip9" ||
		fail "gpio drdy missing: status last_error: $(jval last_error "$(status_json)")"
	r=$(rate_over 51)
	if near "$r" 50 10; then
		pass "gpio drdy missing: publishing at $r headings/s (rate_hz 50 +-20 %)"
	else
		fail "gpio drdy missing: $r headings/s (want rate_hz 50 +-20 %)"
	fi
	daemon_stop "gpio drdy missing"
}

gpio_tests
