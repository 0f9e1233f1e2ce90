#!/usr/bin/env python3
"""Client-side checks for the recalibration tests (standard library only).

  heading_check.py live SOCKET SECONDS         live HEADING vs the simulator's truth (RAW objects)
  heading_check.py replay REPLAY.jsonl         `headingd replay` output (with true_* columns) vs truth
  heading_check.py request SOCKET JSON         send one command, print the first CALIBRATE/ERROR reply
  heading_check.py start-cancel SOCKET         start a calibration, then cancel it

Error statistics are of the systematic error: the per-sample error averaged over windows of
WINDOW consecutive samples (100 = 1 s at the tests' 100 Hz: the heading engine's "1-s mean"
target; counted in samples, not wall time, so a scheduling stall on a loaded machine cannot
leave a window with a handful of noisy samples), printed as one JSON object:
{"samples": n, "valid_share": x, "rms_deg": .., "p95_deg": .., "max_deg": ..} (live adds
"pose_spread_deg": the range of the scored samples' true pitch and roll).
"""
import json
import math
import socket
import sys
import time


def angle_diff(a, b):
    d = (a - b) % 360.0
    return d - 360.0 if d > 180.0 else d


WINDOW = 100


def windows_of(errors):
    return [errors[i:i + WINDOW] for i in range(0, len(errors) - WINDOW + 1, WINDOW)]


def stats(errors, samples, valid):
    means = [sum(w) / len(w) for w in windows_of(errors)]
    if not means:
        return {"samples": samples, "valid_share": 0.0, "rms_deg": None, "p95_deg": None, "max_deg": None}
    absmeans = sorted(abs(m) for m in means)
    p95 = absmeans[min(len(absmeans) - 1, int(math.ceil(0.95 * len(absmeans))) - 1)]
    return {
        "samples": samples,
        "windows": len(means),
        "valid_share": valid / samples if samples else 0.0,
        "rms_deg": math.sqrt(sum(m * m for m in means) / len(means)),
        "p95_deg": p95,
        "max_deg": absmeans[-1],
    }


class Client:
    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.settimeout(10)
        self.sock.connect(path)
        self.buf = b""
        greeting = self.receive()
        assert greeting.get("class") == "VERSION", greeting

    def send(self, obj):
        self.sock.sendall((json.dumps(obj) + "\n").encode())

    def receive(self):
        while b"\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise EOFError("headingd closed the connection")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def request(self, obj):
        """Send a command; return its reply (progress pushes carry action "progress")."""
        self.send(obj)
        while True:
            msg = self.receive()
            if msg.get("class") == "ERROR":
                return msg
            if msg.get("class") == "CALIBRATE" and msg.get("action") == obj.get("action"):
                return msg


def live(path, seconds, max_tilt_deg=60.0):
    """Pair each HEADING with the RAW object of the same sample (same t; the daemon sends
    HEADING first) and score it against the simulator's truth carried by the RAW object."""
    c = Client(path)
    c.send({"cmd": "watch", "raw": True})
    headings = {}
    errors = []
    samples = valid = 0
    poses = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg = c.receive()
        cls = msg.get("class")
        if cls == "HEADING":
            headings[msg["t"]] = msg
            continue
        if cls != "RAW" or "true_heading_mag" not in msg or msg["t"] not in headings:
            continue
        heading = headings.pop(msg["t"])
        headings.clear()
        samples += 1
        tilted = abs(msg["true_pitch"]) > max_tilt_deg or abs(msg["true_roll"]) > max_tilt_deg
        if heading.get("valid") and heading.get("heading_mag") is not None and not tilted:
            valid += 1
            errors.append(angle_diff(heading["heading_mag"], msg["true_heading_mag"]))
            poses.append((msg["true_pitch"], msg["true_roll"]))
    out = stats(errors, samples, valid)
    # How far the true tilt of the scored samples wandered (0 for a spin at a fixed tilt):
    # the motion scored is the one meant.
    out["pose_spread_deg"] = None
    if poses:
        out["pose_spread_deg"] = max(max(p[i] for p in poses) - min(p[i] for p in poses) for i in (0, 1))
    return out


def replay(path, max_tilt_deg=60.0):
    errors = []
    samples = valid = 0
    with open(path) as f:
        for line in f:
            row = json.loads(line)
            samples += 1
            if abs(row["true_pitch"]) > max_tilt_deg or abs(row["true_roll"]) > max_tilt_deg:
                continue
            if row["heading_mag"] is None or not row["valid"]:
                continue
            valid += 1
            errors.append(angle_diff(row["heading_mag"], row["true_heading_mag"]))
    return stats(errors, samples, valid)


def main(argv):
    if argv[1] == "live":
        print(json.dumps(live(argv[2], float(argv[3]))))
    elif argv[1] == "replay":
        print(json.dumps(replay(argv[2])))
    elif argv[1] == "request":
        print(json.dumps(Client(argv[2]).request(json.loads(argv[3]))))
    elif argv[1] == "start-cancel":
        c = Client(argv[2])
        started = c.request({"cmd": "calibrate", "action": "start", "method": "auto"})
        time.sleep(1.0)
        cancelled = c.request({"cmd": "calibrate", "action": "cancel"})
        after = c.request({"cmd": "calibrate", "action": "progress"})
        print(json.dumps({"started": started, "cancelled": cancelled, "after": after}))
    else:
        raise SystemExit("unknown mode " + argv[1])


if __name__ == "__main__":
    main(sys.argv)
