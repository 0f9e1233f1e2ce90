#!/usr/bin/env bash
# test_daemon_slots: when every client slot is held, `headingd status` says the daemon has no
# free client slot (the server's own reason), not "did not greet with a VERSION object"; an
# idle connection is closed after [socket] idle_timeout_s with a reason, and the slot serves
# again (issue 13 item 3). A reload asked by nobody is denied, logged and counted in status
# (issue 13, Also). Bounded: 4 connections, about 5 s.
# shellcheck source=e2e/lib.sh
. "$(dirname "$0")/lib.sh"

e2e_write_config "$E2E_WORK/s.conf" 50 socket.max_clients=2
# e2e_write_config gives each extra key its own [socket] header: the INI reader merges them
sed -i 's/^max_clients = 2$/max_clients = 2\nreserved_clients = 0\nidle_timeout_s = 2\nmode = 0666/' "$E2E_WORK/s.conf"
chmod 755 "$E2E_WORK" # nobody reaches the socket (mode 0666) for the denied reload below
e2e_start "$E2E_WORK/s.conf" 15 --lcm-url memq://
# two idle connections hold both slots; each prints what it is told and when it closes
python3 - "$E2E_SOCK" >"$E2E_WORK/idle.txt" <<'PY' &
import socket, sys, time
socks = []
for _ in range(2):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(sys.argv[1])
    s.settimeout(8)
    socks.append(s)
t0 = time.monotonic()
for s in socks:
    data = b""
    while True:
        chunk = s.recv(4096)
        if not chunk:
            break
        data += chunk
    print("%.1f %s" % (time.monotonic() - t0, data.decode().strip().splitlines()[-1]))
PY
idle_pid=$!
E2E_PIDS+=($idle_pid)
sleep 0.5
if out=$(timeout 10 "$HEADINGD_BIN" status --socket "$E2E_SOCK" 2>&1); then
	fail "status succeeded with both slots held: $out"
fi
echo "status with both slots held: $out"
case $out in
*"no free client slot"*) ;;
*) fail "status does not say the daemon has no free client slot: $out" ;;
esac
wait "$idle_pid" || fail "the idle connections were not closed within 8 s"
cat "$E2E_WORK/idle.txt"
[ "$(grep -c 'idle_timeout_s' "$E2E_WORK/idle.txt")" = 2 ] || fail "the idle connections were not told why"
grep -q "no free client slot" "$E2E_WORK/daemon.log" || fail "the daemon did not log the refusal"
closed=$(e2e_status_field clients_idle_closed)
[ "$closed" = 2 ] || fail "status clients_idle_closed is $closed, not 2"
# /usr/bin/python3: nobody may not reach the python3 on our PATH (e.g. a pyenv shim in /root)
reply=$(timeout 10 setpriv --reuid=nobody --regid=nogroup --clear-groups /usr/bin/python3 -c '
import socket, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.settimeout(5)
s.connect(sys.argv[1])
f = s.makefile("rw")
f.readline()
f.write("{\"cmd\":\"reload\"}\n")
f.flush()
print(f.readline().strip())' "$E2E_SOCK") || fail "the client as nobody failed: $reply"
echo "reload as nobody: $reply"
case $reply in *ERROR*"permission denied"*) ;; *) fail "a reload from nobody was not denied: $reply" ;; esac
grep -q "socket: denied a state-changing command.*uid 65534" "$E2E_WORK/daemon.log" || fail "the denial is not logged"
denied=$(e2e_status_field commands_denied)
[ "$denied" = 1 ] || fail "status commands_denied is $denied, not 1"
echo "PASS: no free slot reported as such; idle connections closed with a reason after 2 s; a denied reload logged and counted"
