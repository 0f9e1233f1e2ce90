#!/usr/bin/env python3
"""lcmlog_check: the ground-truth side of test_lcm_log.sh, from PyPI's lcm (its own event-log
reader, lcm.EventLog, and the generated Python types), independent of headingd's C reader.

  to-csv LOG CHANNEL OUT.csv        the raw_sample_t events on CHANNEL as a raw CSV, every
                                    double printed with repr (round-trips exactly), t = utime/1e6
  offsets LOG                       one line per event: byte offset, channel (from the file
                                    format's headers: sync word, eventnum, timestamp, lengths)
  same-json A B TOL                 two JSON files (one document, or one value per line) equal, numbers within TOL
                                    (relative above 1); keys naming files or times (SKIPPED_KEYS) are left out
  heading-log OUT.lcmlog RAWLOG RAWCHANNEL REPLAY.jsonl CHANNEL TOL [from-csv]
                                    OUT's heading_t events: one per replayed sample, utime and event
                                    timestamp those of the raw sample, values those of the JSON lines
                                    (from-csv: a replay of the CSV, whose t is both times: the event
                                    timestamp is then the raw sample's utime too)
"""
import json
import math
import struct
import sys

import lcm
from headingd import heading_t, raw_sample_t


def events(path):
    log = lcm.EventLog(path, "r")
    for ev in log:
        yield ev
    log.close()


def to_csv(path, channel, out):
    n = 0
    with open(out, "w") as f:
        f.write("t,ax,ay,az,mx,my,mz\n")
        for ev in events(path):
            if ev.channel != channel:
                continue
            m = raw_sample_t.decode(ev.data)
            f.write(",".join(repr(v) for v in [m.utime / 1e6] + list(m.accel_mps2) + list(m.mag_ut)) + "\n")
            n += 1
    print("to-csv: %d raw samples" % n)
    return 0 if n > 0 else 1


def offsets(path):
    data = open(path, "rb").read()
    pos = 0
    while pos + 28 <= len(data):
        sync, _num, _ts, clen, dlen = struct.unpack(">IqqII", data[pos:pos + 28])
        if sync != 0xEDA1DA01:
            raise SystemExit("offsets: no sync word at byte %d" % pos)
        print(pos, data[pos + 28:pos + 28 + clen].decode())
        pos += 28 + clen + dlen
    return 0


# A fit report's file names, a calibration file's creation time and its input's name.
SKIPPED_KEYS = {"written", "output", "created", "created_at", "source", "input"}


def close(a, b, tol):
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        return a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return abs(a - b) <= tol * max(1.0, abs(a))
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, dict):
        ka = set(a) - SKIPPED_KEYS
        return isinstance(b, dict) and ka == set(b) - SKIPPED_KEYS and all(close(a[k], b[k], tol) for k in ka)
    return a == b


def json_values(path):
    """One JSON document (a calibration file) or one value per line (JSON lines)."""
    text = open(path).read()
    try:
        return [json.loads(text)]
    except ValueError:
        return [json.loads(line) for line in text.splitlines() if line.strip()]


def same_json(pa, pb, tol):
    la, lb = json_values(pa), json_values(pb)
    if len(la) != len(lb) or not la:
        print("same-json: %d vs %d values" % (len(la), len(lb)))
        return 1
    for i, (a, b) in enumerate(zip(la, lb)):
        if not close(a, b, tol):
            print("same-json: value %d differs:\n  %s\n  %s" % (i, a, b))
            return 1
    print("same-json: %d values agree within %g" % (len(la), tol))
    return 0


def heading_log(out, rawlog, rawchannel, replay, channel, tol, from_csv=False):
    raw = [(ev.timestamp, raw_sample_t.decode(ev.data).utime) for ev in events(rawlog) if ev.channel == rawchannel]
    if from_csv:
        raw = [(utime, utime) for _, utime in raw]
    lines = [json.loads(line) for line in open(replay) if line.strip()]
    got = [ev for ev in events(out)]
    if len(got) != len(lines) or len(got) != len(raw):
        print("heading-log: %d events, %d replayed samples, %d raw samples" % (len(got), len(lines), len(raw)))
        return 1
    for i, (ev, line, (ts, utime)) in enumerate(zip(got, lines, raw)):
        m = heading_t.decode(ev.data)
        if ev.channel != channel or ev.timestamp != ts or m.utime != utime:
            print("heading-log: event %d: channel %s timestamp %d utime %d, expected %s %d %d"
                  % (i, ev.channel, ev.timestamp, m.utime, channel, ts, utime))
            return 1
        for key in ("heading_mag", "pitch", "roll", "field", "dip"):
            want = line[key] if line[key] is not None else float("nan")
            if not close(getattr(m, key), want, tol):
                print("heading-log: event %d: %s %r, replay says %r" % (i, key, getattr(m, key), want))
                return 1
        if bool(m.valid) != line["valid"]:
            print("heading-log: event %d: valid %s, replay says %s" % (i, m.valid, line["valid"]))
            return 1
    print("heading-log: %d heading_t events with the raw samples' times and the replay's values" % len(got))
    return 0


def main(argv):
    cmd = argv[1]
    if cmd == "to-csv":
        return to_csv(argv[2], argv[3], argv[4])
    if cmd == "offsets":
        return offsets(argv[2])
    if cmd == "same-json":
        return same_json(argv[2], argv[3], float(argv[4]))
    if cmd == "heading-log":
        return heading_log(argv[2], argv[3], argv[4], argv[5], argv[6], float(argv[7]),
                           len(argv) > 8 and argv[8] == "from-csv")
    raise SystemExit("unknown command " + cmd)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
