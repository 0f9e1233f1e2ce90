#!/usr/bin/env python3
"""Example Python subscriber for headingd's LCM messages: one JSON object per message.

    pip install lcm            # the transport (PyPI package `lcm`, tested with 1.5.3)
    tools/examples/subscribe_heading.py [--url URL] [--channel HEADING] [--type heading|raw]
                               [--count N] [--timeout S]

The message classes come from the generated binding shipped in tools/bindings/lcm/python
(or any `headingd` package already importable, e.g. an installed copy). NaN ("no [location]"
for heading_true/heading_grid/declination/convergence, no temperature sensor) prints as null so
every line is strict JSON. --count N exits after N messages (0 = until interrupted);
--timeout S exits with status 1 when S seconds pass before --count messages arrived.
The URL defaults to $LCM_DEFAULT_URL, else headingd's udpm://239.255.76.67:7667?ttl=0.
"""
import argparse
import json
import math
import os
import sys
import time

sys.dont_write_bytecode = True  # keep the shipped binding directory free of __pycache__

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
REJECT_NAMES = ["field", "dip", "gravity", "rate", "disruptor", "saturated", "holdoff",
                "sensor", "uncalibrated", "tilt", "calibration", "yaw"]


def import_bindings():
    try:
        import headingd  # noqa: F401  (an installed copy wins)
    except ImportError:
        here = os.path.dirname(os.path.abspath(__file__))
        for candidate in (os.path.join(here, "..", "bindings", "lcm", "python"),
                          "/usr/share/headingd/lcm/python"):
            if os.path.isdir(os.path.join(candidate, "headingd")):
                sys.path.insert(0, candidate)
                break
        import headingd  # noqa: F401
    return sys.modules["headingd"]


def number(v):
    return v if math.isfinite(v) else None


def heading_dict(m):
    return {
        "utime": m.utime,
        "heading_mag": number(m.heading_mag),
        "heading_true": number(m.heading_true),
        "heading_grid": number(m.heading_grid),
        "declination": number(m.declination),
        "convergence": number(m.convergence),
        "pitch": number(m.pitch),
        "roll": number(m.roll),
        "field": number(m.field),
        "dip": number(m.dip),
        "valid": bool(m.valid),
        "reject": m.reject,
        "reject_names": [n for i, n in enumerate(REJECT_NAMES) if m.reject & (1 << i)],
        "age_us": m.age_us,
    }


def raw_dict(m):
    return {
        "utime": m.utime,
        "accel_mps2": [number(v) for v in m.accel_mps2],
        "mag_ut": [number(v) for v in m.mag_ut],
        "accel_raw": list(m.accel_raw),
        "mag_raw": list(m.mag_raw),
        "temperature_c": number(m.temperature_c),
        "saturated": m.saturated,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default=os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL)
    ap.add_argument("--channel", default=None, help="default HEADING (HEADING_RAW with --type raw)")
    ap.add_argument("--type", choices=["heading", "raw"], default="heading")
    ap.add_argument("--count", type=int, default=0, help="exit after N messages (0 = never)")
    ap.add_argument("--timeout", type=float, default=0.0, help="give up after S seconds (0 = never)")
    args = ap.parse_args()
    channel = args.channel or ("HEADING_RAW" if args.type == "raw" else "HEADING")

    try:
        import lcm
        lcm.LCM  # an lcm/ directory of .lcm files in the cwd imports as an empty package
    except (ImportError, AttributeError):
        sys.exit("subscribe_heading.py: the `lcm` module is missing: pip install lcm")
    headingd = import_bindings()
    msg_type, to_dict = ((headingd.raw_sample_t, raw_dict) if args.type == "raw"
                         else (headingd.heading_t, heading_dict))

    try:
        lc = lcm.LCM(args.url)
    except Exception as exc:  # LCM raises RuntimeError when lcm_create fails
        sys.exit(f"subscribe_heading.py: cannot open LCM at {args.url}: {exc} (for udpm: is there "
                 "a multicast route? `ip route add 224.0.0.0/4 dev lo` for local use)")

    received = 0

    def on_message(chan, data):
        nonlocal received
        try:
            m = msg_type.decode(data)
        except ValueError:
            print(f"subscribe_heading.py: {chan}: not a headingd.{args.type} message", file=sys.stderr)
            return
        received += 1
        out = {"channel": chan}
        out.update(to_dict(m))
        print(json.dumps(out, allow_nan=False), flush=True)

    lc.subscribe(channel, on_message)
    deadline = time.monotonic() + args.timeout if args.timeout > 0 else None
    try:
        while args.count == 0 or received < args.count:
            wait_ms = 500
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    print(f"subscribe_heading.py: timeout after {args.timeout:g} s with {received} "
                          f"of {args.count} messages", file=sys.stderr)
                    return 1
                wait_ms = min(wait_ms, int(left * 1000) + 1)
            lc.handle_timeout(wait_ms)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
