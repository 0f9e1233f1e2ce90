#!/usr/bin/env bash
# test_daemon_reload: SIGHUP and SIGTERM on the running daemon.
#  1. SIGHUP with a good new config (rate_hz 50 -> 20): status rate_configured_hz shows 20 and
#     the stream's rate becomes 20 Hz (+-2 %, over >= 2 s of headings after the reload; a
#     shortfall of up to the ticks the daemon counted as missed meanwhile, status
#     sample_ticks_missed before and after the capture, is the loaded machine's).
#  2. SIGHUP with a bad config (an unknown key on line 4): refused; the log names FILE:4;
#     status keeps rate 20; the daemon keeps publishing at 20 Hz.
#  3. SIGTERM: exit status 0 within 2 s and the socket file removed.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

conf="$E2E_WORK/r.conf"
e2e_write_config "$conf" 50 sim.motion=static sim.heading_deg=200
e2e_start "$conf" 25 --lcm-url memq://
sleep 0.5
[ "$(e2e_status_field rate_configured_hz)" = 50.0 ] || fail "status rate is not the configured 50 Hz"

echo "== SIGHUP, good config: rate_hz 50 -> 20"
e2e_write_config "$conf" 20 sim.motion=static sim.heading_deg=200
kill -HUP "$daemon_pid"
for _ in $(seq 30); do # a loaded machine may take a moment to serve the signal
	rate=$(e2e_status_field rate_configured_hz)
	[ "$rate" = 20.0 ] && break
	sleep 0.1
done
[ "$rate" = 20.0 ] || fail "after a good SIGHUP status shows rate $rate, want 20"
grep -q "reloaded" "$E2E_WORK/daemon.log" || fail "the log does not say the config was reloaded"
missed0=$(e2e_status_field sample_ticks_missed)
timeout 10 "$HEADINGD_BIN" watch --json --count 50 --socket "$E2E_SOCK" >"$E2E_WORK/w20.jsonl" ||
	fail "no headings after the reload"
missed=$(($(e2e_status_field sample_ticks_missed) - missed0))
python3 "$E2E_CHECK" stream --rate-hz 20 --ticks-missed $missed "$E2E_WORK/w20.jsonl" ||
	fail "the stream did not follow the new rate"

echo "== SIGHUP, bad config: unknown key on line 4"
printf '[sensor]\nbus = sim\nrate_hz = 10\nno_such_key = 1\n' >"$conf"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do grep -q "reload refused" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
kill -0 "$daemon_pid" 2>/dev/null || fail "the daemon died on a bad config"
grep -q "reload refused" "$E2E_WORK/daemon.log" || fail "the log does not say the reload was refused"
grep -q "$conf:4" "$E2E_WORK/daemon.log" || fail "the refusal does not name $conf:4"
grep "reload refused" "$E2E_WORK/daemon.log"
rate=$(e2e_status_field rate_configured_hz)
[ "$rate" = 20.0 ] || fail "after a refused reload status shows rate $rate, want the old 20"
grep -q "$conf:4" <<<"$(e2e_status_field last_error)" || fail "status last_error does not name $conf:4"
missed0=$(e2e_status_field sample_ticks_missed)
timeout 10 "$HEADINGD_BIN" watch --json --count 50 --socket "$E2E_SOCK" >"$E2E_WORK/wbad.jsonl" ||
	fail "no headings after the refused reload"
missed=$(($(e2e_status_field sample_ticks_missed) - missed0))
python3 "$E2E_CHECK" stream --rate-hz 20 --ticks-missed $missed "$E2E_WORK/wbad.jsonl" ||
	fail "the stream changed after a refused reload"
python3 "$E2E_CHECK" static --truth 200 --min-n 50 "$E2E_WORK/wbad.jsonl" || fail "headings wrong after the refused reload"

echo "== SIGTERM"
start=$(date +%s.%N)
kill -TERM "$daemon_pid"
e2e_wait_exit 2 || fail "the daemon still runs 2 s after SIGTERM"
took=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.3f}')" "$start" "$(date +%s.%N)")
echo "exited with status $daemon_status after $took s"
[ "$daemon_status" = 0 ] || fail "exit status $daemon_status after SIGTERM, want 0"
[ ! -e "$E2E_SOCK" ] || fail "the socket file $E2E_SOCK is left behind"
grep -q "stopped" "$E2E_WORK/daemon.log" || fail "the log does not say stopped"
echo "PASS: good SIGHUP applied, bad SIGHUP refused with file:line and the old config kept, SIGTERM clean"
