#!/usr/bin/env python3
"""A request flood against a running daemon, measured by a watcher on the same loop.

usage: flood_clients.py SOCKET RATE_HZ CLIENTS REQUESTS SECONDS

One watcher sends {"cmd":"watch"}; after 1 s, CLIENTS clients each send REQUESTS
{"cmd":"status"} in one write ("at once"), read all their replies, and do it again until
SECONDS have passed (then each finishes the round it is in). The watcher's headings are counted over the flood (from its first write to its last
reply) against RATE_HZ x that span, and the largest step in their utime (the daemon's
publish time) is taken. Prints one JSON line: received, expected, share, max_gap_ms, replies,
replies_expected, flood_s. Bounded: gives up after 60 s."""
import json
import selectors
import socket
import sys
import time

path, rate, n_clients, n_req, seconds = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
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
headings = []  # (receive time, utime)
flood = []
burst = b'{"cmd":"status"}\n' * n_req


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
        flood_start = now
        for i in range(n_clients):
            c = connect()
            clients[c] = {"buf": b"", "got": 0, "sent": n_req, "greeted": False, "out": burst, "done": False}
            sel.register(c, selectors.EVENT_READ | selectors.EVENT_WRITE, "c")
    if flood_start is not None and clients and all(st["done"] for st in clients.values()):
        flood_end = time.monotonic()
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
            for line in lines:
                obj = json.loads(line)
                if obj.get("class") == "HEADING":
                    headings.append((t, obj["utime"]))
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
during = [u for t, u in headings if flood_start <= t <= flood_end]
gaps = [b - a for a, b in zip(during, during[1:])]
span = flood_end - flood_start
expected = rate * span
print(json.dumps({
    "received": len(during), "expected": round(expected, 1), "share": round(len(during) / expected, 4),
    "max_gap_ms": round(max(gaps) / 1000.0, 1) if gaps else None,
    "replies": sum(st["got"] for st in clients.values()), "replies_expected": sum(st["sent"] for st in clients.values()),
    "flood_s": round(span, 3)}))
