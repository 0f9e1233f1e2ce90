#!/usr/bin/env bash
# test_daemon_flood: a request flood must not starve the sample loop (issue 13 item 2). The
# daemon runs at 50 Hz on the simulator; a watcher and 15 clients that each send 100
# {"cmd":"status"} in one write, read the 100 replies and do it again (for 3 s) share one
# loopback Unix socket (tests/e2e/flood_clients.py). During the flood the watcher must get
# >= 95 % of 50 Hz x the flood's span with no step over 100 ms in the headings' utime, and
# every request must be answered (throttled, not dropped). Bounded: 3 s of flood (about 10^5
# requests on this machine), 60 s at most. Timing-sensitive: on a loaded machine rerun it alone.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

RATE=50
e2e_write_config "$E2E_WORK/f.conf" $RATE sim.motion=spin sim.spin_rate_dps=20
e2e_start "$E2E_WORK/f.conf" 40 --lcm-url memq://
result=$(timeout 70 python3 "$E2E_SRC/tests/e2e/flood_clients.py" "$E2E_SOCK" $RATE 15 100 3) ||
	fail "the flood client failed: $result"
echo "flood: $result"
python3 - "$result" <<'PY' || fail "the flood starved publishing or lost replies: $result"
import json, sys
r = json.loads(sys.argv[1])
ok = r["share"] >= 0.95 and r["max_gap_ms"] is not None and r["max_gap_ms"] <= 100.0
ok = ok and r["replies"] == r["replies_expected"]
sys.exit(0 if ok else 1)
PY
dropped=$(e2e_status_field clients_dropped)
[ "$dropped" = 0 ] || fail "$dropped clients dropped during the flood (throttle, not drop)"
echo "PASS: under 15 x 100 status requests at once the watcher got the headings (share and max gap above)"
