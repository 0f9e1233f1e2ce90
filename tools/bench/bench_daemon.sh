#!/usr/bin/env bash
# bench_daemon.sh: the running daemon's cost, printed (not a pass/fail test).
#   tools/bench/bench_daemon.sh [BUILD_DIR] [SECONDS]      (defaults: ./build, 20)
# headingd run on the simulator at 100 Hz inside a private network namespace (LCM udpm to
# the default URL: lo with multicast, 224.0.0.0/4 via lo; nothing leaves the namespace), with
# 4 socket clients watching (tools/bench_daemon_client: sensor read -> client latency from the
# HEADING's "t", the sample's CLOCK_MONOTONIC read time) and an LCM subscriber. Over the
# window it reads /proc/PID/stat utime+stime and /proc/PID/schedstat (CPU per sample, % of
# one core) and /proc/PID/status VmRSS/VmHWM; before and after, tools/bench_timer_floor
# measures what a bare 100 Hz timer loop costs on this machine right now (the floor every
# 100 Hz daemon pays, large and drifting on a virtual machine), and the same loop writing one
# line per tick to as many reader processes as the daemon has watchers.
# Targets: <= 1 % of one core, p99 <= 2 ms, RSS <= 10 MB, and at most 1.5x the floor with
# the same watchers (printed as "ratio to the floor"). With LCM udpm and its subscriber (the
# default) a third floor adds, per tick, one LCM-sized UDP multicast datagram to a subscriber
# process, the kernel's share of publishing on LCM: the daemon over that floor is what its
# own work costs ("ratio to the floor with the LCM send").
# For a breakdown of where the time goes, vary the load (defaults are the target's setup):
#   BENCH_RATE_HZ=HZ (sample rate, default 100; the floors run at the same rate),
#   BENCH_CLIENTS=N (socket watchers, default 4), BENCH_LCM_URL=URL (default LCM's udpm with
#   ttl=0; memq:// keeps LCM in-process), BENCH_LCM_SUBSCRIBER=0 (no LCM subscriber process),
#   BENCH_MOTION_URL=URL (listen for odometry, [motion] channel MOTION, on URL; "lcm" = the
#   same URL as the publisher, so the daemon also receives its own HEADING messages),
#   BENCH_PAIRS=K (default 5; 0 = none): after the window, K alternating pairs of 3 s: the
#   floor with the same watchers measured while the daemon is stopped (SIGSTOP: its watchers
#   and LCM subscriber then sleep too), then the daemon over 3 s after it resumes. The host's
#   load drifts by up to 2x between the before and after floors of one run; a pair's two
#   halves are seconds apart, so the median of the pairs' ratios is the steadier number.
set -euo pipefail
clients=${BENCH_CLIENTS:-4}
rate=${BENCH_RATE_HZ:-100}
lcm_url=${BENCH_LCM_URL:-udpm://239.255.76.67:7667?ttl=0}
lcm_subscriber=${BENCH_LCM_SUBSCRIBER:-1}
motion_url=${BENCH_MOTION_URL:-}
motion_conf=""
if [ -n "$motion_url" ]; then
	[ "$motion_url" = lcm ] && motion_url=""
	motion_conf=$'[motion]\nchannel = MOTION\nurl = '"$motion_url"
fi
build=$(cd "${1:-build}" && pwd)
secs=${2:-20}
pairs=${BENCH_PAIRS:-5}
pair_s=3
pairs_s=$((pairs * (2 * pair_s + 2)))
src=$(cd "$(dirname "$0")/../.." && pwd)
if [ -z "${BENCH_IN_NETNS:-}" ]; then
	for ns in "unshare -n" "unshare -r -n"; do
		if $ns true 2>/dev/null; then
			exec $ns env BENCH_IN_NETNS=1 bash "$0" "$build" "$secs"
		fi
	done
	echo "bench_daemon: unshare -n not permitted; cannot run LCM udpm privately" >&2
	exit 1
fi
ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo
work=$(mktemp -d /tmp/headingd-bench.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
# the accelerometer's data rate at or above the poll rate (the magnetometer follows it by itself)
accel_odr=100
for odr in 100 200 400 1344; do
	accel_odr=$odr
	awk -v o="$odr" -v r="$rate" 'BEGIN { exit !(o >= r) }' && break
done
cat >"$work/bench.conf" <<CONF
[sensor]
bus = sim
rate_hz = $rate
accel_odr_hz = $accel_odr
[sim]
motion = drive
[lcm]
url = $lcm_url
$motion_conf
[socket]
max_clients = $((clients + 8))
max_clients_per_uid = 0
[log]
level = warning
CONF
sock="$work/headingd.sock"
floor_before=$("$build/tools/bench_timer_floor" 5 0 "$rate")
floor_send_before=$("$build/tools/bench_timer_floor" 5 "$clients" "$rate")
with_mcast=0
case "$lcm_url" in udpm://*) [ "$lcm_subscriber" = 1 ] && with_mcast=1 ;; esac
floor_mcast_before="floor_pct nan"
[ "$with_mcast" = 1 ] && floor_mcast_before=$("$build/tools/bench_timer_floor" 5 "$clients" "$rate" 1)
"$build/headingd" run --config "$work/bench.conf" --socket "$sock" --state-dir "$work" --seconds $((secs + 5 + pairs_s)) \
	2>"$work/daemon.log" &
dpid=$!
pids+=($dpid)
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || { cat "$work/daemon.log"; exit 1; }
hz=$(getconf CLK_TCK)
for i in $(seq "$clients"); do
	"$build/tools/bench_daemon_client" "$sock" $((secs + 3 + pairs_s)) >"$work/client$i.out" &
	pids+=($!)
done
if [ "$lcm_subscriber" = 1 ]; then
	"$build/tools/subscribe_heading_tool" --count 0 >/dev/null 2>&1 &
	pids+=($!)
fi
sleep 1 # clients connected, steady state
cpu_ticks() { awk '{print $14 + $15}' "/proc/$dpid/stat"; }
cpu_ns() { awk '{print $1}' "/proc/$dpid/schedstat"; } # time on CPU, ns (sched accounting)
user_ticks() { awk '{print $14}' "/proc/$dpid/stat"; }
samples() { "$build/headingd" status --json --socket "$sock" | python3 -c 'import json,sys; print(json.load(sys.stdin)["gates"]["samples"])'; }
ctxt() { awk '/^voluntary_ctxt_switches/ {v = $2} /^nonvoluntary_ctxt_switches/ {n = $2} END {print v, n}' "/proc/$dpid/status"; }
read -r v0 nv0 < <(ctxt)
t0=$(date +%s.%N); c0=$(cpu_ticks); u0=$(user_ticks); n0=$(cpu_ns); s0=$(samples)
if command -v perf >/dev/null && perf stat -e task-clock -x, true 2>/dev/null; then
	# perf's task-clock: time the daemon was scheduled in, from its context switches; unlike
	# schedstat it leaves out the interrupt handling a VM books to whichever task it wakes.
	perf stat -e task-clock -x, -o "$work/perf.csv" -p "$dpid" -- sleep "$secs" 2>/dev/null || true
else
	sleep "$secs"
fi
t1=$(date +%s.%N); c1=$(cpu_ticks); u1=$(user_ticks); n1=$(cpu_ns); s1=$(samples)
read -r v1 nv1 < <(ctxt)
status=$("$build/headingd" status --json --socket "$sock")
rss=$(awk '/VmRSS/ {print $2}' "/proc/$dpid/status")
hwm=$(awk '/VmHWM/ {print $2}' "/proc/$dpid/status")
pair_ratios=()
for _ in $(seq "$pairs"); do
	kill -STOP "$dpid"
	pf=$("$build/tools/bench_timer_floor" "$pair_s" "$clients" "$rate" | awk '{print $2}')
	kill -CONT "$dpid"
	sleep 1 # the late tick handled, the watchers drained
	pt0=$(date +%s.%N); pn0=$(cpu_ns)
	sleep "$pair_s"
	pt1=$(date +%s.%N); pn1=$(cpu_ns)
	pair_ratios+=("$(awk -v n0="$pn0" -v n1="$pn1" -v t0="$pt0" -v t1="$pt1" -v f="$pf" \
		'BEGIN { d = 100 * (n1 - n0) / 1e9 / (t1 - t0); printf "%.3f/%.3f", d, f }')")
done
for p in "${pids[@]:1:$clients}"; do wait "$p" || true; done
wait "$dpid" || true
floor_after=$("$build/tools/bench_timer_floor" 5 0 "$rate")
floor_send_after=$("$build/tools/bench_timer_floor" 5 "$clients" "$rate")
floor_mcast_after="floor_pct nan"
[ "$with_mcast" = 1 ] && floor_mcast_after=$("$build/tools/bench_timer_floor" 5 "$clients" "$rate" 1)
echo "load: $rate Hz, $clients socket watchers, LCM $lcm_url, LCM subscriber $([ "$lcm_subscriber" = 1 ] && echo yes || echo no), odometry listener ${BENCH_MOTION_URL:-none}"
python3 - "$t0" "$t1" "$c0" "$c1" "$s0" "$s1" "$hz" "$rss" "$hwm" "$u0" "$u1" "$n0" "$n1" \
	"$floor_before" "$floor_after" "$floor_send_before" "$floor_send_after" "$floor_mcast_before" "$floor_mcast_after" \
	"${pair_ratios[*]:-}" $(ls "$work"/client*.out 2>/dev/null) <<PY
import json, sys
t0, t1, c0, c1, s0, s1, hz, rss, hwm, u0, u1, n0, n1 = map(float, sys.argv[1:14])
floors = [float(f.split()[1]) for f in sys.argv[14:16]]
send_floors = [float(f.split()[1]) for f in sys.argv[16:18]]
mcast_floors = [float(f.split()[1]) for f in sys.argv[18:20]]
st = json.loads('''$status''')
wall = t1 - t0
cpu_s = (c1 - c0) / hz
n = s1 - s0
print(f"window {wall:.1f} s, {n:.0f} samples ({n / wall:.1f} Hz; status rate {st['rate_measured_hz']:.2f} Hz), "
      f"clients {st['clients']} (watchers {st['watchers']}), LCM {st['lcm_state']}, dropped {st['clients_dropped']}")
print(f"CPU: {cpu_s * 1000:.0f} ms over the window = {100 * cpu_s / wall:.3f} % of one core "
      f"(target <= 1 %), {1e6 * cpu_s / n:.1f} us per sample (clock tick {1000 / hz:.0f} ms)")
user_s = (u1 - u0) / hz
print(f"  of which user space {100 * user_s / wall:.3f} % and kernel {100 * (cpu_s - user_s) / wall:.3f} % "
      f"as /proc accounts it (a virtual machine may book all of it as user time)")
sched_s = (n1 - n0) / 1e9
print(f"CPU (scheduler's ns count, /proc/PID/schedstat): {100 * sched_s / wall:.3f} % of one core, "
      f"{1e6 * sched_s / n:.1f} us per sample")
floor = sum(floors) / len(floors)
print(f"  this machine's floor for any {$rate} Hz loop (tools/bench_timer_floor, before and after): "
      f"{floors[0]:.3f} % and {floors[1]:.3f} %; the daemon above it: {100 * sched_s / wall - floor:.3f} %")
send_floor = sum(send_floors) / len(send_floors)
print(f"  the same loop writing a 336-byte line to {$clients} reader processes per tick: "
      f"{send_floors[0]:.3f} % and {send_floors[1]:.3f} %; the daemon above it: {100 * sched_s / wall - send_floor:.3f} %")
print(f"ratio to the floor: {100 * sched_s / wall / send_floor:.2f}x (the daemon's schedstat CPU over the mean of the "
      f"{$rate} Hz loop writing to {$clients} readers; target <= 1.5x)")
if all(f == f for f in mcast_floors):  # measured (not NaN)
    mcast_floor = sum(mcast_floors) / len(mcast_floors)
    print(f"  the same loop also sending one 117-byte UDP multicast datagram to a subscriber process per tick "
          f"(LCM udpm's kernel share): {mcast_floors[0]:.3f} % and {mcast_floors[1]:.3f} %; ratio to the floor with "
          f"the LCM send: {100 * sched_s / wall / mcast_floor:.2f}x")
print(f"context switches per sample: {($v1 - $v0) / n:.2f} voluntary (waits for the next tick), "
      f"{($nv1 - $nv0) / n:.2f} involuntary (preempted, e.g. by a client it woke)")
print(f"RSS: VmRSS {rss / 1024:.2f} MB, VmHWM {hwm / 1024:.2f} MB (target <= 10 MB)")
try:
    perf_ms = next(float(line.split(",")[0]) for line in open("$work/perf.csv") if "task-clock" in line)
    print(f"CPU (perf task-clock, time scheduled in): {perf_ms / 10 / wall:.3f} % of one core, "
          f"{1e3 * perf_ms / n:.1f} us per sample")
except (OSError, StopIteration, ValueError):
    print("CPU (perf task-clock): perf not available")
pairs = [tuple(map(float, p.split("/"))) for p in sys.argv[20].split()]
if pairs:
    ratios = sorted(d / f for d, f in pairs)
    median = ratios[len(ratios) // 2] if len(ratios) % 2 else (ratios[len(ratios) // 2 - 1] + ratios[len(ratios) // 2]) / 2
    print(f"ratio to the floor in {len(pairs)} alternating pairs ({$pair_s} s of the floor with {$clients} readers while the "
          f"daemon is stopped, then {$pair_s} s of the daemon): median {median:.2f}x, range {ratios[0]:.2f}x-{ratios[-1]:.2f}x "
          f"(daemon/floor %: {', '.join(f'{d:.2f}/{f:.2f}' for d, f in pairs)}; target <= 1.5x)")
for p in sys.argv[21:]:
    print(f"latency sensor read -> socket client ({p.rsplit('/', 1)[1]}): {open(p).read().strip()} (target p99 <= 2000)")
PY
