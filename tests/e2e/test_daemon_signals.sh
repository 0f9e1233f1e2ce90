#!/usr/bin/env bash
# test_daemon_signals: signals the daemon gives no meaning, and SIGHUPs that change nothing.
#  1. In sim mode with a [location] (the simulator's field then comes from the WMM at today's
#     date), 5 SIGHUPs with the config unchanged: each is reloaded, none reopens the
#     simulated sensor (the log says "reopening" for none; before, for every one).
#  2. SIGUSR1, SIGUSR2 and SIGALRM: the daemon keeps running and publishing (before, each
#     killed it and left the socket file behind); SIGTERM then exits 0 and removes the socket.
#  3. SIGSTOP for 0.5 s, then SIGCONT: the timer ticks that passed are counted in status
#     (sample_ticks_missed grows by the stopped time x 50 Hz, within 3 ticks; not caught up
#     by reading the sensor again) and headings go on.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

conf="$E2E_WORK/s.conf"
e2e_write_config "$conf" 50 sim.motion=static sim.heading_deg=40 location.latitude_deg=45 \
	location.longitude_deg=7 lcm.url=memq://
e2e_start "$conf" 25

echo "== 1. SIGHUP x5 with nothing changed"
for i in 1 2 3 4 5; do
	kill -HUP "$daemon_pid"
	for _ in $(seq 30); do [ "$(grep -c "reloaded" "$E2E_WORK/daemon.log")" -ge "$i" ] && break; sleep 0.1; done
done
reloads=$(grep -c "reloaded" "$E2E_WORK/daemon.log")
reopens=$(grep -c "reopening" "$E2E_WORK/daemon.log" || true)
echo "5 SIGHUPs: $reloads reloads, $reopens reopened the sensor"
[ "$reloads" = 5 ] || fail "$reloads reloads logged after 5 SIGHUPs"
[ "$reopens" = 0 ] || fail "$reopens of 5 unchanged SIGHUPs reopened the simulated sensor"

echo "== 2. SIGUSR1, SIGUSR2, SIGALRM"
for sig in USR1 USR2 ALRM; do
	kill -"$sig" "$daemon_pid"
	sleep 0.2
	kill -0 "$daemon_pid" 2>/dev/null || fail "SIG$sig killed the daemon"
done
timeout 10 "$HEADINGD_BIN" watch --json --count 25 --socket "$E2E_SOCK" >"$E2E_WORK/w.jsonl" ||
	fail "no headings after SIGUSR1/SIGUSR2/SIGALRM"
echo "== 3. SIGSTOP 0.5 s, SIGCONT: missed timer ticks counted"
missed_before=$(e2e_status_field sample_ticks_missed)
stop_ns=$(date +%s%N)
kill -STOP "$daemon_pid"
sleep 0.5
cont_ns=$(date +%s%N)
kill -CONT "$daemon_pid"
sleep 0.2
missed_after=$(e2e_status_field sample_ticks_missed)
missed=$((missed_after - missed_before))
stopped_ticks=$(((cont_ns - stop_ns) * 50 / 1000000000))
echo "stopped for $(((cont_ns - stop_ns) / 1000000)) ms = $stopped_ticks ticks at 50 Hz; status counts $missed missed"
[ "$missed" -ge $((25 - 3)) ] && [ "$missed" -le $((stopped_ticks + 3)) ] ||
	fail "$missed ticks counted missed for a stop of $stopped_ticks ticks (at least 22 expected)"
timeout 10 "$HEADINGD_BIN" watch --json --count 10 --socket "$E2E_SOCK" >/dev/null || fail "no headings after SIGCONT"
kill -TERM "$daemon_pid"
e2e_wait_exit 5 || fail "the daemon does not stop on SIGTERM"
[ "$daemon_status" = 0 ] || fail "exit status $daemon_status after SIGTERM"
[ ! -e "$E2E_SOCK" ] || fail "the socket file is left behind"
echo "PASS: unchanged SIGHUPs reopen nothing; SIGUSR1/SIGUSR2/SIGALRM ignored; missed ticks counted; SIGTERM clean"
