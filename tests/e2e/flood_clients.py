#!/usr/bin/env python3
"""A request flood against a running daemon, measured by a watcher on the same loop.

usage: flood_clients.py SOCKET RATE_HZ CLIENTS REQUESTS SECONDS [DAEMON_PID]

One watcher sends {"cmd":"watch"}; after 1 s, CLIENTS clients each send REQUESTS
{"cmd":"status"} in one write ("at once"), read all their replies, and do it again until
SECONDS have passed (then each finishes the round it is in). The watcher's headings are counted over the flood (from its first write to its last
reply) against RATE_HZ x that span, and the largest step in their utime (the daemon's
publish time) is taken. Prints one JSON line: received, expected, share, max_gap_ms, replies,
replies_expected, flood_s.

With DAEMON_PID, also what the scheduler did to the daemon over the same span:
daemon_wait_s, the time its loop thread was runnable but waiting for a CPU
(/proc/PID/schedstat, second field, ns), and from a status request on a connection of its
the watcher's connection, sent just before and just after the flood: samples (gates.samples growth) and ticks_missed
(sample_ticks_missed growth: timer expirations the loop read late, counted by the daemon)
and between_status, the HEADINGs the watcher got between those two STATUS replies;
max_gap_less_wait_ms, the largest utime step less the daemon's wait for a CPU around it.
Bounded: gives up after 60 s."""
import json
import selectors
import socket
import sys
import time

path, rate, n_clients, n_req, seconds = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
daemon_pid = int(sys.argv[6]) if len(sys.argv) > 6 else None
sel = selectors.DefaultSelector()
deadline = time.monotonic() + 60.0


def connect():
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    s.setblocking(False)
    return s


watcher = connect()
watcher.sendall(b'{"cmd":"watch"}\n')
sel.register(watcher, selectors.EVENT_READ, "w")
wbuf = b""
headings = []  # (receive time, utime, the daemon's CPU wait so far when it was read)
flood = []
counts = []  # (gates.samples, sample_ticks_missed, HEADINGs before it) per STATUS on the watcher
burst = b'{"cmd":"status"}\n' * n_req


def runqueue_wait_s():
    """The daemon's main thread (its event loop): seconds spent runnable, not running."""
    with open("/proc/%d/schedstat" % daemon_pid) as f:
        return int(f.read().split()[1]) * 1e-9


def take_lines(buf, chunk):
    buf += chunk
    *lines, rest = buf.split(b"\n")
    return lines, rest


start = time.monotonic()
flood_start = flood_end = None
clients = {}
while time.monotonic() < deadline:
    now = time.monotonic()
    if flood_start is None and now - start >= 1.0:
        if daemon_pid:
            watcher.sendall(b'{"cmd":"status"}\n')
            wait_start = runqueue_wait_s()
        flood_start = time.monotonic()
        for i in range(n_clients):
            c = connect()
            clients[c] = {"buf": b"", "got": 0, "sent": n_req, "greeted": False, "out": burst, "done": False}
            sel.register(c, selectors.EVENT_READ | selectors.EVENT_WRITE, "c")
    if flood_start is not None and clients and all(st["done"] for st in clients.values()):
        flood_end = time.monotonic()
        if daemon_pid:
            wait_end = runqueue_wait_s()
            watcher.sendall(b'{"cmd":"status"}\n')
        break
    for key, ev in sel.select(0.05):
        s = key.fileobj
        if key.data == "w":
            chunk = s.recv(65536)
            if not chunk:
                print(json.dumps({"error": "the watcher was closed"}))
                sys.exit(1)
            lines, wbuf = take_lines(wbuf, chunk)
            t = time.monotonic()
            w = runqueue_wait_s() if daemon_pid else 0.0
            for line in lines:
                obj = json.loads(line)
                if obj.get("class") == "HEADING":
                    headings.append((t, obj["utime"], w))
                elif obj.get("class") == "STATUS":
                    counts.append((obj["gates"]["samples"], obj["sample_ticks_missed"], len(headings)))
            continue
        st = clients[s]
        if ev & selectors.EVENT_WRITE and st["out"]:
            try:
                n = s.send(st["out"])
                st["out"] = st["out"][n:]
            except BlockingIOError:
                pass
            if not st["out"]:
                sel.modify(s, selectors.EVENT_READ, "c")
        if ev & selectors.EVENT_READ:
            chunk = s.recv(65536)
            if not chunk:
                print(json.dumps({"error": "a flooding client was closed"}))
                sys.exit(1)
            lines, st["buf"] = take_lines(st["buf"], chunk)
            for line in lines:
                cls = json.loads(line).get("class")
                if cls == "VERSION" and not st["greeted"]:
                    st["greeted"] = True
                    continue
                if cls != "STATUS":
                    print(json.dumps({"error": "a flooding client got " + line.decode()[:200]}))
                    sys.exit(1)
                st["got"] += 1
                if st["got"] == st["sent"]:
                    if time.monotonic() - flood_start < seconds:
                        st["out"] = burst
                        st["sent"] += n_req
                        sel.modify(s, selectors.EVENT_READ | selectors.EVENT_WRITE, "c")
                    else:
                        st["done"] = True
if flood_end is None:
    print(json.dumps({"error": "the flood did not finish within 60 s"}))
    sys.exit(1)
while daemon_pid and len(counts) < 2 and time.monotonic() < deadline:
    if sel.select(0.05):
        lines, wbuf = take_lines(wbuf, watcher.recv(65536))
        for line in lines:
            obj = json.loads(line)
            if obj.get("class") == "HEADING":
                headings.append((time.monotonic(), obj["utime"], 0.0))
            elif obj.get("class") == "STATUS":
                counts.append((obj["gates"]["samples"], obj["sample_ticks_missed"], len(headings)))
inside = [h for h in headings if flood_start <= h[0] <= flood_end]
during = [u for _, u, _ in inside]
gaps = [b - a for a, b in zip(during, during[1:])]
# Each step less the daemon's wait for a CPU around it: read when the headings two before
# to two after arrived (the watcher reads in batches, so one read time may stand for
# several headings).
excused = [gaps[j] / 1e6 - (inside[min(j + 3, len(inside) - 1)][2] - inside[max(j - 2, 0)][2])
           for j in range(len(gaps))]
span = flood_end - flood_start
expected = rate * span
extra = {}
if daemon_pid:
    if len(counts) < 2:
        print(json.dumps({"error": "no STATUS reply on the watcher"}))
        sys.exit(1)
    extra = {"daemon_wait_s": round(wait_end - wait_start, 4),
             "max_gap_less_wait_ms": round(max(excused) * 1000.0, 1) if excused else None, "samples": counts[1][0] - counts[0][0],
             "ticks_missed": counts[1][1] - counts[0][1],
             "between_status": counts[1][2] - counts[0][2]}
print(json.dumps(dict({
    "received": len(during), "expected": round(expected, 1), "share": round(len(during) / expected, 4),
    "max_gap_ms": round(max(gaps) / 1000.0, 1) if gaps else None,
    "replies": sum(st["got"] for st in clients.values()), "replies_expected": sum(st["sent"] for st in clients.values()),
    "flood_s": round(span, 3)}, **extra)))
