#!/usr/bin/env bash
# test_daemon_fds: clients cannot take the descriptors the daemon needs for itself (issue 13
# item 9). The daemon runs with RLIMIT_NOFILE 96 (prlimit) and max_clients 1024; 100
# connections are opened at once and held. Some are refused, each told why ("no free client
# slot ... file descriptors"), the refusal is in the daemon's log (rate-limited), and a
# SIGHUP reload (which opens the config and reopens the simulator) still succeeds while they
# are held. Bounded: 100 local connections, about 5 s.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

conf="$E2E_WORK/fd.conf"
limits=(socket.max_clients=1024)
e2e_write_config "$conf" 50 "${limits[@]}"
sed -i 's/^max_clients = 1024$/max_clients = 1024\nreserved_clients = 0\nmax_clients_per_uid = 0/' "$conf"
e2e_start "$conf" 20 --lcm-url memq://
prlimit --pid "$daemon_pid" --nofile=96:96 || fail "cannot lower the daemon's descriptor limit"
mkfifo "$E2E_WORK/go"
python3 - "$E2E_SOCK" "$E2E_WORK/go" >"$E2E_WORK/holders.txt" <<'PY' &
import json, resource, socket, sys
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 1024), hard))
held, refused, other = [], [], []
for _ in range(100):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(5)
    s.connect(sys.argv[1])
    line = s.makefile().readline()
    obj = json.loads(line) if line else {}
    if obj.get("class") == "VERSION":
        held.append(s)
    elif obj.get("class") == "ERROR" and "no free client slot" in obj.get("message", ""):
        refused.append(obj["message"])
    else:
        other.append(line)
print("held %d refused %d other %d" % (len(held), len(refused), len(other)))
print(refused[0] if refused else "")
sys.stdout.flush()
open(sys.argv[2]).read()  # hold until the test has reloaded
PY
holder=$!
E2E_PIDS+=($holder)
for _ in $(seq 100); do [ "$(wc -l <"$E2E_WORK/holders.txt")" -ge 2 ] && break; sleep 0.1; done
cat "$E2E_WORK/holders.txt"
read -r _ held _ refused _ other < "$E2E_WORK/holders.txt"
[ "$refused" -ge 1 ] || fail "no connection was refused under a 96-descriptor limit"
[ "$other" = 0 ] || fail "$other connections got neither VERSION nor a reason"
[ "$held" -le $((96 - 32)) ] || fail "$held connections held: they took the daemon's reserve"
grep -q "file descriptors" "$E2E_WORK/holders.txt" || fail "the refusal does not say it is about descriptors"
grep -q "socket: refused a connection.*file descriptors" "$E2E_WORK/daemon.log" ||
	fail "the refusal sent to clients is not in the daemon's log"
[ "$(grep -c "socket: refused a connection" "$E2E_WORK/daemon.log")" -le 2 ] ||
	fail "the refusals are not rate-limited in the log"
e2e_write_config "$conf" 20 "${limits[@]}"
sed -i 's/^max_clients = 1024$/max_clients = 1024\nreserved_clients = 0\nmax_clients_per_uid = 0/' "$conf"
kill -HUP "$daemon_pid"
for _ in $(seq 30); do grep -q "reloaded\|reload refused" "$E2E_WORK/daemon.log" && break; sleep 0.1; done
grep -q "reloaded" "$E2E_WORK/daemon.log" || fail "the reload failed while clients held the descriptors"
! grep -qi "too many open files" "$E2E_WORK/daemon.log" || fail "the daemon ran out of descriptors"
echo go >"$E2E_WORK/go"
wait "$holder" || true
sleep 0.3
[ "$(e2e_status_field rate_configured_hz)" = 20.0 ] || fail "the reload did not take effect"
echo "PASS: $held held, $refused refused with a reason and a log line; the reload went through"
