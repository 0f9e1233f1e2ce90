#!/usr/bin/env bash
# Install headingd's .deb into a throwaway Debian bookworm root, use it, purge it, and check
# that dpkg put and removed exactly what it should.
#   tools/packaging/test-deb.sh WORK_DIR DEB...
# WORK_DIR holds the cached minimal root (debootstrap --variant=minbase bookworm, made once,
# ~1 min; kept as WORK_DIR/bookworm-minbase.tar) and the scratch roots. For each DEB a fresh
# root is unpacked from the cache; apt-get installs the package there, so the dependencies that
# dpkg-shlibdeps wrote must resolve from Debian's archive, then:
#   - lintian (on this machine) reports no error or warning that tools/packaging/lintian-explained
#     does not explain;
#   - the files are where the unit and the README say; the config is a registered conffile;
#   - the postinst made the headingd user and put it in the i2c group (created beforehand,
#     as Raspberry Pi OS has it), and not in a gpio group the system does not have;
#   - deb-systemd-helper knows the unit and it is not enabled; an admin's enablement survives
#     dpkg -r and a reinstall, and purge takes it away;
#   - `headingd probe --bus sim` and `headingd declination` (the installed WMM model) run;
#   - dpkg -r keeps the edited conffile, dpkg --purge removes it, /etc/headingd and
#     /var/lib/headingd, and every other file the package had; only the system user stays
#     (Debian keeps system users on purge).
# A foreign-architecture package (arm64 on an amd64 machine) goes into the same amd64 root
# with the architecture added (apt pulls the :arm64 libraries) and runs under qemu-user
# (qemu-aarch64-static -L / ..., copied into the root: this container has no binfmt_misc).
# Needs root (chroot) and the network to Debian's mirror. Prints "N passed, N failed".
set -euo pipefail
work=${1:?usage: $0 WORK_DIR DEB...}
shift
[ $# -gt 0 ] || { echo "usage: $0 WORK_DIR DEB..." >&2; exit 2; }
mirror=${HEADINGD_DEBIAN_MIRROR:-http://deb.debian.org/debian}
mkdir -p "$work"
cache="$work/bookworm-minbase.tar"
passed=0
failed=0
ok() { passed=$((passed + 1)); echo "ok: $*"; }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }

if [ ! -f "$cache" ]; then
	echo "test-deb: creating the bookworm root cache $cache (debootstrap, once)"
	rm -rf "$work/cache-root"
	start=$SECONDS
	debootstrap --variant=minbase bookworm "$work/cache-root" "$mirror" >"$work/debootstrap.log" 2>&1 ||
		{ tail -20 "$work/debootstrap.log"; echo "test-deb: debootstrap failed (log: $work/debootstrap.log)" >&2; exit 1; }
	tar -C "$work/cache-root" -cf "$cache.tmp" . && mv "$cache.tmp" "$cache"
	rm -rf "$work/cache-root"
	echo "test-deb: root cache made in $((SECONDS - start)) s"
fi

explained="$(dirname "$0")/lintian-explained"
# lintian_check DEB: every E:/W: tag of lintian's report is one lintian-explained explains.
lintian_check() {
	local deb=$1 name report tag why line
	name=$(basename "$deb")
	command -v lintian >/dev/null || { bad "$name: lintian is not installed (tools/scripts/install-deps.sh)"; return; }
	# --fail-on none: the verdict is ours (below); a non-zero exit is lintian itself failing.
	local rc=0
	report=$(lintian --allow-root --fail-on none "$deb" 2>&1) || rc=$?
	check "$name: lintian ran (exit $rc)" test "$rc" = 0
	[ "$rc" = 0 ] || printf '%s\n' "$report"
	while read -r line; do
		tag=${line%%#*}
		tag=${tag//[[:space:]]/}
		why=${line#*#}
		[ -n "$tag" ] || continue
		[ "$why" != "$line" ] && [ -n "${why// /}" ] || bad "lintian-explained: '$tag' has no reason after '#'"
	done < <(grep -v '^#' "$explained")
	local unexplained=""
	while read -r line; do
		tag=$(awk '{ print $3 }' <<<"$line")
		if grep -qE "^$tag[[:space:]]+#" "$explained"; then
			echo "lintian (explained in lintian-explained): $line"
		else
			unexplained="$unexplained"$'\n'"$line"
		fi
	done < <(grep -E '^[EW]: ' <<<"$report" || true)
	check "$name: lintian reports no unexplained error or warning${unexplained:+:$unexplained}" test -z "$unexplained"
}

test_one() {
	local deb=$1 arch name root run
	arch=$(dpkg-deb -f "$deb" Architecture)
	name=$(basename "$deb")
	lintian_check "$deb"
	root=$(mktemp -d "$work/root-$arch.XXXXXX")
	echo "== package test: $name in a fresh bookworm root ($root)"
	tar -C "$root" -xf "$cache"
	cp /etc/resolv.conf "$root/etc/resolv.conf"
	cp "$deb" "$root/tmp/$name"
	run=()
	if [ "$arch" != "$(dpkg --print-architecture)" ]; then
		local qemu
		case "$arch" in arm64) qemu=qemu-aarch64-static ;; armhf) qemu=qemu-arm-static ;; *) qemu="" ;; esac
		[ -n "$qemu" ] && command -v "$qemu" >/dev/null ||
			{ bad "$name: no qemu-user for $arch"; rm -rf "$root"; return; }
		cp "$(command -v "$qemu")" "$root/usr/bin/"
		chroot "$root" dpkg --add-architecture "$arch"
		run=("/usr/bin/$qemu" -L /)
	fi
	# The Raspberry Pi OS hardware group for I2C; gpio is left absent on purpose.
	chroot "$root" groupadd --system i2c
	chroot "$root" find / -xdev \( -path /proc -o -path /var/lib/apt -o -path /var/cache -o -path /var/log \) -prune -o -print 2>/dev/null | sort >"$root.before"

	local start=$SECONDS
	if chroot "$root" sh -c "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends /tmp/$name" >"$root.apt.log" 2>&1; then
		ok "$name: apt-get install resolved the dependencies and configured it ($((SECONDS - start)) s)"
	else
		tail -20 "$root.apt.log"
		bad "$name: apt-get install"
		rm -rf "$root" "$root".*
		return
	fi
	check "$name: dpkg says installed" sh -c "chroot '$root' dpkg-query -W -f='\${Status}' headingd | grep -qx 'install ok installed'"
	local f
	for f in /usr/bin/headingd /lib/systemd/system/headingd.service /usr/lib/sysusers.d/headingd.conf \
		/etc/headingd/headingd.conf /usr/share/headingd/sim.conf \
		/usr/share/headingd/magnetic/wmm2025.wmm /usr/share/headingd/magnetic/wmm2025.wmm.cof \
		/usr/share/headingd/lcm/heading_t.lcm /usr/share/headingd/lcm/raw_sample_t.lcm \
		/usr/share/headingd/lcm/python/headingd/heading_t.py /usr/share/headingd/lcm/c/headingd_heading_t.h \
		/usr/share/doc/headingd/examples/subscribe_heading.py /usr/share/doc/headingd/examples/subscribe_heading_tool.c \
		/usr/share/doc/headingd/README.md /usr/share/doc/headingd/copyright \
		/usr/share/doc/headingd/changelog.Debian.gz /usr/share/man/man8/headingd.8.gz \
		/usr/share/man/man5/headingd.conf.5.gz /usr/share/bash-completion/completions/headingd; do
		check "$name: has $f" test -f "$root$f"
	done
	check "$name: /etc/headingd/headingd.conf is a conffile" sh -c \
		"chroot '$root' dpkg-query -W -f='\${Conffiles}\n' headingd | grep -q '^ /etc/headingd/headingd.conf '"
	check "$name: unit points at the installed binary and config" \
		grep -q '^ExecStart=/usr/bin/headingd run --config /etc/headingd/headingd.conf$' "$root/lib/systemd/system/headingd.service"
	check "$name: postinst created the headingd system user" sh -c "chroot '$root' getent passwd headingd | grep -q ':/usr/sbin/nologin$'"
	check "$name: headingd is in group i2c" sh -c "chroot '$root' id -nG headingd | tr ' ' '\n' | grep -qx i2c"
	check "$name: no gpio group was invented" sh -c "! chroot '$root' getent group gpio"
	local wants=/etc/systemd/system/multi-user.target.wants/headingd.service
	check "$name: deb-systemd-helper recorded the unit" \
		test -f "$root/var/lib/systemd/deb-systemd-helper-enabled/headingd.service.dsh-also"
	check "$name: the unit is not enabled on install" test ! -e "$root$wants" -a ! -L "$root$wants"
	check "$name: the installed bash completion registers for headingd" chroot "$root" bash -c \
		'. /usr/share/bash-completion/completions/headingd && complete -p headingd | grep -q _headingd'

	local out
	out=$(chroot "$root" "${run[@]}" /usr/bin/headingd probe --bus sim 2>&1) && rc=0 || rc=$?
	check "$name: headingd probe --bus sim exits 0" test "$rc" = 0
	check "$name: probe names the part and reads a field" sh -c "printf '%s\n' \"\$1\" | grep -q '^part: *LSM303' && printf '%s\n' \"\$1\" | grep -q '^mag: .* uT'" _ "$out"
	[ "$rc" = 0 ] || printf '%s\n' "$out"
	# The installed model (no build tree here): Nashua NH 2026-01-01, WMM2025 says -13.91 deg.
	out=$(chroot "$root" "${run[@]}" /usr/bin/headingd declination --lat 42.77 --lon -71.47 --date 2026-01-01 --json 2>&1) || true
	check "$name: declination from /usr/share/headingd/magnetic is -13.91 deg (+-0.01)" python3 -c '
import json, sys
try:
    j = json.loads(sys.argv[1])
    good = j["model_dir"] == "/usr/share/headingd/magnetic" and abs(j["declination_deg"] + 13.913) < 0.01
except (ValueError, KeyError, TypeError):
    good = False
if not good:
    print(sys.argv[1])
sys.exit(0 if good else 1)' "$out"

	chroot "$root" dpkg-query -L headingd | sort >"$root.files"
	echo "# local edit" >>"$root/etc/headingd/headingd.conf" || true
	mkdir -p "$root/var/lib/headingd" && echo '{}' >"$root/var/lib/headingd/calibration.json"
	# The admin enables the service: the link systemctl enable makes (no systemd in this root).
	mkdir -p "$root$(dirname "$wants")"
	ln -s /lib/systemd/system/headingd.service "$root$wants"
	check "$name: dpkg -r" chroot "$root" dpkg -r headingd >/dev/null
	check "$name: remove keeps the edited conffile" grep -q '^# local edit$' "$root/etc/headingd/headingd.conf"
	check "$name: remove takes the binary" test ! -e "$root/usr/bin/headingd"
	check "$name: reinstall" chroot "$root" dpkg -i "/tmp/$name" >/dev/null
	check "$name: the admin's enablement survived remove and reinstall" test -L "$root$wants"
	check "$name: dpkg -r again" chroot "$root" dpkg -r headingd >/dev/null
	check "$name: dpkg --purge" chroot "$root" dpkg --purge headingd >/dev/null
	check "$name: purge removes /etc/headingd" test ! -e "$root/etc/headingd"
	check "$name: purge removes /var/lib/headingd" test ! -e "$root/var/lib/headingd"
	check "$name: purge removes the enablement link" test ! -e "$root$wants" -a ! -L "$root$wants"
	local left=""
	while read -r f; do
		[ -e "$root$f" ] || continue
		# Shared directories (/usr/bin, /lib/systemd/system ...) stay; so does any file another package has.
		[ -d "$root$f" ] && grep -qx "$f" "$root.before" && continue
		[ -d "$root$f" ] && [ -n "$(ls -A "$root$f")" ] && continue
		left="$left $f"
	done <"$root.files"
	check "$name: purge leaves none of the package's files${left:+ (left:$left)}" test -z "$left"
	chroot "$root" find / -xdev \( -path /proc -o -path /var/lib/apt -o -path /var/cache -o -path /var/log -o -path /var/lib/dpkg \) -prune -o -print 2>/dev/null | grep -i headingd | grep -v '^/tmp/' >"$root.left" || true
	check "$name: no path named headingd is left but the kept user's" test ! -s "$root.left"
	[ -s "$root.left" ] && cat "$root.left"
	check "$name: the headingd system user stays (policy)" chroot "$root" getent passwd headingd >/dev/null
	rm -rf "$root" "$root".*
}

for deb in "$@"; do
	test_one "$(readlink -f "$deb")"
done
echo "packaging: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
