#!/usr/bin/env bash
# test_daemon_flood: a request flood must not starve the sample loop (issue 13 item 2). The
# daemon runs at 50 Hz on the simulator; a watcher and 15 clients that each send 100
# {"cmd":"status"} in one write, read the 100 replies and do it again (for 3 s) share one
# loopback Unix socket (tests/e2e/flood_clients.py). During the flood the watcher must get
# every sample the daemon took (the HEADINGs between two STATUS replies on its connection,
# one before and one after the flood = the growth of gates.samples between them), with no
# step over 100 ms in the headings' utime less the daemon's wait for a CPU read around it
# (an ASan run on a loaded machine showed 126 ms with the daemon runnable 54 % of the
# flood), and every request must be answered (throttled, not dropped). Starvation: at most
# 5 % of 50 Hz x the flood's span may be missing, plus the ticks the daemon could not serve
# because the scheduler did not run it: 50 Hz x the time its loop thread waited runnable for
# a CPU (/proc/PID/schedstat, measured over the flood by flood_clients.py). On a quiet
# machine that wait is ~0 and the bound is the old 95 %; a loop busy serving requests is on
# the CPU, not waiting, so its lost ticks are not excused (mutation: 0.1 ms per status
# reply with SERVER_REQUESTS_PER_TURN 4 -> 100000 gets 12 of 165 headings and fails; the
# same cost with the bound of 4 passes). A loaded 2-core machine (CI's ctest -j2 beside
# other work) showed 157 of 173 (0.905) with the daemon waiting ~0.8 s of 3 s. Bounded: 3 s
# of flood (about 10^5 requests on this machine), 60 s at most.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

RATE=50
e2e_write_config "$E2E_WORK/f.conf" $RATE sim.motion=spin sim.spin_rate_dps=20
e2e_start "$E2E_WORK/f.conf" 40 --lcm-url memq://
result=$(timeout 70 python3 "$E2E_SRC/tests/e2e/flood_clients.py" "$E2E_SOCK" $RATE 15 100 3 "$daemon_pid") ||
	fail "the flood client failed: $result"
echo "flood: $result"
python3 - "$result" $RATE <<'PY' || fail "the flood starved publishing or lost replies: $result"
import json, sys
r = json.loads(sys.argv[1])
rate = float(sys.argv[2])
# Ticks the daemon could not have served: it was runnable, waiting for a CPU.
excused = rate * r["daemon_wait_s"]
allowed = 0.05 * r["expected"] + excused
missing = r["expected"] - r["received"]
print(f"flood: {r['received']} headings of {r['expected']} ({missing:.1f} missing, allowed {allowed:.1f} = "
      f"5 % + {excused:.1f} for {r['daemon_wait_s']:.3f} s waiting for a CPU); the daemon took "
      f"{r['samples']} samples ({r['between_status']} HEADINGs to the watcher meanwhile) and counted {r['ticks_missed']} ticks missed")
print(f"flood: largest step {r['max_gap_ms']} ms, {r['max_gap_less_wait_ms']} ms less the daemon's wait "
      "for a CPU around it (bound 100 ms)")
ok = missing <= allowed and r["max_gap_less_wait_ms"] is not None and r["max_gap_less_wait_ms"] <= 100.0
# the watcher got every sample the daemon took between its two STATUS replies, exactly
ok = ok and r["between_status"] == r["samples"]
ok = ok and r["replies"] == r["replies_expected"]
sys.exit(0 if ok else 1)
PY
dropped=$(e2e_status_field clients_dropped)
[ "$dropped" = 0 ] || fail "$dropped clients dropped during the flood (throttle, not drop)"
echo "PASS: under 15 x 100 status requests at once the watcher got every sample taken, and the loop missed no more ticks than 5 % plus its wait for a CPU"
