#!/usr/bin/env bash
# build-gpio-mock.sh KERNEL_DIR: build tests/vm/gpio-mock/headingd_gpio_mock.ko for the
# kernel fetch-kernel.sh put in KERNEL_DIR, into KERNEL_DIR/gpio/.
#
# Why a module of our own: Debian's amd64 kernels are built without gpio-mockup, gpio-sim
# and gpio-virtio (CONFIG_GPIO_MOCKUP/SIM/VIRTIO are "not set" in bookworm's 6.1 and 6.12
# configs), and qemu's pc machine has no GPIO controller those kernels drive. So the mock
# chip is compiled here against the same kernel's linux-headers package (plus its -common
# headers and linux-kbuild, all fetched with `apt-get download` and only extracted, never
# installed), with the compiler the kernel was built with (gcc-12 on bookworm).
#
# Cached: the result is reused while the module source and the kernel are unchanged.
# Exit status: 0 built (or cached); 2 cannot be had (no mirror, no headers package, no
# gcc-12/make: the caller skips the GPIO checks and says why); 1 the build failed.
set -euo pipefail

kernel_dir=${1:?usage: build-gpio-mock.sh KERNEL_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src="$here/gpio-mock"
kernel_dir=$(cd "$kernel_dir" && pwd -P)
out="$kernel_dir/gpio"

pkg=$(cat "$kernel_dir/package")
abi=${pkg#linux-image-}
stamp=$(cat "$src/headingd_gpio_mock.c" "$src/Kbuild" "$0" | sha256sum | cut -c1-16)
if [ -f "$out/headingd_gpio_mock.ko" ] && [ "$(cat "$out/stamp" 2>/dev/null)" = "$stamp" ]; then
	echo "build-gpio-mock: using cached $out/headingd_gpio_mock.ko"
	exit 0
fi

for tool in make apt-get dpkg-deb; do
	command -v "$tool" >/dev/null || { echo "build-gpio-mock: $tool not installed" >&2; exit 2; }
done

work=$(mktemp -d "${TMPDIR:-/tmp}/headingd-gpio-mock.XXXXXX")
trap 'rm -rf "$work"' EXIT

# linux-headers-ABI depends on linux-headers-ABI-common(-rt) and linux-kbuild-X.Y; take the
# names from apt so a new ABI needs no edit here.
hdr="linux-headers-$abi"
deps=$(apt-cache depends "$hdr" 2>/dev/null |
	awk '$1 == "Depends:" && ($2 ~ /^linux-headers-/ || $2 ~ /^linux-kbuild-/) { print $2 }')
if [ -z "$deps" ]; then
	echo "build-gpio-mock: apt knows no $hdr (run apt-get update)" >&2
	exit 2
fi
if ! (cd "$work" && apt-get download -q "$hdr" $deps >"$work/apt.log" 2>&1); then
	cat "$work/apt.log" >&2
	echo "build-gpio-mock: apt-get download $hdr $deps failed (no network to the Debian mirror?)" >&2
	exit 2
fi
mkdir -p "$work/root"
for deb in "$work"/*.deb; do
	dpkg-deb -x "$deb" "$work/root"
done
kdir="$work/root/usr/src/$hdr"
[ -f "$kdir/Makefile" ] || { echo "build-gpio-mock: $hdr holds no /usr/src/$hdr/Makefile" >&2; exit 1; }
# The flavour's Makefile includes the -common one by absolute path (/usr/src/...): point it
# at the extracted copy. Everything else in the packages is relative.
sed -i "s|^include /usr/src/|include $work/root/usr/src/|" "$kdir/Makefile"

# The kernel's own compiler (CC in .kernelvariables, e.g. gcc-12): a module built by another
# gcc may load, but it is not what Debian supports.
cc=$(sed -n 's/^CC = .*)\(gcc-[0-9]*\)$/\1/p' "$kdir/.kernelvariables" | head -n1)
if [ -n "$cc" ] && ! command -v "$cc" >/dev/null; then
	echo "build-gpio-mock: the kernel was built with $cc, which is not installed (apt-get install $cc)" >&2
	exit 2
fi

cp "$src/headingd_gpio_mock.c" "$src/Kbuild" "$work/"
if ! make -C "$kdir" M="$work" modules >"$work/build.log" 2>&1 || [ ! -f "$work/headingd_gpio_mock.ko" ]; then
	cat "$work/build.log" >&2
	echo "build-gpio-mock: building the module against $hdr failed" >&2
	exit 1
fi
rm -rf "$out.new"
mkdir -p "$out.new"
cp "$work/headingd_gpio_mock.ko" "$out.new/"
echo "$stamp" >"$out.new/stamp"
rm -rf "$out"
mv "$out.new" "$out"
echo "build-gpio-mock: built $out/headingd_gpio_mock.ko against $hdr"
