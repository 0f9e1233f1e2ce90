#!/usr/bin/env python3
"""fit_off_loop: a recalibration fit must not stall the daemon (issue 14, item 2).

Standard library only. Three connections to a daemon whose fits are slowed down on purpose
(HEADINGD_TEST_FIT_SAMPLES / HEADINGD_TEST_FIT_SLOWDOWN, daemon_fit_worker.h): a watcher
recording every HEADING's "t" (the sensor read time, CLOCK_MONOTONIC), a status poller
(every 50 ms) and the calibrating client. Phases (argument):
  fit     start, wait for "ready", fit: the fit answers "fitting" at once and its report
          later. Between the two, "t" must advance with no step over --max-gap-s, the count
          of headings must be at least 90 % of rate x duration, every status request must
          be answered within --max-status-s, and the fit must have lasted at least
          --min-fit-s (else the slowdown did not work and the test proves nothing).
  cancel  the same up to "fitting", then cancel 0.1 s later: the cancel is answered within
          --max-status-s, no fit reply ever comes (waited for twice the fit's duration
          measured in the first phase, --fit-s), headings go on without a gap, and the
          next "progress" says no calibration is in progress.
  exit    the same up to "fitting", then print FITTING and return: the shell stops the
          daemon during the fit.
With --pid (the daemon's), the time its event-loop thread (the main thread; the fit runs
on another) spent runnable but waiting for a CPU over the phase's window, W, from
/proc/PID/schedstat: a step between headings may exceed --max-gap-s by W and the count may
fall short of rate x (duration - W), never more; status and cancel answers keep their fixed
bound (0.5 s). A loaded 2-core machine showed steps of 36
and 48 ms and 96 of 146 headings; a fit run on the loop thread is on the CPU (or waiting
for it only part of the time), so its step of about the fit's duration still fails.
Prints one JSON line of measurements per phase; exits 1 with the reason on stderr."""

import argparse
import json
import selectors
import socket
import sys
import time


def loop_wait_s(pid):
    """Seconds the daemon's main thread has been runnable, not running (0 without a pid)."""
    if not pid:
        return 0.0
    with open("/proc/%d/schedstat" % pid) as f:
        return int(f.read().split()[1]) * 1e-9


class Conn:
    def __init__(self, path):
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.s.connect(path)
        self.s.setblocking(False)
        self.buf = b""

    def send(self, obj):
        self.s.setblocking(True)
        self.s.sendall((json.dumps(obj) + "\n").encode())
        self.s.setblocking(False)

    def lines(self):
        """Every complete line readable now."""
        out = []
        while True:
            try:
                chunk = self.s.recv(65536)
            except BlockingIOError:
                break
            if not chunk:
                raise RuntimeError("the daemon closed a connection")
            self.buf += chunk
        while b"\n" in self.buf:
            line, self.buf = self.buf.split(b"\n", 1)
            out.append(json.loads(line))
        return out


class Session:
    def __init__(self, path):
        self.watch = Conn(path)
        self.status = Conn(path)
        self.cal = Conn(path)
        self.sel = selectors.DefaultSelector()
        for c in (self.watch, self.status, self.cal):
            self.sel.register(c.s, selectors.EVENT_READ, c)
        self.watch.send({"cmd": "watch"})
        self.t = []                 # (arrival, HEADING t)
        self.status_sent = None
        self.status_latency = []
        self.pending = []           # the calibrating client's messages not yet looked at
        self.next_status = 0.0

    def pump(self, duration_s, until=None):
        """Serve the three connections for up to duration_s; stop early when until(msg) is
        true for a message of the calibrating client, returning that message (those read
        after it wait in self.pending for the next call)."""
        end = time.monotonic() + duration_s
        while self.pending:
            o = self.pending.pop(0)
            if until and until(o):
                return o
        while True:
            now = time.monotonic()
            if now >= end:
                return None
            if self.status_sent is None and now >= self.next_status:
                self.status.send({"cmd": "status"})
                self.status_sent = now
            wait = min(end - now, 0.01)
            for key, _ in self.sel.select(wait):
                conn = key.data
                got = time.monotonic()
                for o in conn.lines():
                    if conn is self.watch and o.get("class") == "HEADING":
                        self.t.append((got, o["t"]))
                    elif conn is self.status and o.get("class") == "STATUS":
                        self.status_latency.append((self.status_sent, got - self.status_sent))
                        self.status_sent = None
                        self.next_status = got + 0.05
                    elif conn is self.cal:
                        self.pending.append(o)
                while self.pending:
                    o = self.pending.pop(0)
                    if until and until(o):
                        return o

    def calib(self, action, **args):
        self.cal.send(dict({"cmd": "calibrate", "action": action}, **args))

    def collect_until_ready(self, timeout_s):
        self.calib("start", method="auto")
        msg = self.pump(timeout_s, lambda o: o.get("class") == "ERROR" or o.get("state") in ("ready", "timeout"))
        if not msg or msg.get("state") != "ready":
            raise RuntimeError("the session did not reach its coverage goal: %r" % msg)
        return msg

    def start_fit(self):
        sent = time.monotonic()
        self.calib("fit")
        ack = self.pump(5.0, lambda o: o.get("class") == "ERROR" or o.get("action") in ("fit", "progress"))
        if not ack or ack.get("action") != "progress" or ack.get("state") != "fitting":
            raise RuntimeError("fit was not acknowledged with state fitting at once: %r" % ack)
        return sent

    def window(self, t0, t1):
        """The HEADINGs that arrived in [t0, t1], and the largest steps in read time and in
        arrival time from the last one before t0 to the first one after t1."""
        inside = [i for i, (got, _) in enumerate(self.t) if t0 <= got <= t1]
        first = max(min(inside, default=0) - 1, 0)
        last = max(inside, default=len(self.t) - 1) + 1
        span = self.t[first:last + 1]
        gaps = [b[1] - a[1] for a, b in zip(span, span[1:])]
        arrival_gaps = [b[0] - a[0] for a, b in zip(span, span[1:])]
        return inside, max(gaps, default=float("inf")), max(arrival_gaps, default=float("inf"))

    def status_in(self, t0, t1):
        return [lat for sent, lat in self.status_latency if t0 <= sent <= t1]


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def phase_fit(s, a):
    s.collect_until_ready(a.collect_timeout_s)
    w0 = loop_wait_s(a.pid)
    t0 = s.start_fit()
    reply = s.pump(a.fit_timeout_s, lambda o: o.get("class") == "ERROR" or o.get("action") == "fit")
    t1 = time.monotonic()
    wait = loop_wait_s(a.pid) - w0
    if not reply or reply.get("state") != "fitted" or "report" not in reply:
        fail("no fit report within %.0f s: %r" % (a.fit_timeout_s, reply))
    s.pump(0.2)  # the headings read just before the reply
    ts, gap, arrival_gap = s.window(t0, t1)
    status = s.status_in(t0, t1)
    fit_s = t1 - t0
    out = {"phase": "fit", "fit_s": round(fit_s, 3), "headings": len(ts), "expected": round(a.rate_hz * fit_s),
           "max_gap_ms": round(gap * 1e3, 1), "max_arrival_gap_ms": round(arrival_gap * 1e3, 1),
           "status_replies": len(status), "max_status_ms": round(max(status, default=float("inf")) * 1e3, 1),
           "accepted": reply["report"].get("accepted"), "loop_wait_ms": round(wait * 1e3, 1)}
    print(json.dumps(out))
    if fit_s < a.min_fit_s:
        fail("the fit took %.3f s, under %.3f s: the slowdown did not act, the test proves nothing" %
             (fit_s, a.min_fit_s))
    # W that long could excuse a loop blocked for the whole fit: the run cannot tell (the
    # loaded machine's worst seen was W = 39 % of the fit)
    if wait > fit_s - a.max_gap_s:
        fail("the daemon's loop waited for a CPU %.0f ms of a %.0f ms fit: too loaded a machine to judge" %
             (wait * 1e3, fit_s * 1e3))
    if gap > a.max_gap_s + wait:
        fail("sampling stalled during the fit: a step of %.1f ms between headings (limit %.0f ms + %.1f ms "
             "the loop waited for a CPU)" % (gap * 1e3, a.max_gap_s * 1e3, wait * 1e3))
    if len(ts) < 0.9 * a.rate_hz * (fit_s - wait):
        fail("%d headings during a %.2f s fit, fewer than 90 %% of %.0f Hz x (the fit - %.0f ms the loop "
             "waited for a CPU)" % (len(ts), fit_s, a.rate_hz, wait * 1e3))
    if len(status) < 2 or max(status) > a.max_status_s:
        fail("status was not answered during the fit: %d replies, slowest %.0f ms (limit %.0f ms)" %
             (len(status), max(status, default=float("inf")) * 1e3, a.max_status_s * 1e3))


def phase_cancel(s, a):
    s.collect_until_ready(a.collect_timeout_s)
    w0 = loop_wait_s(a.pid)
    t0 = s.start_fit()
    s.pump(0.1)
    sent = time.monotonic()
    s.calib("cancel")
    reply = s.pump(5.0, lambda o: o.get("class") == "ERROR" or o.get("action") in ("cancel", "fit"))
    cancel_s = time.monotonic() - sent
    if not reply or reply.get("action") != "cancel" or reply.get("state") != "cancelled":
        fail("cancel during the fit: %r" % reply)
    if cancel_s > a.max_status_s:
        fail("cancel took %.0f ms to be answered during the fit (limit %.0f ms)" % (cancel_s * 1e3,
                                                                                    a.max_status_s * 1e3))
    late = s.pump(2.0 * a.fit_s + 1.0, lambda o: o.get("action") == "fit")
    t1 = time.monotonic()
    wait = loop_wait_s(a.pid) - w0
    if late:
        fail("a cancelled fit still replied: %r" % late)
    s.calib("progress")
    after = s.pump(5.0, lambda o: o.get("class") == "ERROR" or o.get("action") == "progress")
    ts, gap, arrival_gap = s.window(t0, t1)
    print(json.dumps({"phase": "cancel", "cancel_ms": round(cancel_s * 1e3, 1), "waited_s": round(t1 - t0, 2),
                      "headings": len(ts), "max_gap_ms": round(gap * 1e3, 1),
                      "max_arrival_gap_ms": round(arrival_gap * 1e3, 1), "loop_wait_ms": round(wait * 1e3, 1)}))
    if not after or after.get("class") != "ERROR" or "no calibration in progress" not in after.get("message", ""):
        fail("after the cancel, progress should say no calibration is in progress: %r" % after)
    # W here is over a window of twice the fit and more, so it may cover a whole-fit stall:
    # the cancel's own 0.5 s answer bound (not excused) is what fails a fit on the loop.
    if gap > a.max_gap_s + wait:
        fail("sampling stalled around the cancelled fit: a step of %.1f ms (limit %.0f ms + %.1f ms the "
             "loop waited for a CPU)" % (gap * 1e3, a.max_gap_s * 1e3, wait * 1e3))


def phase_exit(s, a):
    s.collect_until_ready(a.collect_timeout_s)
    s.start_fit()
    print("FITTING", flush=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("socket")
    p.add_argument("phase", choices=["fit", "cancel", "exit"])
    p.add_argument("--rate-hz", type=float, default=100.0)
    p.add_argument("--max-gap-s", type=float, default=0.030)
    p.add_argument("--max-status-s", type=float, default=0.5)
    p.add_argument("--min-fit-s", type=float, default=0.2)
    p.add_argument("--fit-s", type=float, default=1.0, help="the first phase's fit duration")
    p.add_argument("--collect-timeout-s", type=float, default=60.0)
    p.add_argument("--pid", type=int, help="the daemon's pid: excuse its loop's wait for a CPU")
    p.add_argument("--fit-timeout-s", type=float, default=120.0)
    a = p.parse_args()
    s = Session(a.socket)
    try:
        {"fit": phase_fit, "cancel": phase_cancel, "exit": phase_exit}[a.phase](s, a)
    except RuntimeError as e:
        fail(str(e))


if __name__ == "__main__":
    main()
