#!/usr/bin/env bash
# test_hostile_files: issue 13's files side on the running daemon (simulator, memq://).
#  1. An LCM URL that names a file ([lcm] url = file://...?mode=w), garbage, or a file:// on
#     --lcm-url: the daemon refuses to start, names FILE:LINE, and no file is created.
#  2. The same on SIGHUP ([lcm] and [motion] url): the reload is refused with FILE:LINE, no
#     file is created, headings keep coming.
#  3. A damaged calibration at start-up with require = false: every heading is flagged
#     "calibration" and invalid; after a good file and SIGHUP they are valid; a damaged file
#     on the next SIGHUP keeps the good one in force (valid headings), the log says why and
#     status counts it.
#  4. `headingd calibrate --rollback` onto a .bak that is a symlink to a foreign file, or a
#     regular file that is not a calibration: refused, calibration.json unchanged, the
#     foreign content quoted neither in the reply nor in status last_error.
#  5. The config and the calibration replaced by FIFOs, then SIGHUP: the daemon never blocks
#     (status answers within 2 s, headings keep coming) and says what the file is.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

conf="$E2E_WORK/h.conf"
pwned="$E2E_WORK/pwned"
cal="$E2E_WORK/calibration.json"

# A plausible calibration (identity, field 50 uT) with its checksum (calib_file.h: FNV-1a 64
# over the parameters printed with %.17g).
write_calibration() {
	python3 - "$1" <<'PY'
import json, sys
offset, matrix, align, field = [0.0, 0.0, 0.0], [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], None, 50.0
align = matrix
text = "v1|ellipsoid|mag1|acc0|dip0|"
for v in offset + [x for r in matrix for x in r] + [x for r in align for x in r] + [field]:
    text += "%.17g;" % v
h = 14695981039346656037
for b in text.encode():
    h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
doc = {"format": "headingd-calibration", "version": 1, "created": "2026-01-02T03:04:05Z",
       "sensor_part": "lsm303dlhc", "sample_count": 1000, "method": "ellipsoid", "method_reason": "test",
       "mag": {"offset_ut": offset, "matrix": matrix, "alignment": align, "field_reference_ut": field,
               "dip_reference_deg": None},
       "accel": None, "quality": None, "checksum": "fnv1a64:%016x" % h}
json.dump(doc, open(sys.argv[1], "w"), indent=2)
PY
}

# headings WATCH_FILE: "N valid calibration" over the file's HEADING lines.
heading_counts() {
	python3 - "$1" <<'PY'
import json, sys
n = valid = flagged = 0
for line in open(sys.argv[1]):
    m = json.loads(line)
    if m.get("class") != "HEADING":
        continue
    n += 1
    valid += bool(m.get("valid"))
    flagged += "calibration" in m.get("reject", [])
print(n, valid, flagged)
PY
}

watch_headings() {
	timeout 10 "$HEADINGD_BIN" watch --json --count "$2" --socket "$E2E_SOCK" >"$1" || fail "no headings ($1)"
}

echo "== 1. LCM URLs that name files refuse the start"
for url in "file://$pwned?mode=w" "garbage" "udpm://10.1.2.3:7667?ttl=0"; do
	e2e_write_config "$conf" 50 "lcm.url=$url"
	rc=0
	timeout 10 "$HEADINGD_BIN" run --config "$conf" --socket "$E2E_SOCK" --state-dir "$E2E_WORK" --seconds 2 \
		2>"$E2E_WORK/start.log" || rc=$?
	line=$(grep -n '^url = ' "$conf" | cut -d: -f1)
	[ "$rc" != 0 ] || fail "url = $url: the daemon started (exit 0)"
	grep -q "$conf:$line: \[lcm\] url = " "$E2E_WORK/start.log" || fail "url = $url: the refusal does not name $conf:$line"
	[ ! -e "$pwned" ] || fail "url = $url: $pwned was created"
	grep -m1 "url = " "$E2E_WORK/start.log"
done
e2e_write_config "$conf" 50
timeout 10 "$HEADINGD_BIN" run --config "$conf" --socket "$E2E_SOCK" --state-dir "$E2E_WORK" --seconds 2 \
	--lcm-url "file://$pwned?mode=w" 2>"$E2E_WORK/start.log" && fail "--lcm-url file://: the daemon started"
grep -q -- "--lcm-url file://" "$E2E_WORK/start.log" || fail "--lcm-url file://: the refusal does not name it"
[ ! -e "$pwned" ] || fail "--lcm-url file://: $pwned was created"

echo "== 2. ... and the reload"
printf '{"format": "headingd-calibration", "version": 1, "mag": {' >"$cal"   # torn
e2e_write_config "$conf" 50 sim.motion=static sim.heading_deg=120 lcm.url=memq://
e2e_start "$conf" 40
for sect in lcm motion; do
	e2e_write_config "$conf" 50 sim.motion=static sim.heading_deg=120 "$sect.url=file://$pwned?mode=w"
	[ "$sect" = motion ] && printf '[lcm]\nurl = memq://\n' >>"$conf"
	line=$(grep -n '^url = file' "$conf" | cut -d: -f1)
	kill -HUP "$daemon_pid"
	for _ in $(seq 30); do grep -q "$conf:$line: \[$sect\] url" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
	grep -q "reload refused.*$conf:$line: \[$sect\] url = file://" "$E2E_WORK/daemon.log" ||
		fail "[$sect] url = file:// on SIGHUP: no refusal naming $conf:$line"
	[ ! -e "$pwned" ] || fail "[$sect] url = file:// on SIGHUP: $pwned was created"
done
grep "reload refused" "$E2E_WORK/daemon.log" | tail -n 1

echo "== 3. a damaged calibration flags every heading until a good one is applied"
watch_headings "$E2E_WORK/w_damaged.jsonl" 40
read -r n valid flagged <<<"$(heading_counts "$E2E_WORK/w_damaged.jsonl")"
echo "damaged at start: $n headings, $valid valid, $flagged flagged calibration"
[ "$n" -ge 40 ] && [ "$valid" = 0 ] && [ "$flagged" = "$n" ] ||
	fail "damaged calibration at start: $valid of $n valid, $flagged flagged 'calibration' (want 0 and all)"
write_calibration "$cal"
e2e_write_config "$conf" 50 sim.motion=static sim.heading_deg=120 lcm.url=memq://
kill -HUP "$daemon_pid"
for _ in $(seq 30); do [ "$(e2e_status_field calibration.calibrated)" = true ] && break; sleep 0.1; done
sleep 0.6 # the hold-off after the change of calibration
watch_headings "$E2E_WORK/w_good.jsonl" 40
read -r n valid flagged <<<"$(heading_counts "$E2E_WORK/w_good.jsonl")"
echo "good file after SIGHUP: $n headings, $valid valid, $flagged flagged"
[ "$flagged" = 0 ] && [ "$valid" -ge $((n * 9 / 10)) ] || fail "good calibration: $valid of $n valid, $flagged flagged"
refused_before=$(e2e_status_field calibration_files_refused)
printf '{"format": "headingd-calibration", "vers' >"$cal"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do grep -q "keeping the calibration in force" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
grep -q "calibration refused: .*keeping the calibration in force" "$E2E_WORK/daemon.log" ||
	fail "a damaged file on SIGHUP: the log does not say the calibration in force is kept"
refused_after=$(e2e_status_field calibration_files_refused)
[ "$refused_after" -gt "$refused_before" ] || fail "status calibration_files_refused $refused_before -> $refused_after"
watch_headings "$E2E_WORK/w_kept.jsonl" 40
read -r n valid flagged <<<"$(heading_counts "$E2E_WORK/w_kept.jsonl")"
echo "damaged file on SIGHUP: $n headings, $valid valid, $flagged flagged; refused count $refused_before -> $refused_after"
[ "$flagged" = 0 ] && [ "$valid" -ge $((n * 9 / 10)) ] || fail "kept calibration: $valid of $n valid, $flagged flagged"
[ "$(e2e_status_field calibration.calibrated)" = true ] || fail "status says uncalibrated after a damaged file on SIGHUP"

echo "== 4. rollback onto a hostile .bak: refused, nothing swapped, no content quoted"
printf 'root:SECRET-TOKEN:0:0:root:/root:/bin/bash\n' >"$E2E_WORK/foreign"
write_calibration "$cal"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do [ "$(e2e_status_field calibration.calibrated)" = true ] && break; sleep 0.1; done
sum_before=$(sha256sum <"$cal")
for kind in symlink garbage; do
	rm -f "$cal.bak"
	if [ "$kind" = symlink ]; then ln -s "$E2E_WORK/foreign" "$cal.bak"; else cp "$E2E_WORK/foreign" "$cal.bak"; fi
	out=$(timeout 10 "$HEADINGD_BIN" calibrate --rollback --socket "$E2E_SOCK" 2>&1) && fail "rollback onto a $kind .bak succeeded"
	echo "rollback onto a $kind .bak: $out"
	[ "$(sha256sum <"$cal")" = "$sum_before" ] || fail "rollback onto a $kind .bak changed calibration.json"
	case "$out$(e2e_status_field last_error)" in *SECRET*|*root:*) fail "the $kind .bak's content is quoted" ;; esac
	[ "$(e2e_status_field calibration.calibrated)" = true ] || fail "a refused rollback ($kind) dropped the calibration"
done
[ -L "$cal.bak" ] || [ -f "$cal.bak" ] || fail "the .bak disappeared"
[ "$(cat "$E2E_WORK/foreign")" = 'root:SECRET-TOKEN:0:0:root:/root:/bin/bash' ] || fail "the foreign file was changed"

echo "== 5. FIFOs as the calibration and the config on SIGHUP"
rm -f "$cal"
mkfifo "$cal"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do grep -q "calibration.json is a FIFO" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
grep -q "calibration.json is a FIFO, not a regular file" "$E2E_WORK/daemon.log" || fail "a FIFO calibration is not named"
cp "$conf" "$conf.saved"
rm -f "$conf"
mkfifo "$conf"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do grep -q "h.conf is a FIFO" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
grep -q "reload refused.*h.conf is a FIFO, not a regular file" "$E2E_WORK/daemon.log" || fail "a FIFO config is not refused"
timeout 2 "$HEADINGD_BIN" status --socket "$E2E_SOCK" >/dev/null || fail "status does not answer after FIFO reloads"
watch_headings "$E2E_WORK/w_fifo.jsonl" 20
kill -TERM "$daemon_pid"
e2e_wait_exit 5 || fail "the daemon does not stop"
[ "$daemon_status" = 0 ] || fail "exit status $daemon_status"
echo "PASS: LCM URLs naming files refused at start and reload; damaged calibrations flagged or kept; FIFOs never block"
