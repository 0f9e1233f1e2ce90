#!/usr/bin/env bash
# fetch-kernel.sh CACHE_DIR: make CACHE_DIR/current/{vmlinuz,modules/*.ko} hold Debian's own
# amd64 kernel and the modules the qemu I2C test loads (i2c-dev, i2c-stub and whatever they
# depend on), fetched with `apt-get download` from the configured Debian mirror.
#
# The kernel is never committed: it is downloaded at test time into the build tree, and the
# extracted result is cached per package name (a new Debian kernel ABI is a new name), so a
# second run costs nothing. The .deb itself is deleted after extraction (70 MB).
# No GPIO module is taken from the package: Debian builds its amd64 kernels without
# gpio-mockup and gpio-sim, so build-gpio-mock.sh compiles a test-only chip instead.
#
# Exit status: 0 ready; 2 the kernel cannot be obtained (no mirror, no package: the caller
# skips); 1 anything else (a real failure).
set -euo pipefail

cache=${1:?usage: fetch-kernel.sh CACHE_DIR}
modules=(i2c-dev i2c-stub)

mkdir -p "$cache"
cache=$(cd "$cache" && pwd)

# The meta package linux-image-amd64 depends on the current ABI's image, e.g.
# linux-image-6.1.0-58-amd64; HEADINGD_QEMU_KERNEL_PKG overrides (to pin a version).
pkg=${HEADINGD_QEMU_KERNEL_PKG:-}
if [ -z "$pkg" ]; then
	pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
		awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }')
fi
if [ -z "$pkg" ]; then
	echo "fetch-kernel: apt knows no linux-image-amd64 package (run apt-get update, or set" \
		"HEADINGD_QEMU_KERNEL_PKG=linux-image-<version>-amd64)" >&2
	exit 2
fi

dest="$cache/$pkg"
if [ -s "$dest/vmlinuz" ] && [ -f "$dest/.complete" ]; then
	ln -sfn "$pkg" "$cache/current"
	echo "fetch-kernel: using cached $pkg"
	exit 0
fi

work=$(mktemp -d "$cache/.fetch.XXXXXX")
trap 'rm -rf "$work"' EXIT

echo "fetch-kernel: downloading $pkg"
# apt-get download writes into the current directory. Running as root, apt warns that its
# sandbox user cannot write there; that warning is harmless.
if ! (cd "$work" && apt-get download -q "$pkg" >"$work/apt.log" 2>&1); then
	cat "$work/apt.log" >&2
	echo "fetch-kernel: apt-get download $pkg failed (no network to the Debian mirror?)" >&2
	exit 2
fi
deb=$(ls "$work"/*.deb)

# Extract only what is needed: the compressed data stream is read once per pass, so the
# first pass takes vmlinuz and the named modules, later passes only missing dependencies.
# Paths are matched by suffix so both /lib/modules and the merged /usr/lib/modules work.
extract() {
	dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$work/root" --wildcards "$@" 2>/dev/null || true
}

rm -rf "$dest.new"
mkdir -p "$work/root" "$dest.new/modules"
patterns=('./boot/vmlinuz-*')
for m in "${modules[@]}"; do
	patterns+=("*/kernel/*/${m}.ko*")
done
extract "${patterns[@]}"

vmlinuz=$(find "$work/root" -path '*/boot/vmlinuz-*' -type f | head -n1)
if [ -z "$vmlinuz" ]; then
	echo "fetch-kernel: $pkg holds no /boot/vmlinuz-*" >&2
	exit 1
fi
cp "$vmlinuz" "$dest.new/vmlinuz"

# A module file as found in the package, decompressed (busybox insmod and older kernels
# take plain ELF only).
module_take() {
	local name=$1 f
	f=$(find "$work/root" -type f \( -name "$name.ko" -o -name "$name.ko.xz" -o -name "$name.ko.zst" \
		-o -name "$name.ko.gz" \) | head -n1)
	[ -n "$f" ] || return 1
	case "$f" in
	*.ko.xz) xz -dc "$f" >"$dest.new/modules/$name.ko" ;;
	*.ko.zst) zstd -qdc "$f" >"$dest.new/modules/$name.ko" ;;
	*.ko.gz) gzip -dc "$f" >"$dest.new/modules/$name.ko" ;;
	*) cp "$f" "$dest.new/modules/$name.ko" ;;
	esac
}

# Dependencies come from each module's own modinfo "depends=" string (the package ships
# no modules.dep: depmod writes it at install time). Module names use '_' and '-'
# interchangeably; files use '-' for these drivers, so try both spellings.
todo=("${modules[@]}")
order=()
passes=0
while [ ${#todo[@]} -gt 0 ]; do
	missing=()
	for m in "${todo[@]}"; do
		module_take "$m" || module_take "${m//_/-}" || module_take "${m//-/_}" || missing+=("$m")
	done
	if [ ${#missing[@]} -gt 0 ]; then
		passes=$((passes + 1))
		if [ $passes -gt 3 ]; then
			echo "fetch-kernel: $pkg has no module ${missing[*]} (built in? then drop it)" >&2
			exit 1
		fi
		p=()
		for m in "${missing[@]}"; do
			p+=("*/kernel/*/${m}.ko*" "*/kernel/*/${m//_/-}.ko*")
		done
		extract "${p[@]}"
		continue
	fi
	next=()
	for m in "${todo[@]}"; do
		f="$dest.new/modules/$m.ko"
		[ -f "$f" ] || f="$dest.new/modules/${m//_/-}.ko"
		[ -f "$f" ] || f="$dest.new/modules/${m//-/_}.ko"
		order=("$m" "${order[@]}")
		deps=$(tr '\0' '\n' <"$f" | sed -n 's/^depends=//p' | head -n1)
		for d in ${deps//,/ }; do
			[ -f "$dest.new/modules/$d.ko" ] || [ -f "$dest.new/modules/${d//_/-}.ko" ] || next+=("$d")
		done
	done
	todo=(${next[@]+"${next[@]}"})
done

# Load order: dependencies first (each pass's modules were prepended, so reverse
# discovery order already puts dependencies first); drop duplicates.
printf '%s\n' "${order[@]}" | awk '!seen[$0]++' >"$dest.new/load-order"
echo "$pkg" >"$dest.new/package"
touch "$dest.new/.complete"
rm -rf "$dest"
mv "$dest.new" "$dest"
ln -sfn "$pkg" "$cache/current"
echo "fetch-kernel: $pkg ready ($(wc -l <"$dest/load-order") modules: $(tr '\n' ' ' <"$dest/load-order"))"
