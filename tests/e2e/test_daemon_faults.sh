#!/usr/bin/env bash
# test_daemon_faults: bus faults injected mid-run by the simulator ([sim] fault,
# fault_start_s = 2, fault_duration_s = 1.2; 2 s, not 1: under heavy load the watcher's
# Python start-up took over 1 s, and the stream must begin before the fault) and recovered by the daemon by itself:
#  absent (-ENXIO), nack (-EREMOTEIO), eio (-EIO): every heading during the fault is invalid
#   with reject "sensor" and the daemon keeps publishing them (a heading for every tick it
#   served: STATUS marks in the capture, tests/e2e/watch_status.py, give its own count of
#   ticks and of ticks missed, which a loaded machine causes); status during the fault says
#   sensor_state "retrying" with a last_error sentence naming the cause; valid headings come
#   back within 2 s of the fault's end (measured from the stream: tests/e2e/e2e_check.py
#   fault) and match the truth again; status counts the error and the recovery.
#  reset (a brown-out: the part loses its control registers and stops converting): the
#   daemon notices the silence, re-initialises the part and headings return: the longest
#   stretch without a valid heading is under 2 s; log and status last_error name the lost
#   configuration; while it recovers the daemon keeps publishing headings flagged "sensor"
#   (no step between headings over 150 ms once the ticks the daemon counted as missed
#   across it are taken off, 80 ms measured: before, ~540 ms of silence).
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

RATE=50
START=2
DUR=1.2
declare -A cause=(
	[absent]="no device acknowledged"
	[nack]="no device acknowledged"
	[eio]="Input/output error"
)
for fault in absent nack eio reset; do
	echo "== fault = $fault from ${START} s for ${DUR} s"
	e2e_write_config "$E2E_WORK/$fault.conf" $RATE sim.motion=static sim.heading_deg=77 sim.fault=$fault \
		sim.fault_start_s=$START sim.fault_duration_s=$DUR
	# headings with STATUS marks every 0.1 s: the daemon's own tick accounting in the stream.
	# Started first and connecting when the socket appears: the fault begins 2 s after it.
	rm -f "$E2E_SOCK"
	timeout 15 python3 "$E2E_SRC/tests/e2e/watch_status.py" "$E2E_SOCK" 14 >"$E2E_WORK/$fault.jsonl" 2>/dev/null &
	wpid=$!
	e2e_start "$E2E_WORK/$fault.conf" 4.6 --lcm-url memq://
	wait $wpid || true # ends when the daemon stops
	# The status "during the fault": of the capture's STATUS marks, the middle one between the
	# first heading flagged "sensor" and the next valid heading (a fixed sleep into the fault
	# lands outside it when the machine is loaded); for the reset, whose cause is found at
	# the end of the outage and kept, the last one.
	python3 - "$E2E_WORK/$fault.jsonl" "$fault" >"$E2E_WORK/$fault.during.json" <<'PY' ||
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
first = next(i for i, m in enumerate(lines) if m.get("class") == "HEADING" and "sensor" in m["reject"])
back = next((i for i, m in enumerate(lines) if i > first and m.get("class") == "HEADING" and m["valid"]), len(lines))
marks = [m for m in lines[first:back] if m.get("class") == "STATUS"]
if sys.argv[2] == "reset":
    marks = [m for m in lines[first:] if m.get("class") == "STATUS"][-1:]
print(json.dumps(marks[len(marks) // 2]))
PY
		fail "$fault: no STATUS in the capture during the fault"
	e2e_wait_exit 5 || fail "the daemon did not stop after --seconds"
	[ "$daemon_status" = 0 ] || fail "daemon exit status $daemon_status"
	e2e_status_of() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$E2E_WORK/$fault.during.json" "$1"; }
	state=$(e2e_status_of sensor_state)
	last_error=$(e2e_status_of last_error)
	echo "status during the fault: sensor_state $state; last_error: $last_error"
	if [ "$fault" = reset ]; then
		python3 "$E2E_CHECK" gap --min-s 0.2 --max-s 2.0 "$E2E_WORK/$fault.jsonl" ||
			fail "$fault: headings did not return within 2 s"
		grep -q "lost its configuration" "$E2E_WORK/daemon.log" || fail "$fault: the log does not say the part was reset"
		case $last_error in *"lost its configuration"*) ;; *) fail "$fault: status last_error does not name the reset" ;; esac
		grep -q "re-initialising" "$E2E_WORK/daemon.log" || fail "$fault: the log does not say it re-initialised the part"
		# the recovery is not silent: headings flagged "sensor" keep coming, no step over 150 ms
		# beyond the ticks the daemon counted as missed across it
		python3 "$E2E_CHECK" steps --rate-hz $RATE --max-step-s 0.15 --min-flagged 5 "$E2E_WORK/$fault.jsonl" ||
			fail "$fault: the outputs went silent during the recovery"
		continue
	fi
	python3 "$E2E_CHECK" fault --duration-s $DUR --rate-hz $RATE --recover-s 2.0 --truth 77 "$E2E_WORK/$fault.jsonl" ||
		fail "$fault: headings during or after the fault are wrong"
	[ "$state" = retrying ] || fail "$fault: status sensor_state '$state' during the fault, want retrying"
	case $last_error in *"${cause[$fault]}"*) ;; *) fail "$fault: status last_error does not say '${cause[$fault]}'" ;; esac
	grep -q "recovered" "$E2E_WORK/daemon.log" || fail "$fault: the log does not report the recovery"
done
echo "PASS: absent, nack, eio and reset faults flagged, reported and recovered within 2 s"
