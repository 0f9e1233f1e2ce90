#!/usr/bin/env python3
"""fault_watch: watch headingd on a faulted simulator and judge it against the fault schedule.

Standard library and tests/e2e/e2e_check.py only. Connects to the socket, watches HEADING and
RAW (raw:true carries the simulator's ground truth) and asks for STATUS every 0.2 s, for
--seconds. Then checks:

  * the daemon kept serving: every status request answered, never more than 0.6 s between
    two STATUS replies, never more than 1.5 s between two HEADINGs;
  * ground truth: the body spins at --spin-dps about the vertical, so the true heading is
    h0 + rate * t (h0 fitted to the RAW truths outside the faults, each within 0.5 deg of
    it). Every HEADING marked valid is paired with its own sample's truth (the RAW with the
    same t) and judged twice: that truth within 0.5 deg of h0 + rate * t (the data is as new
    as its stamp: stale or frozen data flagged valid fails), and the heading against that
    truth by the noise model of tests/e2e/e2e_check.py (--noise-ut on --horizontal-ut: 0.87
    deg per sample; each within 6 sigma, the mean within 4 sigma/sqrt(N) + 0.1 deg, the
    scatter 0.6..1.5 sigma);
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
import contextlib
import io
import json
import math
import os
import socket
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
import e2e_check  # noqa: E402  (the heading noise model, shared with the e2e tests)

# The simulator latches the magnetometer up to one period (13 ms at 75 Hz) before the read
# the sample is stamped with: the truths scatter +-0.2 deg about the spin (10 runs, 28000
# valid headings: -0.24..+0.29 deg). 0.5 deg is 17 ms of extra age at 30 deg/s.
TRUTH_MODEL_DEG = 0.5
# The fewest valid headings a scenario judges (cycles under ASan has ~240).
MIN_VALID_JUDGED = 50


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
    ap.add_argument("--noise-ut", type=float, default=0.3)
    ap.add_argument("--horizontal-ut", type=float, default=20.0)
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
        if resid > TRUTH_MODEL_DEG:
            fail("the truth model does not fit the RAW truths: %.2f deg" % resid)
    # Every valid HEADING against the truth of its own sample (the RAW object with the same t,
    # sent right after it), split in two so that neither hides in the other:
    #   the data's age: that truth against the model at the HEADING's t, within
    #     TRUTH_MODEL_DEG as for every RAW above (stale or frozen data published as new fails:
    #     a reading 17 ms older than the others is 0.5 deg off the spin);
    #   the value: the heading against that truth, which is the magnetometer noise alone:
    #     the noise model of tests/e2e/e2e_check.py (one bound for all the e2e tests; 0.3 uT on
    #     20 uT horizontal, 0.87 deg per sample), every heading within 6 sigma, the mean
    #     within 4 sigma/sqrt(N) + 0.1 deg and the scatter 0.6..1.5 sigma. (Against the model
    #     alone, 4 deg was a 4.6-sigma tail of one sample, crossed by one of the ~3000 valid
    #     headings of a run in ~1.5 % of the runs, loaded or not.)
    truth_of = dict(raws)
    value_errors = []
    worst = worst_age = 0.0
    bad_valid = unpaired = 0
    if h_at:
        for i, (t, valid, reject, hm) in enumerate(headings):
            # Detection may take --detect-s (the stuck detector's N readings): what is
            # published meanwhile is judged by the detection time, not by the truth.
            if not valid or any(wa <= t < wa + a.detect_s for wa, _ in windows):
                continue
            truth = truth_of.get(t)
            if truth is None:
                # only the last HEADING may lose its RAW, to the end of the record
                if i < len(headings) - 1:
                    unpaired += 1
                continue
            age = abs(wrap180(truth - h_at(t)))
            e = wrap180(hm - truth)
            worst_age = max(worst_age, age)
            worst = max(worst, abs(e))
            value_errors.append(e)
            if age > TRUTH_MODEL_DEG:
                bad_valid += 1
                if bad_valid <= 5:
                    fail("valid HEADING at %.2f s from stale data: its sample's truth is %.2f deg "
                         "off the spin at its t (%.0f ms)" % (t - origin, age, 1000.0 * age / a.spin_dps))
        if unpaired:
            fail("%d valid HEADINGs without their sample's RAW truth" % unpaired)
        e2e_check.failures.clear()
        with contextlib.redirect_stdout(io.StringIO()) as noise_line:
            e2e_check.check_noise_stats("valid headings against their samples' truth", value_errors,
                                        e2e_check.heading_sigma_deg(a.noise_ut, a.horizontal_ut),
                                        0.1, MIN_VALID_JUDGED)
        for f in e2e_check.failures:
            fail(f)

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
        "worst_valid_age_deg": round(worst_age, 2),
        "noise": noise_line.getvalue().strip() if h_at else None,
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
