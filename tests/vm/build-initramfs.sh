#!/usr/bin/env bash
# build-initramfs.sh OUT.cpio HEADINGD_BIN KERNEL_DIR [GPIO_MOCK_KO]: a small initramfs (uncompressed newc
# cpio: nothing to decompress under emulation) holding busybox, the headingd binary and
# every shared library either links (found with ldd, so a sanitizer build brings its
# runtime along), the kernel modules fetched by fetch-kernel.sh, and the test scripts
# init + vm-test.sh + gpio-test.sh from this directory, and GPIO_MOCK_KO (built by
# build-gpio-mock.sh) when given; without it, $HEADINGD_QEMU_GPIO_WHY (the reason) goes in
# /lib/modules/gpio/why for the VM to report the GPIO checks as not run.
set -euo pipefail

out=${1:?usage: build-initramfs.sh OUT.cpio HEADINGD_BIN KERNEL_DIR}
headingd_bin=${2:?}
kernel_dir=${3:?}
gpio_mock=${4:-}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

busybox=${HEADINGD_QEMU_BUSYBOX:-}
if [ -z "$busybox" ]; then
	for b in /bin/busybox /usr/bin/busybox; do
		[ -x "$b" ] && busybox=$b && break
	done
fi
[ -n "$busybox" ] || { echo "build-initramfs: no busybox (apt-get install busybox-static)" >&2; exit 1; }
for applet in i2cget i2cset insmod rmmod awk timeout; do
	"$busybox" --list | grep -x "$applet" >/dev/null ||
		{ echo "build-initramfs: $busybox lacks the $applet applet" >&2; exit 1; }
done

root=$(mktemp -d "${TMPDIR:-/tmp}/headingd-initramfs.XXXXXX")
trap 'rm -rf "$root"' EXIT
mkdir -p "$root"/{bin,sbin,etc,proc,sys,dev,tmp,run,lib/modules,usr/bin,usr/sbin,usr/lib}

# A file and, for a dynamic executable, the libraries it needs, at the same paths (the
# loader's own path included: ldd prints it without "=>").
copy_with_libs() {
	local src=$1 dst=$2 lib
	cp -L "$src" "$root/$dst"
	chmod 755 "$root/$dst"
	{ ldd "$src" 2>/dev/null || true; } | awk '/=> \// { print $3 } /^[[:space:]]*\// { print $1 }' |
		while read -r lib; do
			[ -e "$root/$lib" ] && continue
			mkdir -p "$root/$(dirname "$lib")"
			cp -L "$lib" "$root/$lib"
			# A library found through a build-tree RUNPATH (e.g. tools/scripts/check-gpiod2.sh's
			# libgpiod 2.x under /tmp/...) would be hidden in the VM by the tmpfs /init
			# mounts there: put a copy on the loader's default path too.
			case "$lib" in
			/lib/* | /lib64/* | /usr/lib/* | /usr/lib64/*) ;;
			*) cp -L "$lib" "$root/usr/lib/$(basename "$lib")" ;;
			esac
		done
}

copy_with_libs "$busybox" bin/busybox
copy_with_libs "$headingd_bin" bin/headingd
# busybox-static's awk is built without math (no atan2/sqrt): the expected headings are
# computed with the host's mawk (Debian priority "required"), copied in as /bin/mathawk.
mathawk=
for a in mawk gawk; do
	if command -v "$a" >/dev/null && "$a" 'BEGIN { exit !(atan2(0, -1) > 3.14) }'; then
		mathawk=$(command -v "$a")
		break
	fi
done
[ -n "$mathawk" ] || { echo "build-initramfs: no awk with math functions (apt-get install mawk)" >&2; exit 1; }
copy_with_libs "$mathawk" bin/mathawk
# The loader is looked up by its canonical path in the ELF header; on a merged-/usr host
# ldd may print /lib64/ld-linux-x86-64.so.2 or the /usr path: keep both spellings.
if [ -e "$root/lib64/ld-linux-x86-64.so.2" ] && [ ! -e "$root/usr/lib64" ]; then
	ln -s ../lib64 "$root/usr/lib64"
fi

cp "$kernel_dir"/modules/*.ko "$root/lib/modules/"
cp "$kernel_dir/load-order" "$root/lib/modules/load-order"
mkdir -p "$root/lib/modules/gpio"
if [ -n "$gpio_mock" ]; then
	cp "$gpio_mock" "$root/lib/modules/gpio/headingd_gpio_mock.ko"
else
	echo "${HEADINGD_QEMU_GPIO_WHY:-no GPIO mock module was given to build-initramfs.sh}" >"$root/lib/modules/gpio/why"
fi

install -m 755 "$here/init" "$root/init"
install -m 755 "$here/vm-test.sh" "$root/vm-test.sh"
install -m 644 "$here/gpio-test.sh" "$root/gpio-test.sh"

# Users and groups for the daemon's socket ownership and peer checks (glibc >= 2.34 has
# the "files" NSS backend built in, so no libnss_files is needed).
printf 'root:x:0:0:root:/root:/bin/sh\nnobody:x:65534:65534:nobody:/nonexistent:/bin/false\n' \
	>"$root/etc/passwd"
printf 'root:x:0:\nnogroup:x:65534:\n' >"$root/etc/group"

mkdir -p "$(dirname "$out")"
(cd "$root" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) >"$out.tmp"
mv "$out.tmp" "$out"
echo "build-initramfs: $out ($(du -h "$out" | cut -f1))"
