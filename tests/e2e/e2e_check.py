#!/usr/bin/env python3
"""Checks for the daemon end-to-end tests (tests/e2e/test_daemon_*.sh): each subcommand reads
what the clients captured, compares it with the simulator's ground truth or the configured
rate, prints the numbers it judged and exits 1 (with FAIL lines) when a bound is exceeded.

Heading noise model (stated once, used by every bound): the simulator adds white noise of
noise_ut (1 sigma per axis) to the magnetometer; the heading is atan2 of the horizontal
components, so one sample's heading error is noise_ut / B_h radians, B_h = the horizontal
field (20 uT for the default Earth field 20, 0, 45 uT). Accelerometer noise (0.02 m/s^2 ->
0.12 deg of tilt, low-passed, times tan(dip) ~2.25) adds ~0.15 deg in quadrature.
"""
import argparse
import bisect
import csv
import json
import math
import sys

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL: " + msg)


def wrap180(d):
    return (d + 180.0) % 360.0 - 180.0


def heading_sigma_deg(noise_ut, horizontal_ut, accel_noise_mps2=0.02, dip_deg=66.0):
    mag = math.degrees(noise_ut / horizontal_ut)
    tilt = math.degrees(accel_noise_mps2 / 9.80665) * 0.56 * math.tan(math.radians(dip_deg))
    return math.hypot(mag, tilt)


def read_jsonl(path, cls=None):
    out = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            m = json.loads(line)
            if cls is None or m.get("class") == cls:
                out.append(m)
    return out


class Truth:
    """headingd record CSV, looked up by sample time t. The socket prints t with 6 decimals
    (1 us), as the CSV does; a match is the nearest row within 50 us (samples are >= 2.5 ms
    apart), which also takes older captures with 12 significant digits."""

    def __init__(self, path):
        with open(path) as f:
            lines = [l for l in f if not l.startswith("#")]
        rows = sorted((float(r["t"]), (float(r["true_heading_mag"]), float(r["true_pitch"]),
                                       float(r["true_roll"]))) for r in csv.DictReader(lines))
        self.t = [r[0] for r in rows]
        self.v = [r[1] for r in rows]

    def get(self, t):
        i = bisect.bisect_left(self.t, t)
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(self.t) and abs(self.t[j] - t) < 50e-6:
                best = self.v[j]
        return best


def stats(errors):
    n = len(errors)
    mean = sum(errors) / n
    rms = math.sqrt(sum(e * e for e in errors) / n)
    std = math.sqrt(sum((e - mean) ** 2 for e in errors) / max(n - 1, 1))
    return mean, std, rms


def check_noise_stats(label, errors, sigma, bias_allow_deg, min_n):
    """Mean error within 4 sigma/sqrt(N) + bias_allow; sample std between 0.6 and 1.5 x the
    model (a daemon that smoothed, dropped or duplicated samples would show here)."""
    if len(errors) < min_n:
        fail(f"{label}: only {len(errors)} samples, need {min_n}")
        return
    mean, std, rms = stats(errors)
    bound = 4.0 * sigma / math.sqrt(len(errors)) + bias_allow_deg
    print(f"{label}: N={len(errors)} mean error {mean:+.3f} deg (bound {bound:.3f}), "
          f"std {std:.3f} deg (model {sigma:.3f}, allowed {0.6 * sigma:.3f}..{1.5 * sigma:.3f}), "
          f"RMS {rms:.3f}, worst {max(abs(e) for e in errors):.2f}")
    if abs(mean) > bound:
        fail(f"{label}: mean heading error {mean:+.3f} deg exceeds {bound:.3f}")
    if not 0.6 * sigma <= std <= 1.5 * sigma:
        fail(f"{label}: heading scatter {std:.3f} deg is not the noise model's {sigma:.3f} (0.6..1.5x)")
    worst = max(abs(e) for e in errors)
    if worst > 6.0 * sigma + bias_allow_deg:
        fail(f"{label}: a heading is {worst:.2f} deg off (more than 6 sigma)")


def cmd_static(a):
    """Subscriber/watch output (JSON lines with heading_mag) against a fixed true heading."""
    sigma = heading_sigma_deg(a.noise_ut, a.horizontal_ut)
    for path in a.files:
        msgs = read_jsonl(path)
        errs = [wrap180(m["heading_mag"] - a.truth) for m in msgs if m.get("valid")]
        if len(errs) != len(msgs):
            fail(f"{path}: {len(msgs) - len(errs)} of {len(msgs)} headings invalid in a clean static run")
        for key, want in (("pitch", a.pitch), ("roll", a.roll)):
            vals = [m[key] for m in msgs if m.get(key) is not None]
            if vals:
                mean = sum(vals) / len(vals)
                print(f"{path}: mean {key} {mean:+.3f} deg (truth {want:+.3f}, bound 0.3)")
                if abs(mean - want) > 0.3:
                    fail(f"{path}: mean {key} {mean:.3f} deg, truth {want:.3f}")
        check_noise_stats(path, errs, sigma, a.bias_deg, a.min_n)


def join_truth(watch_path, record_path, lcm_paths):
    """(label, [errors]) lists: socket HEADING joined to the recording on t; LCM messages
    joined to the socket HEADING on utime (the daemon stamps both with the same utime)."""
    truth = Truth(record_path)
    heads = [m for m in read_jsonl(watch_path, "HEADING") if m.get("valid")]
    by_utime = {m["utime"]: m for m in heads}
    out = []
    errs = []
    for m in heads:
        tr = truth.get(m["t"])
        if tr is not None:
            errs.append(wrap180(m["heading_mag"] - tr[0]))
    out.append((watch_path, errs))
    for p in lcm_paths:
        errs = []
        unmatched = 0
        for m in read_jsonl(p):
            h = by_utime.get(m["utime"])
            if h is None:
                unmatched += 1
                continue
            if abs(wrap180(m["heading_mag"] - h["heading_mag"])) > 1e-6:
                fail(f"{p}: utime {m['utime']}: LCM heading {m['heading_mag']} != socket {h['heading_mag']}")
            tr = truth.get(h["t"])
            if tr is not None:
                errs.append(wrap180(m["heading_mag"] - tr[0]))
        print(f"{p}: {len(errs)} LCM headings traced to truth ({unmatched} outside the socket capture)")
        out.append((p, errs))
    return out


def cmd_truth(a):
    """Moving case: error RMS against the recorded truth, bound sqrt(sigma^2 + lag^2) x 1.3
    where lag = spin rate x one magnetometer conversion period (the sample may be that old)."""
    sigma = heading_sigma_deg(a.noise_ut, a.horizontal_ut)
    lag = a.rate_dps / a.mag_odr_hz
    bound = 1.3 * math.hypot(sigma, lag) + a.extra_deg
    for label, errs in join_truth(a.watch, a.record, a.lcm):
        if len(errs) < a.min_n:
            fail(f"{label}: only {len(errs)} headings matched to truth, need {a.min_n}")
            continue
        mean, std, rms = stats(errs)
        print(f"{label}: N={len(errs)} error mean {mean:+.3f} std {std:.3f} RMS {rms:.3f} deg "
              f"(bound {bound:.3f} = 1.3 x hypot(noise {sigma:.3f}, lag {lag:.3f}) + {a.extra_deg})")
        if rms > bound:
            fail(f"{label}: heading error RMS {rms:.3f} deg exceeds {bound:.3f}")
        if abs(mean) > lag + 4 * sigma / math.sqrt(len(errs)) + a.extra_deg:
            fail(f"{label}: mean heading error {mean:+.3f} deg is a bias beyond the sample lag")


def cmd_stream(a):
    """A watcher's stream: t and utime strictly increasing; count within 2 % of rate x span;
    with several files, every reader got exactly the same samples over the span they share
    (nobody missed one the others got). Steps above 2.5 periods are reported: on a shared
    2-core machine the daemon is sometimes not scheduled for 20-60 ms and the poll skips a
    tick, which the 2 % count bound absorbs; a step above --max-step-s (0.25 s) fails: that
    is the loop blocking (e.g. on a client that does not read). --ticks-missed N: the growth
    of the daemon's status sample_ticks_missed over a window that contains the capture (two
    status requests around it): up to N fewer messages are the machine's, not the rate's
    (a 50-message capture at 20 Hz failed 2 % with one missed tick on a loaded machine); a
    surplus is never excused."""
    period = 1.0 / a.rate_hz
    streams = []
    for path in a.files:
        msgs = read_jsonl(path, "HEADING")
        if len(msgs) < 10:
            fail(f"{path}: only {len(msgs)} HEADING messages")
            continue
        ts = [m["t"] for m in msgs]
        us = [m["utime"] for m in msgs]
        back_t = sum(1 for x, y in zip(ts, ts[1:]) if y <= x)
        back_u = sum(1 for x, y in zip(us, us[1:]) if y <= x)
        gaps = [y - x for x, y in zip(ts, ts[1:]) if y - x > 2.5 * period]
        streams.append(ts)
        span = ts[-1] - ts[0]
        expected = span * a.rate_hz + 1
        # ticks the daemon counted as missed are excused from a shortfall, never a surplus
        dev = (min(len(msgs) + a.ticks_missed, expected) - expected) if len(msgs) < expected else len(msgs) - expected
        dev /= expected
        print(f"{path}: {len(msgs)} messages over {span:.2f} s, expected {expected:.0f} "
              f"({100 * dev:+.2f} % with {a.ticks_missed} ticks the daemon counted missed, bound 2 %), {len(gaps)} gaps > 2.5 periods, "
              f"largest step {1000 * max(y - x for x, y in zip(ts, ts[1:])):.1f} ms"
              + (f" (over 2.5 periods: {', '.join(f'{1000 * g:.0f}' for g in gaps[:8])} ms)" if gaps else ""))
        if back_t or back_u:
            fail(f"{path}: out of order: {back_t} t and {back_u} utime steps backwards")
        if gaps and max(gaps) > a.max_step_s:
            fail(f"{path}: the stream stopped for {max(gaps):.3f} s (bound {a.max_step_s} s)")
        if abs(dev) > 0.02:
            fail(f"{path}: {len(msgs)} messages, {expected:.0f} expected at {a.rate_hz} Hz")
    if len(streams) > 1:
        lo = max(s[0] for s in streams)
        hi = min(s[-1] for s in streams)
        common = [[t for t in s if lo <= t <= hi] for s in streams]
        same = all(c == common[0] for c in common)
        print(f"{len(streams)} readers over their common {hi - lo:.2f} s: "
              + ("identical sample sequences" if same else "DIFFERENT sample sequences")
              + f" ({', '.join(str(len(c)) for c in common)} samples)")
        if not same:
            fail("the readers did not all receive the same samples")


class TickBook:
    """The STATUS lines a capture of tests/e2e/watch_status.py carries between its HEADINGs:
    for each, the number of HEADINGs before it, its uptime_s and sample_ticks_missed. Between
    two of them the daemon's timer ticked rate x (uptime difference) times (+-1), of which it
    counted some as missed (the loop was not run in time: the machine's load); every other
    tick it served, and a served tick publishes one HEADING while the sensor is healthy or
    failing alike (the only exception: a poll that finds no new data, e.g. the first after a
    re-initialisation)."""

    def __init__(self, path):
        self.marks = []
        n = 0
        for m in read_jsonl(path):
            if m.get("class") == "HEADING":
                n += 1
            elif m.get("class") == "STATUS":
                self.marks.append((n, m["uptime_s"], m["sample_ticks_missed"]))

    def around(self, first, last):
        """The marks just before HEADING index first and just after HEADING index last."""
        before = [k for k in self.marks if k[0] <= first]
        after = [k for k in self.marks if k[0] > last]
        return (before[-1], after[0]) if before and after else (None, None)

    def missed(self, first, last):
        a, b = self.around(first, last)
        return None if a is None else b[2] - a[2]

    def served(self, first, last, rate_hz):
        """(HEADINGs published, ticks served) between the marks around [first, last]."""
        a, b = self.around(first, last)
        if a is None:
            return None, None
        return b[0] - a[0], rate_hz * (b[1] - a[1]) - (b[2] - a[2])


def cmd_fault(a):
    """A bus fault of --duration-s seconds injected mid-run. The first heading flagged
    "sensor" marks the fault's start (the next poll after it; the stream runs at --rate-hz).
    While the fault lasts every heading must be invalid with "sensor"; the first valid one
    after must come within --recover-s of the fault's end, and the headings after it must
    match the truth again (mean within 4 sigma/sqrt(N) + 0.1 deg)."""
    msgs = read_jsonl(a.file, "HEADING")
    first_bad = next((i for i, m in enumerate(msgs) if "sensor" in m["reject"]), None)
    if first_bad is None:
        span = f"{msgs[-1]['t'] - msgs[0]['t']:.2f} s" if msgs else "nothing"
        fail(f"{a.file}: no heading flagged 'sensor' during the fault ({len(msgs)} headings over {span})")
        return
    if first_bad == 0:
        fail(f"{a.file}: the stream starts inside the fault")
        return
    t_fail = msgs[first_bad]["t"]
    t_end = t_fail + a.duration_s
    during = [m for m in msgs[first_bad:] if m["t"] < t_end - 2.0 / a.rate_hz]
    wrong = [m for m in during if m["valid"] or "sensor" not in m["reject"]]
    after = next((m for m in msgs[first_bad:] if m["t"] >= t_fail and m["valid"]), None)
    print(f"{a.file}: valid until {msgs[first_bad - 1]['t'] - msgs[0]['t']:.3f} s, 'sensor' from "
          f"{t_fail - msgs[0]['t']:.3f} s; {len(during)} headings during the {a.duration_s} s fault, "
          f"{len(wrong)} of them not flagged 'sensor'")
    if wrong:
        fail(f"{a.file}: {len(wrong)} headings during the fault are valid or lack 'sensor' "
             f"(first at {wrong[0]['t'] - t_fail:.3f} s into it: {wrong[0]['reject']})")
    book = TickBook(a.file)
    if book.marks:
        # Keep publishing: a HEADING for every tick the loop served around the fault, +-1 tick
        # at each status mark and one poll without new data (a loaded machine's missed ticks
        # are counted by the daemon and excused; a silent daemon serves ticks and publishes
        # nothing). The ASan build once got 21 of 60 on a machine running two other builds.
        published, served = book.served(first_bad, first_bad + max(len(during), 1) - 1, a.rate_hz)
        if published is None:
            fail(f"{a.file}: no STATUS marks around the fault (capture with tests/e2e/watch_status.py)")
        else:
            missed = book.missed(first_bad, first_bad + max(len(during), 1) - 1)
            print(f"{a.file}: around the fault the daemon served {served:.0f} ticks ({missed} more it "
                  f"counted as missed) and published {published} headings (at least {served - 3:.0f})")
            if published < served - 3:
                fail(f"{a.file}: {published} headings for {served:.0f} ticks served around the fault: the "
                     "daemon must keep publishing (invalid) headings while the sensor is gone")
    elif len(during) < 0.5 * a.duration_s * a.rate_hz:
        fail(f"{a.file}: only {len(during)} headings during the fault: the daemon must keep "
             "publishing (invalid) headings while the sensor is gone")
    if after is None:
        fail(f"{a.file}: no valid heading after the fault")
        return
    recovery = after["t"] - t_end
    print(f"{a.file}: valid again {recovery:.3f} s after the fault's end (bound {a.recover_s} s)")
    if not -2.0 / a.rate_hz <= recovery <= a.recover_s:
        fail(f"{a.file}: valid headings came back {recovery:.3f} s after the fault's end "
             f"(bound 0..{a.recover_s} s)")
    if a.truth is not None:
        sigma = heading_sigma_deg(a.noise_ut, a.horizontal_ut)
        errs = [wrap180(m["heading_mag"] - a.truth) for m in msgs if m["t"] >= after["t"] and m["valid"]]
        check_noise_stats(a.file + " after recovery", errs, sigma, 0.1, 20)


def cmd_steps(a):
    """A recovery that is not silent: at least --min-flagged HEADINGs invalid with "sensor",
    and no step between HEADINGs over --max-step-s once the ticks the daemon counted as
    missed across it (status marks around it, TickBook) are taken off: a loaded machine's
    lost ticks are excused, ticks served without a HEADING are not."""
    msgs = read_jsonl(a.file, "HEADING")
    book = TickBook(a.file)
    if len(msgs) < 2 or not book.marks:
        fail(f"{a.file}: {len(msgs)} headings, {len(book.marks)} status marks")
        return
    worst = (0.0, 0.0, 0)
    for j in range(len(msgs) - 1):
        step = msgs[j + 1]["t"] - msgs[j]["t"]
        missed = book.missed(j, j + 1)
        excused = step - (missed or 0) / a.rate_hz
        if excused > worst[0]:
            worst = (excused, step, missed or 0)
    flagged = sum(1 for m in msgs if "sensor" in m["reject"] and not m["valid"])
    print(f"{a.file}: {len(msgs)} headings, {flagged} flagged 'sensor'; largest step {1000 * worst[1]:.0f} ms "
          f"with {worst[2]} ticks counted missed across it: {1000 * worst[0]:.0f} ms (bound "
          f"{1000 * a.max_step_s:.0f} ms)")
    if worst[0] > a.max_step_s:
        fail(f"{a.file}: a step of {1000 * worst[1]:.0f} ms between headings ({1000 * worst[0]:.0f} ms not "
             "explained by missed ticks): the outputs went silent")
    if flagged < a.min_flagged:
        fail(f"{a.file}: only {flagged} headings flagged 'sensor'")


def cmd_gap(a):
    """Longest stretch without a valid heading: must be between --min-s and --max-s."""
    msgs = read_jsonl(a.file, "HEADING")
    ts = [m["t"] for m in msgs if m["valid"]]
    if len(ts) < 2:
        fail(f"{a.file}: fewer than 2 valid headings")
        return
    gap = max(y - x for x, y in zip(ts, ts[1:]))
    print(f"{a.file}: longest stretch without a valid heading {gap:.3f} s (bounds {a.min_s}..{a.max_s} s)")
    if not a.min_s <= gap <= a.max_s:
        fail(f"{a.file}: longest stretch without a valid heading {gap:.3f} s, want {a.min_s}..{a.max_s} s")


def main():
    p = argparse.ArgumentParser(description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("static")
    s.add_argument("--truth", type=float, required=True)
    s.add_argument("--pitch", type=float, default=0.0)
    s.add_argument("--roll", type=float, default=0.0)
    s.add_argument("--noise-ut", type=float, default=0.3)
    s.add_argument("--horizontal-ut", type=float, default=20.0)
    s.add_argument("--bias-deg", type=float, default=0.1)
    s.add_argument("--min-n", type=int, default=50)
    s.add_argument("files", nargs="+")
    s.set_defaults(fn=cmd_static)
    t = sub.add_parser("truth")
    t.add_argument("--watch", required=True)
    t.add_argument("--record", required=True)
    t.add_argument("--lcm", nargs="*", default=[])
    t.add_argument("--noise-ut", type=float, default=0.3)
    t.add_argument("--horizontal-ut", type=float, default=20.0)
    t.add_argument("--rate-dps", type=float, default=0.0)
    t.add_argument("--mag-odr-hz", type=float, default=75.0)
    t.add_argument("--extra-deg", type=float, default=0.1)
    t.add_argument("--min-n", type=int, default=50)
    t.set_defaults(fn=cmd_truth)
    st = sub.add_parser("stream")
    st.add_argument("--rate-hz", type=float, required=True)
    st.add_argument("--max-step-s", type=float, default=0.25)
    st.add_argument("--ticks-missed", type=int, default=0)
    st.add_argument("files", nargs="+")
    st.set_defaults(fn=cmd_stream)
    fa = sub.add_parser("fault")
    fa.add_argument("--duration-s", type=float, required=True)
    fa.add_argument("--rate-hz", type=float, required=True)
    fa.add_argument("--recover-s", type=float, default=2.0)
    fa.add_argument("--truth", type=float)
    fa.add_argument("--noise-ut", type=float, default=0.3)
    fa.add_argument("--horizontal-ut", type=float, default=20.0)
    fa.add_argument("file")
    fa.set_defaults(fn=cmd_fault)
    sp = sub.add_parser("steps")
    sp.add_argument("--rate-hz", type=float, required=True)
    sp.add_argument("--max-step-s", type=float, required=True)
    sp.add_argument("--min-flagged", type=int, default=5)
    sp.add_argument("file")
    sp.set_defaults(fn=cmd_steps)
    g = sub.add_parser("gap")
    g.add_argument("--min-s", type=float, required=True)
    g.add_argument("--max-s", type=float, required=True)
    g.add_argument("file")
    g.set_defaults(fn=cmd_gap)
    a = p.parse_args()
    a.fn(a)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
