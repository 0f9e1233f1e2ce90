#!/usr/bin/env bash
# test_systemd_units: the shipped systemd units must be clean and hardened.
#  1. `systemd-analyze verify` on headingd.service prints nothing at all (it exits 0 on unknown
#     keys and many mistakes, so any output line fails the test). ExecStart is pointed at the
#     built binary ($HEADINGD_BIN) in a temp copy so verify can resolve it.
#  2. `systemd-analyze security --offline=yes`: overall exposure at most 2.0.
#  3. The directives the daemon issue requires are present (and PrivateDevices= is not).
#  4. headingd.sysusers is accepted by systemd-sysusers in a temp root and creates the user in
#     i2c and gpio.
# A self-check proves the verify step can fail here: a copy with a bogus key must produce output.
set -euo pipefail

src="${HEADINGD_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
unit="$src/systemd/headingd.service"
sysusers="$src/systemd/headingd.sysusers"

if ! command -v systemd-analyze >/dev/null 2>&1; then
	echo "SKIP: systemd-analyze not installed (tools/scripts/install-deps.sh installs the systemd package)"
	exit 0
fi

tmp="$(mktemp -d /tmp/headingd-units-XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() {
	echo "FAIL: $*"
	failures=$((failures + 1))
}

bin="${HEADINGD_BIN:-}"
if [ -z "$bin" ] || [ ! -x "$bin" ]; then
	# verify only needs an executable at the path; the unit is what is under test.
	bin="$tmp/headingd"
	printf '#!/bin/sh\nexit 0\n' >"$bin"
	chmod +x "$bin"
fi
# The unit name must stay headingd.service (verify and security key off it).
mkdir -p "$tmp/unit" "$tmp/bogus"
sed "s|^ExecStart=/usr/bin/headingd |ExecStart=$bin |" "$unit" >"$tmp/unit/headingd.service"
grep -q "^ExecStart=$bin run --config /etc/headingd/headingd.conf$" "$tmp/unit/headingd.service" ||
	fail "ExecStart is not '/usr/bin/headingd run --config /etc/headingd/headingd.conf'"

# --- 1. verify: no output at all -------------------------------------------------------------
verify_out="$(cd "$tmp/unit" && systemd-analyze verify ./headingd.service 2>&1)" || true
if [ -n "$verify_out" ]; then
	fail "systemd-analyze verify printed:"
	printf '%s\n' "$verify_out" | sed 's/^/    /'
else
	echo "ok: systemd-analyze verify is silent"
fi
# self-check: the same run on a unit with an unknown key must complain
sed 's/^\[Service\]$/[Service]\nNoSuchDirectiveForTest=1/' "$tmp/unit/headingd.service" >"$tmp/bogus/headingd.service"
bogus_out="$(cd "$tmp/bogus" && systemd-analyze verify ./headingd.service 2>&1)" || true
if grep -q "NoSuchDirectiveForTest" <<<"$bogus_out"; then
	echo "ok: verify self-check (an unknown key is reported)"
else
	fail "verify self-check: an unknown key went unreported, so step 1 proves nothing here"
fi

# --- 2. security exposure ---------------------------------------------------------------------
sec_out="$(cd "$tmp/unit" && systemd-analyze security --offline=yes ./headingd.service 2>&1)" || true
exposure="$(printf '%s\n' "$sec_out" | sed -n 's/.*Overall exposure level for headingd.service: \([0-9.]*\).*/\1/p' | head -n1)"
if [ -z "$exposure" ]; then
	fail "no 'Overall exposure level' in systemd-analyze security output:"
	printf '%s\n' "$sec_out" | tail -n 20 | sed 's/^/    /'
elif awk -v e="$exposure" 'BEGIN { exit !(e <= 2.0) }'; then
	echo "ok: security exposure $exposure (limit 2.0)"
else
	fail "security exposure $exposure > 2.0; what counts:"
	printf '%s\n' "$sec_out" | grep '✗' | sed 's/^/    /'
fi

# --- 3. required directives ---------------------------------------------------------------------
required=(
	"Type=notify" "NotifyAccess=main" "WatchdogSec=" "Restart=on-failure" "RestartSec="
	"User=headingd" "Group=headingd" "SupplementaryGroups=i2c gpio"
	"DevicePolicy=closed" "DeviceAllow=char-i2c rw" "DeviceAllow=char-gpiochip rw"
	"StateDirectory=headingd" "RuntimeDirectory=headingd" "ConfigurationDirectory=headingd"
	"ProtectSystem=strict" "ProtectHome=yes" "PrivateTmp=yes" "NoNewPrivileges=yes"
	"CapabilityBoundingSet=" "SystemCallFilter=@system-service" "MemoryDenyWriteExecute=yes"
	"RestrictAddressFamilies=AF_UNIX AF_INET AF_NETLINK"
	"ExecReload=/bin/kill -HUP \$MAINPID"
)
for d in "${required[@]}"; do
	# a line starting with the directive (WatchdogSec= takes any value)
	awk -v d="$d" 'index($0, d) == 1 { found = 1 } END { exit !found }' "$unit" ||
		fail "missing directive: $d"
done
if grep -q '^PrivateDevices=' "$unit"; then
	fail "PrivateDevices= hides /dev/i2c-* and /dev/gpiochip*: use DevicePolicy=closed + DeviceAllow="
fi
if grep -q '^CapabilityBoundingSet=.\+' "$unit"; then
	fail "CapabilityBoundingSet= must be empty: the daemon needs no capabilities"
fi
[ "$failures" -eq 0 ] && echo "ok: required directives present"

# --- 4. sysusers ------------------------------------------------------------------------------------
if command -v systemd-sysusers >/dev/null 2>&1; then
	mkdir -p "$tmp/root/etc"
	if ! sysusers_out="$(systemd-sysusers --root="$tmp/root" "$sysusers" 2>&1)"; then
		fail "systemd-sysusers rejected $sysusers:"
		printf '%s\n' "$sysusers_out" | sed 's/^/    /'
	fi
	grep -q '^headingd:' "$tmp/root/etc/passwd" || fail "sysusers did not create user headingd"
	for g in i2c gpio; do
		grep -q "^$g:x:[0-9]*:.*headingd" "$tmp/root/etc/group" || fail "headingd is not a member of $g"
	done
	grep -q '^headingd:' "$tmp/root/etc/group" || fail "sysusers did not create group headingd"
	[ "$failures" -eq 0 ] && echo "ok: sysusers creates headingd in i2c and gpio"
else
	echo "note: systemd-sysusers not installed; sysusers file not checked"
fi

if [ "$failures" -ne 0 ]; then
	echo "$failures check(s) failed"
	exit 1
fi
echo "all unit checks passed"
