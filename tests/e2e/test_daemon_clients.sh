#!/usr/bin/env bash
# test_daemon_clients: several socket clients at once, one of which never reads. The daemon
# runs at 100 Hz; three `headingd watch --json` clients and one stuck client (sends watch,
# never reads) connect together. Each reader must get every heading in order: t and utime
# strictly increasing, no step above 1.5 periods, count within 2 % of 100 Hz x its span
# (tests/e2e/e2e_check.py stream). The stuck one must be dropped (status clients_dropped >= 1;
# its backlog passes the 64 KiB queue bound after ~3 s at 100 Hz) and the measured rate must
# stay within 2 % of 100 Hz while it happens.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

RATE=100
COUNT=700 # 7 s: the stuck client is dropped after ~3.5 s
e2e_write_config "$E2E_WORK/c.conf" $RATE sim.motion=spin sim.spin_rate_dps=20
e2e_start "$E2E_WORK/c.conf" 12 --lcm-url memq://
python3 "$E2E_SRC/tests/e2e/stuck_client.py" "$E2E_SOCK" 9 &
E2E_PIDS+=($!)
watchers=()
for i in 1 2 3; do
	timeout 20 "$HEADINGD_BIN" watch --json --count $COUNT --socket "$E2E_SOCK" >"$E2E_WORK/w$i.jsonl" &
	watchers+=($!)
done
sleep 1
[ "$(e2e_status_field watchers)" -ge 4 ] || fail "status shows fewer than 4 watchers with 4 connected"
for p in "${watchers[@]}"; do
	wait "$p" || fail "a watch client failed (was it dropped with the stuck one?)"
done
dropped=$(e2e_status_field clients_dropped)
rate=$(e2e_status_field rate_measured_hz)
echo "clients_dropped $dropped, rate_measured_hz $rate"
[ "$dropped" -ge 1 ] || fail "the stuck client was not dropped (clients_dropped $dropped)"
[ "$dropped" -le 1 ] || fail "$dropped clients dropped: a reading client was dropped too"
python3 -c "import sys; r = float(sys.argv[1]); sys.exit(0 if abs(r - $RATE) <= 0.02 * $RATE else 1)" "$rate" ||
	fail "measured rate $rate Hz is not within 2 % of $RATE Hz"
python3 "$E2E_CHECK" stream --rate-hz $RATE "$E2E_WORK"/w[123].jsonl || fail "a reading client missed or reordered headings"
grep -qi "drop\|slow\|stuck" "$E2E_WORK/daemon.log" || echo "note: the daemon log does not mention the dropped client"
echo "PASS: 3 readers got all $COUNT headings in order at $RATE Hz while a stuck client was dropped"
