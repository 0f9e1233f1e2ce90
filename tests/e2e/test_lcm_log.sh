#!/usr/bin/env bash
# test_lcm_log: `fit` and `replay` read an LCM event log, `replay --output` writes one.
# The daemon runs on the simulator (tumbling at 180 deg/s, hard iron (40, -25, 30) uT) with
# [lcm] raw_channel = HEADING_RAW, and lcm-logger records HEADING and HEADING_RAW, inside a
# private network namespace (lib.sh's e2e_lcm_netns: nothing leaves the machine). Then:
#  1. the log's raw samples as a CSV, written by PyPI's lcm (lcm.EventLog, an independent
#     reader; every double printed with repr, so exactly the same numbers): `fit` of the log
#     and of the CSV give the same report within 1e-9 (relative above 1), and the fitted hard
#     iron is the simulator's within 1 uT (its offset error is ~0.05 uT at this noise);
#  2. `replay` of both with that calibration: the same JSON lines within 1e-9;
#  3. `replay --output`: one heading_t per replayed sample on HEADING, with the raw sample's
#     utime and the original event timestamp, and the JSON's values (1e-9); from the CSV,
#     t (to the microsecond) as both times;
#  4. the log cut inside its last event: an error naming the byte offset where that event
#     starts (from the file format's headers) and the events and raw samples before it;
#  5. --channel NOPE: an error listing the log's channels; a log named .csv and a CSV named
#     .lcmlog are read by what they contain.
# Skipped (exit 0 with SKIP) when namespaces are not permitted or PyPI's lcm is unavailable.
set -euo pipefail
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"
e2e_lcm_netns "LCM event logs" "$0" "$@"
py=$E2E_PY
check() { PYTHONPATH="$E2E_SRC/tools/bindings/lcm/python" "$py" "$E2E_SRC/tests/e2e/lcmlog_check.py" "$@"; }
command -v lcm-logger >/dev/null || fail "lcm-logger not installed (liblcm-bin)"
W=$E2E_WORK
TOL=1e-9

echo "== record: the daemon on the simulator, lcm-logger on HEADING and HEADING_RAW"
e2e_write_config "$W/tumble.conf" 50 sim.motion=tumble sim.tumble_rate_dps=180 "sim.hard_iron_ut=40, -25, 30" \
	lcm.raw_channel=HEADING_RAW
timeout 60 lcm-logger -q -f -c 'HEADING|HEADING_RAW' "$W/drive.lcmlog" &
logger_pid=$!
E2E_PIDS+=("$logger_pid")
sleep 0.5
e2e_start "$W/tumble.conf" 10
e2e_wait_exit 40 || fail "daemon did not stop after --seconds"
sleep 0.3
kill -INT "$logger_pid"
wait "$logger_pid" || true
[ -s "$W/drive.lcmlog" ] || fail "lcm-logger wrote nothing"
check to-csv "$W/drive.lcmlog" HEADING_RAW "$W/drive.csv" || fail "no raw samples in the log"

echo "== 1. fit: the log and the CSV route"
timeout 60 "$HEADINGD_BIN" fit --input "$W/drive.lcmlog" --output "$W/cal_log.json" --json >"$W/fit_log.json" ||
	fail "fit of the log failed (exit $?)"
timeout 60 "$HEADINGD_BIN" fit --input "$W/drive.csv" --output "$W/cal_csv.json" --json >"$W/fit_csv.json" ||
	fail "fit of the CSV failed"
check same-json "$W/fit_log.json" "$W/fit_csv.json" $TOL || fail "fit of the log differs from the CSV route"
check same-json "$W/cal_log.json" "$W/cal_csv.json" $TOL || fail "calibration files differ"
python3 - "$W/cal_log.json" <<'PY' || fail "the fitted hard iron is not the simulator's"
import json, sys
off = json.load(open(sys.argv[1]))["mag"]["offset_ut"]
err = max(abs(a - b) for a, b in zip(off, (40.0, -25.0, 30.0)))
print("fitted offset", [round(v, 3) for v in off], "max error %.3f uT" % err)
sys.exit(0 if err < 1.0 else 1)
PY

echo "== 2. replay: the log and the CSV route"
timeout 60 "$HEADINGD_BIN" replay --input "$W/drive.lcmlog" --calibration "$W/cal_log.json" \
	--output "$W/headings.lcmlog" >"$W/replay_log.jsonl" || fail "replay of the log failed"
timeout 60 "$HEADINGD_BIN" replay --input "$W/drive.csv" --calibration "$W/cal_log.json" \
	--output "$W/csv_headings.lcmlog" >"$W/replay_csv.jsonl" || fail "replay of the CSV failed"
check same-json "$W/replay_log.jsonl" "$W/replay_csv.jsonl" $TOL || fail "replay of the log differs from the CSV route"

echo "== 3. replay --output: heading_t with the original times"
check heading-log "$W/headings.lcmlog" "$W/drive.lcmlog" HEADING_RAW "$W/replay_log.jsonl" HEADING $TOL ||
	fail "the replayed log is not the replay's headings at the original times"
check heading-log "$W/csv_headings.lcmlog" "$W/drive.lcmlog" HEADING_RAW "$W/replay_csv.jsonl" HEADING $TOL from-csv ||
	fail "the log replayed from the CSV does not carry its t as the times"

echo "== 4. a truncated log"
check offsets "$W/drive.lcmlog" >"$W/offsets.txt"
read -r last_off _ < <(tail -n 1 "$W/offsets.txt")
events_before=$(($(wc -l <"$W/offsets.txt") - 1))
raw_before=$(head -n "$events_before" "$W/offsets.txt" | grep -c ' HEADING_RAW$' || true)
head -c $((last_off + 31)) "$W/drive.lcmlog" >"$W/cut.lcmlog"   # inside the last event's channel/data
if timeout 60 "$HEADINGD_BIN" fit --input "$W/cut.lcmlog" --output "$W/cal_cut.json" 2>"$W/cut.err" >/dev/null; then
	fail "fit accepted a truncated log"
fi
cat "$W/cut.err"
grep -q "at byte $last_off " "$W/cut.err" || fail "the error does not name byte $last_off"
grep -q "after $events_before complete events and $raw_before raw samples" "$W/cut.err" ||
	fail "the error does not count the $events_before events ($raw_before raw) before the cut"
[ ! -e "$W/cal_cut.json" ] || fail "a calibration was written from a truncated log"

echo "== 5. channels and detection by content"
if timeout 60 "$HEADINGD_BIN" replay --input "$W/drive.lcmlog" --channel NOPE >/dev/null 2>"$W/chan.err"; then
	fail "replay of a missing channel succeeded"
fi
cat "$W/chan.err"
grep -q "no events on channel NOPE" "$W/chan.err" && grep -q "HEADING_RAW (" "$W/chan.err" &&
	grep -q "HEADING (" "$W/chan.err" || fail "the error does not list the log's channels"
cp "$W/drive.lcmlog" "$W/log_named.csv"
cp "$W/drive.csv" "$W/csv_named.lcmlog"
timeout 60 "$HEADINGD_BIN" replay --input "$W/log_named.csv" --calibration "$W/cal_log.json" >"$W/r1.jsonl" ||
	fail "a log named .csv was not read as a log"
timeout 60 "$HEADINGD_BIN" replay --input "$W/csv_named.lcmlog" --calibration "$W/cal_log.json" >"$W/r2.jsonl" ||
	fail "a CSV named .lcmlog was not read as a CSV"
check same-json "$W/r1.jsonl" "$W/r2.jsonl" $TOL || fail "detection by content gave different samples"
echo "PASS: fit and replay read LCM logs as the CSV route does; replay writes heading_t logs; errors name the cause"
