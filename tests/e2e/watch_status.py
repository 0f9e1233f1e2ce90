#!/usr/bin/env python3
"""watch_status: a watcher that also asks for STATUS every --every-s (0.1 s) on the same
connection and writes every line it receives, in order, to stdout (JSON lines: HEADING and
STATUS interleaved as the daemon sent them). The STATUS lines carry the daemon's own tick
accounting (uptime_s, sample_ticks_missed, gates.samples) at their place in the stream, so
a check can tell ticks the loop missed (the machine did not run it) from ticks it served
without publishing (tests/e2e/e2e_check.py fault and steps). It may be started before the
daemon: it connects as soon as the socket accepts (within SECONDS), so a loaded machine's
slow Python start-up does not cost the stream's first second. Ends when the daemon closes
the connection or after SECONDS. Standard library only.
usage: watch_status.py SOCKET SECONDS"""
import socket
import sys
import time

path, seconds = sys.argv[1], float(sys.argv[2])
every_s = 0.1
end = time.monotonic() + seconds
while True:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(path)
        break
    except (FileNotFoundError, ConnectionRefusedError):
        s.close()
        if time.monotonic() > end:
            sys.exit("watch_status: no daemon at %s within %g s" % (path, seconds))
        time.sleep(0.005)
s.settimeout(0.02)
s.sendall(b'{"cmd":"watch"}\n')
next_status = time.monotonic()
out = sys.stdout.buffer
while time.monotonic() < end:
    if time.monotonic() >= next_status:
        try:
            s.sendall(b'{"cmd":"status"}\n')
        except OSError:
            break
        next_status += every_s
    try:
        data = s.recv(262144)
    except socket.timeout:
        continue
    except OSError:
        break
    if not data:
        break
    out.write(data)
out.flush()
