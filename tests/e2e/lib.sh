# lib.sh: shared by tests/e2e/test_daemon_*.sh (sourced). Starts headingd run on the simulator in
# a private work directory, waits for its socket, and always stops it (trap on EXIT).
# Every command is bounded by `timeout`; E2E_SLOW scales waits for sanitizer builds.
set -euo pipefail
HEADINGD_BIN=${HEADINGD_BIN:?run through ctest (HEADINGD_BIN unset)}
E2E_SRC=${HEADINGD_SOURCE_DIR:?run through ctest (HEADINGD_SOURCE_DIR unset)}
E2E_BIN=${HEADINGD_BINARY_DIR:?run through ctest (HEADINGD_BINARY_DIR unset)}
E2E_CHECK="$E2E_SRC/tests/e2e/e2e_check.py"
E2E_WORK=$(mktemp -d /tmp/headingd-e2e.XXXXXX)
E2E_SOCK="$E2E_WORK/headingd.sock"
E2E_PIDS=()
daemon_pid=""

e2e_cleanup() {
	local p
	for p in "${E2E_PIDS[@]}" $daemon_pid; do
		kill "$p" 2>/dev/null || true
	done
	if [ -n "$daemon_pid" ]; then
		for _ in $(seq 50); do kill -0 "$daemon_pid" 2>/dev/null || break; sleep 0.1; done
		kill -KILL "$daemon_pid" 2>/dev/null || true
	fi
	if [ "${E2E_KEEP:-0}" = 1 ]; then echo "kept $E2E_WORK"; else rm -rf "$E2E_WORK"; fi
}
trap e2e_cleanup EXIT

fail() {
	echo "FAIL: $*" >&2
	if [ -f "$E2E_WORK/daemon.log" ]; then
		echo "--- daemon log (last 30 lines)" >&2
		tail -n 30 "$E2E_WORK/daemon.log" >&2
	fi
	exit 1
}

# A sim config with a clean calibration (no hard/soft iron, no misalignment): the heading the
# daemon reports is the simulator's truth plus noise. Extra "key = value" lines per section
# come as arguments "section.key=value".
e2e_write_config() {
	local out=$1 rate=$2
	shift 2
	local sensor="" sim="" other=""
	for kv in "$@"; do
		local sect=${kv%%.*} rest=${kv#*.}
		case $sect in
		sensor) sensor+="${rest%%=*} = ${rest#*=}"$'\n' ;;
		sim) sim+="${rest%%=*} = ${rest#*=}"$'\n' ;;
		*) other+="[$sect]"$'\n'"${rest%%=*} = ${rest#*=}"$'\n' ;;
		esac
	done
	cat >"$out" <<CONF
[sensor]
bus = sim
rate_hz = $rate
$sensor
[sim]
seed = 7
noise_ut = 0.3
$sim
$other
[log]
level = info
CONF
}

# e2e_start CONFIG SECONDS [extra run args]: the daemon stops by itself after SECONDS.
e2e_start() {
	local conf=$1 secs=$2
	shift 2
	rm -f "$E2E_SOCK"
	# Not under timeout(1): signals must reach headingd itself (timeout would take SIGHUP as
	# its own). --seconds bounds it, and a guard kills it 30 s later whatever happens.
	"$HEADINGD_BIN" run --config "$conf" --socket "$E2E_SOCK" \
		--state-dir "$E2E_WORK" --seconds "$secs" "$@" 2>"$E2E_WORK/daemon.log" &
	daemon_pid=$!
	(sleep $((${secs%.*} + 30)) && kill -KILL "$daemon_pid" 2>/dev/null) >/dev/null 2>&1 &
	E2E_PIDS+=($!)
	for _ in $(seq 100); do
		[ -S "$E2E_SOCK" ] && return 0
		kill -0 "$daemon_pid" 2>/dev/null || fail "the daemon exited at start-up"
		sleep 0.1
	done
	fail "no socket at $E2E_SOCK after 10 s"
}

e2e_status() {
	timeout 5 "$HEADINGD_BIN" status --json --socket "$E2E_SOCK"
}

# e2e_status_field KEY (top-level or dotted path)
e2e_status_field() {
	e2e_status | python3 -c 'import json,sys
v = json.load(sys.stdin)
for k in sys.argv[1].split("."): v = v[k]
print(json.dumps(v) if not isinstance(v, str) else v)' "$1"
}

# e2e_wait_exit TIMEOUT_S: wait for the daemon; sets daemon_status.
e2e_wait_exit() {
	local limit=$1 i
	for i in $(seq $((limit * 10))); do
		kill -0 "$daemon_pid" 2>/dev/null || break
		sleep 0.1
	done
	if kill -0 "$daemon_pid" 2>/dev/null; then
		return 1
	fi
	daemon_status=0
	wait "$daemon_pid" || daemon_status=$?
	daemon_pid=""
	return 0
}

# The Python with PyPI's lcm: system, the venv test_lcm_python made, or one of our own.
e2e_lcm_python() {
	local has='import lcm; lcm.LCM'
	if (cd / && python3 -c "$has") 2>/dev/null; then echo python3; return 0; fi
	local v
	for v in "$E2E_BIN/lcm-venv" "$E2E_BIN/lcm-venv-e2e"; do
		if (cd / && "$v/bin/python" -c "$has") 2>/dev/null; then echo "$v/bin/python"; return 0; fi
	done
	v="$E2E_BIN/lcm-venv-e2e"
	(
		flock 9
		if ! (cd / && "$v/bin/python" -c "$has") 2>/dev/null; then
			rm -rf "$v"
			python3 -m venv "$v" >&2 && timeout 180 "$v/bin/pip" install --quiet --disable-pip-version-check \
				"lcm==1.5.3" >&2 || { rm -rf "$v"; exit 1; }
		fi
	) 9>"$E2E_BIN/lcm-venv-e2e.lock" || return 1
	echo "$v/bin/python"
}

# e2e_netns WHAT SCRIPT [ARGS]: outside, run SCRIPT again inside a private network namespace,
# exiting with its status; inside, bring lo up with multicast and route 224.0.0.0/4 to it, so
# nothing leaves. Skips (exit 0 with SKIP, naming WHAT) when unshare is not permitted. The run
# is killed after E2E_NETNS_TIMEOUT_S (default 120) seconds.
e2e_netns() {
	local what=$1 ns status
	shift
	if [ -z "${E2E_IN_NETNS:-}" ]; then
		for ns in "unshare -n" "unshare -r -n"; do
			if $ns true 2>/dev/null; then
				status=0
				timeout --signal=KILL "${E2E_NETNS_TIMEOUT_S:-120}" $ns env E2E_IN_NETNS=1 bash "$@" || status=$?
				exit $status
			fi
		done
		echo "SKIP: unshare -n not permitted here: $what not tested"
		exit 0
	fi
	ip link set lo up multicast on
	ip route add 224.0.0.0/4 dev lo
}

# e2e_lcm_netns WHAT SCRIPT [ARGS]: the LCM udpm tests' start. Outside, find PyPI's lcm (E2E_PY;
# PyPI is only reachable out here), then e2e_netns. Skips when either is unavailable.
e2e_lcm_netns() {
	if [ -z "${E2E_IN_NETNS:-}" ]; then
		E2E_PY=$(e2e_lcm_python) || { echo "SKIP: no Python lcm (pip install lcm==1.5.3 failed)"; exit 0; }
		export E2E_PY
	fi
	e2e_netns "$@"
}
