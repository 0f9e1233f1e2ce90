#!/usr/bin/env python3
"""calib_kill_loop: kill -9 headingd at random moments of a live recalibration's save, many
times, and check the calibration file after every kill.

Standard library only. Each iteration starts `headingd run` on a fast-tumbling simulator
(so the sphere is covered in about 1.5 s), then over the socket: calibrate start, wait for
coverage, fit (the reply carries the exact file text a successful apply would write), apply.
SIGKILL lands
  - "apply": a random 0..L after the apply line was sent, L = 1.5 x the longest apply
    round trip measured so far (the save: temp file, fsync, .bak link, rename, directory
    fsync), i.e. inside the save most of the time;
  - "protocol": at a random moment of the whole session (collecting, fitting);
  - "after": once the apply reply arrived (the new file must be complete).
After each kill, with the daemon dead:
  - <file> is byte-for-byte the old content (or absent, when there was none yet) or the new
    one, never anything else (torn, empty);
  - <file>.bak is absent, the previous .bak, or the old content;
  - the next daemon start loads it: status calibration.calibrated is true iff a file exists.
Prints a JSON summary; exit 0 when every check passed."""

import argparse
import json
import os
import random
import signal
import socket
import subprocess
import sys
import time


def read(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        return None


class Daemon:
    def __init__(self, binary, conf, sock, log):
        self.sock_path = sock
        if os.path.exists(sock):
            os.unlink(sock)  # a SIGKILLed daemon leaves its socket behind
        self.log = open(log, "ab")
        self.p = subprocess.Popen([binary, "run", "--config", conf, "--lcm-url", "memq://", "--seconds", "60"],
                                  stdout=self.log, stderr=self.log)
        deadline = time.monotonic() + 5
        while not os.path.exists(sock):
            if self.p.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("headingd did not start (exit %r)" % self.p.poll())
            time.sleep(0.01)
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.s.connect(sock)
        self.f = self.s.makefile("rb")

    def send(self, obj):
        self.s.sendall((json.dumps(obj) + "\n").encode())

    def wait(self, cls, action=None, timeout=10.0):
        self.s.settimeout(timeout)
        while True:
            line = self.f.readline()
            if not line:
                raise RuntimeError("daemon closed the connection")
            o = json.loads(line)
            c = o.get("class")
            if c == "ERROR" and o.get("cmd") in ("calibrate", "status"):
                return o
            if c == cls and (action is None or o.get("action") == action):
                return o

    def kill(self):
        os.kill(self.p.pid, signal.SIGKILL)
        self.p.wait()
        self.s.close()
        self.log.close()

    def stop(self):
        self.p.send_signal(signal.SIGTERM)
        rc = self.p.wait(timeout=10)
        self.s.close()
        self.log.close()
        return rc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--iterations", type=int, default=16)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    sock = os.path.join(a.dir, "s.sock")
    path = os.path.join(a.dir, "calibration.json")
    bak = path + ".bak"
    conf = os.path.join(a.dir, "conf")
    log = os.path.join(a.dir, "daemon.log")
    with open(conf, "w") as f:
        f.write("[sensor]\nbus = sim\nrate_hz = 100\n"
                "[sim]\nmotion = tumble\ntumble_rate_dps = 720\nhard_iron_ut = 12, -7, 4\n"
                "soft_iron = 1.03, 0.02, 0, 0.02, 0.98, 0.01, 0, 0.01, 1.0\n"
                "[socket]\npath = %s\n[calibration]\nfile = %s\n[log]\nlevel = warning\n" % (sock, path))
    fails = []
    outcomes = {"old": 0, "new": 0, "absent": 0}
    by_mode = {}
    modes = {"apply": 0, "protocol": 0, "after": 0}
    apply_rtt = [0.004]
    loads_checked = 0

    for it in range(a.iterations):
        old, old_bak = read(path), read(bak)
        d = Daemon(a.bin, conf, sock, log)
        # The file left by the previous kill must load.
        d.send({"cmd": "status"})
        st = d.wait("STATUS")
        if st.get("calibration", {}).get("calibrated") != (old is not None):
            fails.append("iteration %d: file %s, but status calibration.calibrated = %r (last_error %r)"
                         % (it, "present" if old is not None else "absent",
                            st.get("calibration", {}).get("calibrated"), st.get("last_error")))
        loads_checked += 1
        mode = ["apply", "apply", "protocol", "apply", "after"][it % 5] if it else "after"
        modes[mode] += 1
        t_start = time.monotonic()
        kill_at = t_start + rng.uniform(0.0, 2.5) if mode == "protocol" else None
        new = None
        killed = False
        d.send({"cmd": "calibrate", "action": "start"})
        d.wait("CALIBRATE", "start")
        try:
            # Collect until the coverage is ample, then fit (again, if rejected).
            deadline = time.monotonic() + 15
            while new is None and not killed:
                if kill_at and time.monotonic() >= kill_at:
                    d.kill()
                    killed = True
                    break
                o = d.wait("CALIBRATE", timeout=1.0)
                if o.get("coverage", 0) >= 0.45 or o.get("state") == "ready":
                    d.send({"cmd": "calibrate", "action": "fit"})
                    r = d.wait("CALIBRATE", "fit")
                    if r.get("state") == "fitted" and r.get("report", {}).get("accepted"):
                        new = r["file"].encode()
                if time.monotonic() > deadline:
                    raise RuntimeError("no accepted fit within 15 s")
            if not killed:
                if mode == "apply":
                    delay = rng.uniform(0.0, 1.5 * max(apply_rtt))
                    t0 = time.perf_counter()
                    d.send({"cmd": "calibrate", "action": "apply"})
                    while time.perf_counter() - t0 < delay:
                        pass
                    d.kill()
                elif mode == "protocol":
                    d.send({"cmd": "calibrate", "action": "apply"})
                    d.kill()
                else:
                    t0 = time.perf_counter()
                    d.send({"cmd": "calibrate", "action": "apply"})
                    r = d.wait("CALIBRATE", "apply")
                    apply_rtt.append(time.perf_counter() - t0)
                    if r.get("state") != "applied":
                        fails.append("iteration %d: apply answered %r" % (it, r))
                    d.kill()
        except (RuntimeError, OSError) as e:
            fails.append("iteration %d: %s" % (it, e))
            if d.p.poll() is None:
                d.kill()
            continue
        cur, cur_bak = read(path), read(bak)
        if cur == old:
            outcomes["old" if old is not None else "absent"] += 1
            which = "old"
        elif new is not None and cur == new:
            outcomes["new"] += 1
            which = "new"
        else:
            which = "other"
            fails.append("iteration %d (%s): the file is neither the old nor the new content: %d bytes %r"
                         % (it, mode, -1 if cur is None else len(cur), (cur or b"")[:80]))
        by_mode.setdefault(mode, {}).setdefault(which, 0)
        by_mode[mode][which] += 1
        if mode == "after" and which != "new":
            fails.append("iteration %d: applied, but the file is not the new content" % it)
        if cur_bak not in (old_bak, old) and not (cur_bak is None and old_bak is None):
            fails.append("iteration %d: the .bak is neither the previous .bak nor the old file" % it)
        if which == "new" and old is not None and cur_bak != old:
            fails.append("iteration %d: new file in place but the .bak is not the old file" % it)

    # The last file loads too, and the daemon stops cleanly.
    d = Daemon(a.bin, conf, sock, log)
    d.send({"cmd": "status"})
    st = d.wait("STATUS")
    if st.get("calibration", {}).get("calibrated") != (read(path) is not None):
        fails.append("final start: calibration.calibrated = %r" % st.get("calibration", {}).get("calibrated"))
    loads_checked += 1
    rc = d.stop()
    if rc != 0:
        fails.append("final daemon exit status %d" % rc)
    leftovers = sorted(n for n in os.listdir(a.dir) if ".tmp" in n)
    summary = {"iterations": a.iterations, "modes": modes, "outcomes": outcomes, "by_mode": by_mode,
               "apply_rtt_ms": round(1000 * max(apply_rtt), 2), "loads_checked": loads_checked,
               "temp_files_left": len(leftovers)}
    print(json.dumps(summary))
    for f in fails:
        sys.stderr.write("FAIL: %s\n" % f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
