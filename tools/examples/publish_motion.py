#!/usr/bin/env python3
"""Example publisher of the robot's odometry for headingd ([motion] channel): what robot code
sends so that headingd can take the robot's own acceleration out of the accelerometer.

    pip install lcm            # the transport (PyPI package `lcm`, tested with 1.5.3)
    tools/examples/publish_motion.py [--url URL] [--channel MOTION] [--rate HZ] [--seconds S]
                            [--speed MPS] [--accel MPS2] [--yaw-rate DPS|nan]

It sends headingd.motion_t at --rate (default 50 Hz) for --seconds: speed = --speed +
--accel * t (m/s along the body's forward axis), yaw rate --yaw-rate (deg/s,
counterclockwise seen from above; nan = unknown). A real robot sends its wheel odometry
instead. On exit it prints {"start": T0, "end": T1, "messages": N} with T0/T1 on
CLOCK_MONOTONIC, the clock of headingd's HEADING "t", so that a test can pick the samples
the reports covered. The URL defaults to $LCM_DEFAULT_URL, else headingd's
udpm://239.255.76.67:7667?ttl=0.
"""
import argparse
import json
import os
import sys
import time

sys.dont_write_bytecode = True  # keep the shipped binding directory free of __pycache__

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"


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


def main():
    ap = argparse.ArgumentParser(description="publish headingd.motion_t (robot odometry)")
    ap.add_argument("--url", default=os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL)
    ap.add_argument("--channel", default="MOTION")
    ap.add_argument("--rate", type=float, default=50.0, help="messages per second")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--speed", type=float, default=0.0, help="speed at the start, m/s")
    ap.add_argument("--accel", type=float, default=0.0, help="change of speed, m/s^2")
    ap.add_argument("--yaw-rate", type=float, default=float("nan"),
                    help="deg/s, counterclockwise seen from above; nan = unknown")
    args = ap.parse_args()
    if not args.rate > 0 or not args.seconds > 0:
        ap.error("--rate and --seconds must be positive")
    try:
        import lcm
    except ImportError:
        sys.exit("publish_motion: the lcm module is missing: pip install lcm")
    headingd = import_bindings()
    try:
        bus = lcm.LCM(args.url)
    except Exception as e:  # lcm raises RuntimeError without a multicast route
        sys.exit(f"publish_motion: cannot open LCM at {args.url}: {e} (no multicast route? "
                 "`ip route add 224.0.0.0/4 dev lo` for local use)")
    msg = headingd.motion_t()
    period = 1.0 / args.rate
    start = time.monotonic()
    sent = 0
    while True:
        now = time.monotonic()
        t = now - start
        if t > args.seconds:
            break
        msg.utime = int(time.time() * 1e6)
        msg.speed_mps = args.speed + args.accel * t
        msg.yaw_rate_dps = args.yaw_rate
        bus.publish(args.channel, msg.encode())
        sent += 1
        time.sleep(max(0.0, start + sent * period - time.monotonic()))
    print(json.dumps({"start": start, "end": time.monotonic(), "messages": sent}))


if __name__ == "__main__":
    main()
