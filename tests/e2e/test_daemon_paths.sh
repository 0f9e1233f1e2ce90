#!/usr/bin/env bash
# test_daemon_paths: paths on the command line that do not fit are refused, naming the
# limit, as the config loader refuses them (issue 13 item 10): a --socket longer than
# sun_path holds (107 characters) would bind a shortened path, a --state-dir that leaves no
# room for calibration.json in [calibration] file (255 characters) would write ".../calib".
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

e2e_write_config "$E2E_WORK/p.conf" 50
long_sock="$E2E_WORK/$(printf 's%.0s' $(seq 120)).sock"
if out=$(timeout 10 "$HEADINGD_BIN" run --config "$E2E_WORK/p.conf" --socket "$long_sock" \
	--state-dir "$E2E_WORK" --seconds 1 --lcm-url memq:// 2>&1); then
	fail "a ${#long_sock}-character --socket was accepted"
fi
echo "long --socket: $out"
case $out in *"longer than 107 characters"*) ;; *) fail "the refusal does not name the 107-character limit" ;; esac
[ -z "$(find "$E2E_WORK" -type s)" ] || fail "a socket was bound somewhere: $(find "$E2E_WORK" -type s)"

long_dir="$E2E_WORK/$(printf 'd%.0s' $(seq 240))"
mkdir -p "$long_dir"
if out=$(timeout 10 "$HEADINGD_BIN" run --config "$E2E_WORK/p.conf" --socket "$E2E_SOCK" \
	--state-dir "$long_dir" --seconds 1 --lcm-url memq:// 2>&1); then
	fail "a ${#long_dir}-character --state-dir was accepted"
fi
echo "long --state-dir: ${out:0:160}..."
case $out in *"longer than 255 characters"*) ;; *) fail "the refusal does not name the 255-character limit" ;; esac
[ ! -e "$E2E_SOCK" ] || fail "the daemon started with a truncated calibration path"
echo "PASS: a long --socket and a long --state-dir are refused with their limits"
