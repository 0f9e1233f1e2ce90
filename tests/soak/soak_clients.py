#!/usr/bin/env python3
"""soak_clients: many Unix-socket clients of headingd at once, and a verdict on what they got.

Standard library only. One thread, one selector, a timer heap: every client is a small state
machine. Roles (counts for --clients 50; other totals scale the churners):

  reference  2   connected for the whole run, watching. ref0 also asks {"cmd":"status"} every
                 2 s: between two STATUS replies in its stream the number of HEADING objects must
                 equal the growth of gates.samples (the daemon publishes one HEADING per sample
                 while the sensor is healthy), so the reference itself provably misses nothing.
                 Its first and last STATUS also give the daemon's own tick accounting over the
                 run (uptime_s, gates.samples, sample_ticks_missed) and, with --pid, the time
                 its loop thread waited runnable for a CPU (/proc/PID/schedstat) at each reply.
  churner   20   connect, watch for 0.5-4 s, leave (politely: watch off first; or abruptly), pause,
                 reconnect. Verified.
  malformed  8   churners that also send bad lines between their reads (not JSON, arrays, unknown
                 commands, wrong types, NUL bytes, a line longer than max_line_bytes, CRLF): each
                 bad line must be answered by an ERROR and the HEADING stream must stay complete.
                 Verified.
  staller    5   watch, stop reading for 0.2-0.5 s (within what the kernel buffer and the daemon's
                 per-client queue hold), resume. Verified: a short stall must cost nothing.
  dropper    5   watch, stop reading for 8 s: the daemon must drop them (EOF) rather than wait or
                 grow; what they did receive before the drop must still be gap-free. Reconnect.
  poller     5   no watch: poll / status / version at 10 Hz, every reply valid JSON of the right
                 class. Leave and come back.
  rude       5   connect and close at once; half a line and close; half-close the write side;
                 connect and sit idle without reading.

Verified = every HEADING a client received is, in order, exactly the run of the reference's
HEADINGs starting at its first one (same t values, no gap, no duplicate, no reordering), and t
increases strictly. A verified client the daemon dropped is a failure.

Prints a JSON summary on stdout; exit status 0 when every check passed, 1 otherwise (the
reasons on stderr)."""

import argparse
import errno
import heapq
import json
import random
import selectors
import socket
import sys
import time

BAD_LINES = [
    b"this is not json\n",
    b"{\n",
    b"[1, 2, 3]\n",
    b'{"cmd":"fly"}\n',
    b'{"cmd":"watch","enable":"yes"}\n',
    b'{"cmd":"poll","extra":1}\n',
    b'{"nocmd":true}\n',
    b"\x00\x01\x02\xff\xfe\n",
    b'"just a string"\n',
    b'{"cmd":"status"\r\n',
]


class Client:
    def __init__(self, soak, name, role):
        self.soak = soak
        self.name = name
        self.role = role
        self.sock = None
        self.buf = b""
        self.sessions = []       # lists of t (verified roles)
        self.cur = None
        self.reading = True
        self.errors_expected = 0
        self.errors_got = 0
        self.replies_expected = 0
        self.replies_got = 0
        self.dropped = 0         # EOFs we did not ask for
        self.status_marks = []   # ref0: (headings so far, gates.samples, sample_ticks_missed,
        #                                uptime_s, daemon's CPU wait s or None)
        self.headings = 0
        self.connected_at = None
        self.read_wait = None
        self.waits = []          # ref0's first session: the daemon's CPU wait when each HEADING was read

    # --- connection ---
    def connect(self):
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.setblocking(False)
        try:
            s.connect(self.soak.path)
        except OSError as e:
            if e.errno in (errno.EAGAIN, errno.EINPROGRESS):
                pass  # Unix connect completes or refuses at once; EAGAIN = backlog full
            else:
                self.soak.note("%s: connect: %s" % (self.name, e))
                s.close()
                return False
        self.sock = s
        self.buf = b""
        self.reading = True
        self.cur = []
        self.sessions.append(self.cur)
        self.connected_at = time.monotonic()
        self.soak.sel.register(s, selectors.EVENT_READ, self)
        self.soak.connects += 1
        return True

    def close(self):
        if self.sock is None:
            return
        if self.reading:
            self.soak.sel.unregister(self.sock)
        self.sock.close()
        self.sock = None

    def send(self, data):
        if self.sock is None:
            return
        try:
            self.sock.sendall(data)
        except (BlockingIOError, BrokenPipeError, ConnectionResetError):
            pass

    def pause_reading(self):
        if self.sock is not None and self.reading:
            self.soak.sel.unregister(self.sock)
            self.reading = False

    def resume_reading(self):
        if self.sock is not None and not self.reading:
            self.soak.sel.register(self.sock, selectors.EVENT_READ, self)
            self.reading = True

    # --- input ---
    def on_readable(self):
        try:
            data = self.sock.recv(262144)
        except (BlockingIOError, InterruptedError):
            return
        except ConnectionResetError:
            data = b""
        if not data:
            self.on_eof()
            return
        self.buf += data
        lines = self.buf.split(b"\n")
        self.buf = lines.pop()
        # ref0: the daemon's wait for a CPU so far, once per read, for each HEADING in it
        self.read_wait = self.soak.daemon_wait_s() if self.name == "ref0" else None
        for line in lines:
            self.on_line(line)

    def on_eof(self):
        self.dropped += 1
        self.close()
        self.soak.on_dropped(self)

    def on_line(self, line):
        try:
            obj = json.loads(line)
        except ValueError:
            self.soak.fail("%s: the daemon sent a line that is not JSON: %r" % (self.name, line[:120]))
            return
        cls = obj.get("class") if isinstance(obj, dict) else None
        if cls is None:
            self.soak.fail("%s: object without a class: %r" % (self.name, line[:120]))
            return
        if self.role == "poller":
            self.replies_got += 1
        if cls == "HEADING":
            t = obj.get("t")
            if not isinstance(t, (int, float)):
                self.soak.fail("%s: HEADING without a numeric t: %r" % (self.name, line[:120]))
                return
            if self.cur is not None:
                self.cur.append(t)
                if self.read_wait is not None and len(self.sessions) == 1:
                    self.waits.append(self.read_wait)
            self.headings += 1
        elif cls == "ERROR":
            self.errors_got += 1
        elif cls == "STATUS":
            if self.name == "ref0":
                self.status_marks.append((self.headings, obj["gates"]["samples"], obj["sample_ticks_missed"],
                                          obj["uptime_s"], self.soak.daemon_wait_s()))
            self.soak.last_status = obj


class Soak:
    def __init__(self, path, seconds, nclients, seed, max_line_bytes, pid=None):
        self.path = path
        self.pid = pid
        self.seconds = seconds
        self.rng = random.Random(seed)
        self.sel = selectors.DefaultSelector()
        self.timers = []
        self.seq = 0
        self.failures = []
        self.notes = []
        self.connects = 0
        self.expected_drops = 0
        self.unexpected_drops = 0
        self.last_status = None
        self.max_line_bytes = max_line_bytes
        self.clients = []
        counts = [("reference", 2), ("malformed", 8), ("staller", 5), ("dropper", 5), ("poller", 5),
                  ("rude", 5)]
        fixed = sum(n for _, n in counts)
        counts.insert(1, ("churner", max(1, nclients - fixed)))
        for role, n in counts:
            for i in range(n):
                name = "ref%d" % i if role == "reference" else "%s%d" % (role, i)
                self.clients.append(Client(self, name, role))

    def daemon_wait_s(self):
        """Seconds the daemon's main thread (its event loop) has spent runnable but not
        running: /proc/PID/schedstat's second field (ns)."""
        if not self.pid:
            return None
        with open("/proc/%d/schedstat" % self.pid) as f:
            return int(f.read().split()[1]) * 1e-9

    def note(self, text):
        self.notes.append(text)

    def fail(self, text):
        if len(self.failures) < 50:
            self.failures.append(text)

    def at(self, delay, fn, *args):
        self.seq += 1
        heapq.heappush(self.timers, (time.monotonic() + delay, self.seq, fn, args))

    # --- behaviours ---
    def start_watching(self, c):
        if not c.connect():
            self.at(0.2, self.start_watching, c)
            return
        c.send(b'{"cmd":"watch"}\n')
        if c.role == "reference":
            if c.name == "ref0":
                self.at(2.0, self.ref_status, c)
            return
        if c.role in ("churner", "malformed"):
            stay = self.rng.uniform(0.5, 4.0)
            self.at(stay, self.leave, c)
            if c.role == "malformed":
                self.at(self.rng.uniform(0.05, stay * 0.8), self.send_bad, c, len(c.sessions))
        elif c.role == "staller":
            self.at(self.rng.uniform(0.3, 1.0), self.stall, c, self.rng.uniform(0.2, 0.5), len(c.sessions))
        elif c.role == "dropper":
            self.at(self.rng.uniform(0.3, 1.0), self.stall, c, 8.0, len(c.sessions))

    def ref_status(self, c):
        if c.sock is None:
            return
        c.send(b'{"cmd":"status"}\n')
        self.at(2.0, self.ref_status, c)

    def send_bad(self, c, session):
        if c.sock is None or session != len(c.sessions) or getattr(c, "leaving", False):
            return
        if self.rng.random() < 0.15:
            line = b'{"cmd":"watch","pad":"' + b"x" * (self.max_line_bytes + 100) + b'"}\n'
        else:
            line = self.rng.choice(BAD_LINES)
        c.errors_expected += 1
        c.send(line)
        self.at(self.rng.uniform(0.1, 0.6), self.send_bad, c, session)

    def leave(self, c, waited=0):
        if c.sock is None:
            return
        # Wait for the ERROR replies to the bad lines already sent (at most 1 s).
        c.leaving = True
        if c.errors_got < c.errors_expected and waited < 20:
            self.at(0.05, self.leave, c, waited + 1)
            return
        c.leaving = False
        if self.rng.random() < 0.5:
            c.send(b'{"cmd":"watch","enable":false}\n')
            # Politely: keep reading what is already on its way, then close.
            self.at(0.05, self.close_and_return, c)
        else:
            self.close_and_return(c)

    def close_and_return(self, c):
        c.close()
        self.at(self.rng.uniform(0.0, 1.0), self.start_watching, c)

    def stall(self, c, duration, session):
        if c.sock is None or session != len(c.sessions):
            return
        c.pause_reading()
        self.at(duration, self.unstall, c, session)

    def unstall(self, c, session):
        if c.sock is None or session != len(c.sessions):
            return
        c.resume_reading()
        if c.role == "staller":
            self.at(self.rng.uniform(0.5, 2.0), self.stall, c, self.rng.uniform(0.2, 0.5), session)
        else:
            # A dropper that was not dropped after 8 s of not reading: the daemon is holding
            # its backlog somewhere. Read what is there; the EOF check below decides.
            self.at(1.0, self.dropper_verdict, c, session)

    def dropper_verdict(self, c, session):
        if c.sock is not None and session == len(c.sessions):
            self.fail("%s: not dropped after 8 s without reading at 1 message per sample" % c.name)
            c.close()
            self.at(0.5, self.start_watching, c)

    def on_dropped(self, c):
        if c.role == "dropper":
            self.expected_drops += 1
            self.at(self.rng.uniform(0.1, 1.0), self.start_watching, c)
        elif c.role == "rude":
            self.at(0.1, self.rude, c, len(c.sessions))
        elif c.role == "poller":
            self.fail("%s: connection closed by the daemon" % c.name)
            self.at(0.5, self.poll_start, c)
        else:
            self.unexpected_drops += 1
            self.fail("%s (%s): dropped by the daemon after %.2f s" %
                      (c.name, c.role, time.monotonic() - c.connected_at))
            if c.role != "reference":
                self.at(0.5, self.start_watching, c)

    def poll_start(self, c):
        if not c.connect():
            self.at(0.2, self.poll_start, c)
            return
        c.polls_left = self.rng.randint(5, 40)
        self.at(0.1, self.poll_once, c)

    def poll_once(self, c):
        if c.sock is None:
            return
        if c.polls_left <= 0:
            c.close()
            self.at(self.rng.uniform(0.0, 0.5), self.poll_start, c)
            return
        c.polls_left -= 1
        c.replies_expected += 1
        c.send(self.rng.choice([b'{"cmd":"poll"}\n', b'{"cmd":"status"}\n', b'{"cmd":"version"}\n']))
        self.at(0.1, self.poll_once, c)

    def rude(self, c, session=None):
        if session is not None and session != len(c.sessions):
            return
        c.close()
        kind = self.rng.randrange(4)
        if not c.connect():
            self.at(0.2, self.rude, c)
            return
        if kind == 0:
            c.close()
        elif kind == 1:
            c.send(b'{"cmd":"wat')
            c.close()
        elif kind == 2:
            c.send(b'{"cmd":"watch"}\n')
            try:
                c.sock.shutdown(socket.SHUT_WR)
            except OSError:
                pass
            # keep reading until we close it ourselves
            self.at(self.rng.uniform(0.2, 1.0), self.rude, c, len(c.sessions))
            return
        else:
            c.pause_reading()  # idle, reads nothing, asks nothing
            self.at(self.rng.uniform(0.5, 3.0), self.rude, c, len(c.sessions))
            return
        self.at(self.rng.uniform(0.05, 0.5), self.rude, c)

    # --- the run ---
    def run(self):
        refs = [c for c in self.clients if c.role == "reference"]
        for c in refs:
            self.start_watching(c)
        # The references must be streaming before anyone else connects, so every verified
        # session starts inside the references' record.
        deadline = time.monotonic() + 5.0
        while any(len(c.cur or []) == 0 for c in refs) and time.monotonic() < deadline:
            self.step(0.05)
        if any(len(c.cur or []) == 0 for c in refs):
            self.fail("the references received no HEADING within 5 s")
            return
        for c in self.clients:
            if c.role in ("churner", "malformed", "staller", "dropper"):
                self.at(self.rng.uniform(0.0, 1.0), self.start_watching, c)
            elif c.role == "poller":
                self.at(self.rng.uniform(0.0, 1.0), self.poll_start, c)
            elif c.role == "rude":
                self.at(self.rng.uniform(0.0, 1.0), self.rude, c)
        end = time.monotonic() + self.seconds
        while time.monotonic() < end:
            self.step(min(0.05, max(0.0, end - time.monotonic())))
        # Wind down: everyone but the references leaves; then the references read on for
        # 0.5 s more so every verified session ends inside their record.
        self.timers = []
        for c in self.clients:
            if c.role != "reference":
                c.close()
        refs[0].send(b'{"cmd":"status"}\n')
        stop = time.monotonic() + 0.5
        while time.monotonic() < stop:
            self.step(0.05)
        for c in refs:
            c.close()

    def step(self, timeout):
        now = time.monotonic()
        if self.timers:
            timeout = max(0.0, min(timeout, self.timers[0][0] - now))
        for key, _ in self.sel.select(timeout):
            c = key.data
            if c.sock is not None and c.reading:
                c.on_readable()
        now = time.monotonic()
        while self.timers and self.timers[0][0] <= now:
            _, _, fn, args = heapq.heappop(self.timers)
            fn(*args)

    # --- verdict ---
    def verify(self):
        ref = self.clients[0].sessions[0]
        ref1 = self.clients[1].sessions[0]
        for i in range(1, len(ref)):
            if not ref[i] > ref[i - 1]:
                self.fail("ref0: t not increasing at %d: %r then %r" % (i, ref[i - 1], ref[i]))
                break
        max_gap = max((ref[i] - ref[i - 1] for i in range(1, len(ref))), default=0.0)
        # Each step less the daemon's wait for a CPU around it (read when the HEADINGs two
        # before to two after arrived: one read may carry several).
        waits = self.clients[0].waits
        gap_less_wait = None
        if self.pid and len(waits) == len(ref):
            gap_less_wait = max((ref[i] - ref[i - 1] - (waits[min(i + 2, len(ref) - 1)] - waits[max(i - 3, 0)])
                                 for i in range(1, len(ref))), default=0.0)
        index = {t: i for i, t in enumerate(ref)}
        # ref0's completeness against the daemon's own sample counter.
        marks = self.clients[0].status_marks
        for (h0, s0, *_), (h1, s1, *_) in zip(marks, marks[1:]):
            if h1 - h0 != s1 - s0:
                self.fail("ref0: %d HEADINGs between two STATUS replies, but gates.samples grew by %d"
                          % (h1 - h0, s1 - s0))
        if len(marks) < 2:
            self.fail("ref0: fewer than two STATUS replies (%d)" % len(marks))
        verified_sessions = 0
        verified_messages = 0
        for c in self.clients:
            if c.role not in ("reference", "churner", "malformed", "staller", "dropper"):
                continue
            for n, s in enumerate(c.sessions):
                if c is self.clients[0] or not s:
                    continue
                i = index.get(s[0])
                if i is None:
                    self.fail("%s session %d: first t %r is not in the reference's record" % (c.name, n, s[0]))
                    continue
                if ref[i:i + len(s)] != s:
                    k = next((j for j in range(len(s)) if i + j >= len(ref) or ref[i + j] != s[j]), len(s))
                    self.fail("%s session %d: %d messages, differs from the reference at message %d "
                              "(got %r, reference %r)" % (c.name, n, len(s), k, s[k] if k < len(s) else None,
                                                          ref[i + k] if i + k < len(ref) else None))
                    continue
                verified_sessions += 1
                verified_messages += len(s)
        for c in self.clients:
            # The wind-down may cut one reply on its way.
            if c.role == "malformed" and not 0 <= c.errors_expected - c.errors_got <= 1:
                self.fail("%s: sent %d bad lines, got %d ERROR replies" % (c.name, c.errors_expected, c.errors_got))
            if c.role == "poller" and not 0 <= c.replies_expected + len(c.sessions) - c.replies_got <= 1:
                self.fail("%s: %d requests in %d sessions (each opens with VERSION), %d replies"
                          % (c.name, c.replies_expected, len(c.sessions), c.replies_got))
        pollers = [c for c in self.clients if c.role == "poller"]
        if sum(c.replies_expected for c in pollers) == 0:
            self.fail("pollers sent nothing")
        if self.expected_drops == 0:
            self.fail("no dropper was ever dropped: slow readers are not bounded")
        return {
            "reference_messages": len(ref),
            "reference1_messages": len(ref1),
            "reference_span_s": (ref[-1] - ref[0]) if ref else 0.0,
            "reference_rate_hz": (len(ref) - 1) / (ref[-1] - ref[0]) if len(ref) > 1 else 0.0,
            "reference_max_gap_s": max_gap,
            "reference_max_gap_less_wait_s": gap_less_wait,
            "status_marks": len(marks),
            # the daemon's own accounting between ref0's first and last STATUS
            "status_span_s": marks[-1][3] - marks[0][3] if len(marks) > 1 else 0.0,
            "status_samples": marks[-1][1] - marks[0][1] if len(marks) > 1 else 0,
            "status_ticks_missed": marks[-1][2] - marks[0][2] if len(marks) > 1 else 0,
            "daemon_wait_s": marks[-1][4] - marks[0][4] if len(marks) > 1 and self.pid else None,
            "verified_sessions": verified_sessions,
            "verified_messages": verified_messages,
            "connects": self.connects,
            "bad_lines": sum(c.errors_expected for c in self.clients),
            "error_replies": sum(c.errors_got for c in self.clients),
            "expected_drops": self.expected_drops,
            "unexpected_drops": self.unexpected_drops,
            "poll_requests": sum(c.replies_expected for c in pollers),
            "poll_replies": sum(c.replies_got for c in pollers),
            "last_status": self.last_status,
            "failures": self.failures,
            "notes": self.notes,
        }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--socket", required=True)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-line-bytes", type=int, default=4096)
    ap.add_argument("--pid", type=int, help="the daemon's pid: report its wait for a CPU")
    args = ap.parse_args()
    soak = Soak(args.socket, args.seconds, args.clients, args.seed, args.max_line_bytes, args.pid)
    soak.run()
    summary = soak.verify()
    json.dump(summary, sys.stdout, indent=1)
    sys.stdout.write("\n")
    for f in soak.failures:
        sys.stderr.write("FAIL: %s\n" % f)
    return 1 if soak.failures else 0


if __name__ == "__main__":
    sys.exit(main())
