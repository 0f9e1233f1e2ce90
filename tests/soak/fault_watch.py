#!/usr/bin/env python3
"""fault_watch: watch headingd on a faulted simulator and judge it against the fault schedule.

Standard library only. Connects to the socket, watches HEADING and RAW (raw:true carries the
simulator's ground truth) and asks for STATUS every 0.2 s, for --seconds. Then checks:

  * the daemon kept serving: every status request answered, never more than 0.6 s between
    two STATUS replies, never more than 1.5 s between two HEADINGs;
  * ground truth: the body spins at --spin-dps about the vertical, so the true heading is
    h0 + rate * t (h0 fitted to the RAW truths outside the faults); every HEADING marked
    valid is within --tolerance-deg (4: the simulator's 0.3 uT magnetometer noise on a 20 uT
    horizontal field is 0.9 deg rms, so 4 deg is a 4.6-sigma tail) of it: stale or frozen
    data flagged valid fails;
  * the schedule, placed on the daemon's clock with the STATUS uptime (the simulator's
    clock starts when the daemon opens the sensor, a few ms after its start: the estimate is
    early, which only makes the recovery measured below longer than the real one): for
    every window [a, b) that lies inside the record,
      - no valid HEADING with t in [a + --detect-s, b): the fault is flagged (detect-s
        allows for detection, e.g. the stuck detector's N readings; default 0.15 s; the
        truth check skips [a, a + detect-s));
      - the reject list of the invalid HEADINGs names one of --reject (comma-separated);
      - with --expect-not-ok, windows of 0.5 s or more: some STATUS during the window has
        sensor_state != "ok";
      - the first valid HEADING after b comes at most --max-recovery-s (2.0) after b;
    and at least --min-windows such windows were seen;
  * --reset: the brown-outs have no duration; each must show as an outage (a run of invalid
    HEADINGs or a gap of more than 0.25 s between valid ones) starting within 0.5 s of the
    window and lasting at most --max-recovery-s.

Prints a JSON summary; exit 0 when every check passed, else 1 with the reasons on stderr."""

import argparse
import json
import math
import socket
import sys
import time


def wrap180(a):
    return (a + 180.0) % 360.0 - 180.0


def record(path, seconds):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    s.settimeout(0.05)
    s.sendall(b'{"cmd":"watch","raw":true}\n')
    headings, raws, statuses = [], [], []
    requests = 0
    buf = b""
    end = time.monotonic() + seconds
    next_status = time.monotonic()
    while time.monotonic() < end:
        now = time.monotonic()
        if now >= next_status:
            s.sendall(b'{"cmd":"status"}\n')
            requests += 1
            next_status = now + 0.2
        try:
            data = s.recv(262144)
        except socket.timeout:
            continue
        if not data:
            raise SystemExit("FAIL: the daemon closed the connection")
        buf += data
        *lines, buf = buf.split(b"\n")
        for line in lines:
            o = json.loads(line)
            c = o.get("class")
            if c == "HEADING":
                headings.append((o["t"], bool(o["valid"]), tuple(o["reject"]), o["heading_mag"]))
            elif c == "RAW":
                if o.get("true_heading_mag") is not None:
                    raws.append((o["t"], o["true_heading_mag"]))
            elif c == "STATUS":
                statuses.append((time.monotonic(), o))
    # Collect the replies still on their way.
    s.settimeout(0.3)
    try:
        while True:
            data = s.recv(262144)
            if not data:
                break
            buf += data
            *lines, buf = buf.split(b"\n")
            for line in lines:
                o = json.loads(line)
                if o.get("class") == "STATUS":
                    statuses.append((time.monotonic(), o))
            if len(statuses) >= requests:
                break
    except socket.timeout:
        pass
    s.close()
    return headings, raws, statuses, requests


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--socket", required=True)
    ap.add_argument("--seconds", type=float, required=True)
    ap.add_argument("--fault-start-s", type=float, required=True)
    ap.add_argument("--fault-duration-s", type=float, required=True)
    ap.add_argument("--fault-period-s", type=float, default=0.0)
    ap.add_argument("--reject", default="sensor")
    ap.add_argument("--detect-s", type=float, default=0.15)
    ap.add_argument("--max-recovery-s", type=float, default=2.0)
    ap.add_argument("--min-windows", type=int, default=1)
    ap.add_argument("--expect-not-ok", action="store_true")
    ap.add_argument("--reset", action="store_true")
    ap.add_argument("--spin-dps", type=float, default=30.0)
    ap.add_argument("--tolerance-deg", type=float, default=4.0)
    a = ap.parse_args()

    headings, raws, statuses, requests = record(a.socket, a.seconds)
    fails = []

    def fail(msg):
        if len(fails) < 30:
            fails.append(msg)

    if not headings or not statuses:
        print(json.dumps({"headings": len(headings), "statuses": len(statuses)}))
        sys.stderr.write("FAIL: no HEADING or no STATUS received\n")
        return 1
    # The daemon's start on CLOCK_MONOTONIC (python's time.monotonic is the same clock).
    # Each reply's receive time minus its uptime is late by the reply's latency: the
    # smallest is the best estimate.
    origin = min(t - o["uptime_s"] for t, o in statuses)

    # Serving.
    if len(statuses) < requests - 1:
        fail("%d status requests, %d replies" % (requests, len(statuses)))
    st_gap = max(b[0] - a_[0] for a_, b in zip(statuses, statuses[1:]))
    if st_gap > 0.6:
        fail("%.2f s without a STATUS reply" % st_gap)
    h_gap = max(b[0] - a_[0] for a_, b in zip(headings, headings[1:]))
    if h_gap > 1.5:
        fail("%.2f s without a HEADING" % h_gap)

    # Windows on the daemon's clock.
    windows = []
    if a.fault_duration_s > 0 or a.reset:
        k = 0
        while True:
            start = origin + a.fault_start_s + k * a.fault_period_s
            if start > headings[-1][0]:
                break
            windows.append((start, start + a.fault_duration_s))
            if a.fault_period_s <= 0:
                break
            k += 1

    # Ground truth: h0 + rate * t, fitted to the RAW truths outside the fault windows (a
    # stuck part's latched truth is frozen with its outputs).
    def in_window(t):
        return any(wa - 0.1 <= t < wb + 0.1 for wa, wb in windows)
    early = [(t, h) for t, h in raws if not in_window(t)]
    if len(early) < 5:
        fail("fewer than 5 RAW truths outside the faults (%d)" % len(early))
        h_at = None
    else:
        t0 = early[0][0]
        h0 = math.degrees(math.atan2(
            sum(math.sin(math.radians(h - a.spin_dps * (t - t0))) for t, h in early),
            sum(math.cos(math.radians(h - a.spin_dps * (t - t0))) for t, h in early)))

        def h_at(t):
            return h0 + a.spin_dps * (t - t0)
        resid = max(abs(wrap180(h - h_at(t))) for t, h in early)
        if resid > 0.5:
            fail("the truth model does not fit the RAW truths: %.2f deg" % resid)
    worst = 0.0
    bad_valid = 0
    if h_at:
        for t, valid, reject, hm in headings:
            # Detection may take --detect-s (the stuck detector's N readings): what is
            # published meanwhile is judged by the detection time, not by the truth.
            if valid and not any(wa <= t < wa + a.detect_s for wa, _ in windows):
                e = abs(wrap180(hm - h_at(t)))
                worst = max(worst, e)
                if e > a.tolerance_deg:
                    bad_valid += 1
                    if bad_valid <= 5:
                        fail("valid HEADING at %.2f s is %.1f deg off the truth" % (t - origin, e))

    seen, recoveries = 0, []
    end_t = headings[-1][0]
    if not a.reset:
        for wa, wb in windows:
            if wb < headings[0][0] or wb + a.max_recovery_s > end_t:
                continue
            seen += 1
            # 0.05 s at the end: the origin estimate may be late by a reply latency.
            inside = [h for h in headings if wa + a.detect_s <= h[0] < wb - 0.05]
            leaked = [h for h in inside if h[1]]
            if leaked:
                fail("window at %.2f s: %d valid HEADINGs during the fault" % (wa - origin, len(leaked)))
            names = set(r for h in inside for r in h[2])
            if inside and not names & set(a.reject.split(",")):
                fail("window at %.2f s: reject lists %s, none of %r" % (wa - origin, sorted(names), a.reject))
            if a.expect_not_ok and wb - wa >= 0.5:
                states = [o["sensor_state"] for t, o in statuses if wa + 0.2 <= t < wb - 0.05]
                if states and all(s == "ok" for s in states):
                    fail("window at %.2f s: status said the sensor was ok throughout" % (wa - origin))
            after = [h for h in headings if h[0] >= wb and h[1]]
            if not after:
                fail("window at %.2f s: no valid HEADING after it" % (wa - origin))
                continue
            rec = after[0][0] - wb
            recoveries.append(rec)
            if rec > a.max_recovery_s:
                fail("window at %.2f s: valid again %.2f s after the device answered (max %.1f)"
                     % (wa - origin, rec, a.max_recovery_s))
    else:
        valid = [h for h in headings if h[1]]
        outages = []
        for p, q in zip(valid, valid[1:]):
            if q[0] - p[0] > 0.25:
                outages.append((p[0], q[0]))
        for wa, _ in windows:
            if wa < headings[0][0] or wa + a.max_recovery_s > end_t:
                continue
            seen += 1
            hit = [o for o in outages if wa - 0.5 <= o[0] <= wa + 0.5]
            if not hit:
                fail("brown-out at %.2f s: no outage seen (the part lost its configuration)" % (wa - origin))
                continue
            rec = hit[0][1] - hit[0][0]
            recoveries.append(rec)
            if rec > a.max_recovery_s:
                fail("brown-out at %.2f s: valid again only after %.2f s" % (wa - origin, rec))
    if seen < a.min_windows:
        fail("only %d fault windows inside the record, need %d" % (seen, a.min_windows))
    last = statuses[-1][1]
    summary = {
        "headings": len(headings),
        "valid": sum(1 for h in headings if h[1]),
        "raw_truths": len(raws),
        "statuses": len(statuses),
        "status_requests": requests,
        "max_status_gap_s": round(st_gap, 3),
        "max_heading_gap_s": round(h_gap, 3),
        "windows": seen,
        "recoveries_s": [round(r, 3) for r in recoveries],
        "worst_valid_error_deg": round(worst, 2),
        "sensor_errors": last.get("sensor_errors"),
        "sensor_recoveries": last.get("sensor_recoveries"),
        "sensor_state": last.get("sensor_state"),
        "last_error": last.get("last_error"),
        "rejected": last.get("gates", {}).get("rejected"),
    }
    print(json.dumps(summary))
    for f in fails:
        sys.stderr.write("FAIL: %s\n" % f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
