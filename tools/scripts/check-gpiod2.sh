#!/usr/bin/env bash
# Build headingd's GPIO module against libgpiod 2.x and run test_gpio_lines with it.
#   tools/scripts/check-gpiod2.sh [BUILD_DIR]      (default build-gpiod2/)
# bookworm ships libgpiod 1.6 (the tested path); newer systems ship 2.x, for which CMake compiles
# src/sensor/gpio_line_handle_v2.c instead of gpio_line_handle_v1.c. This fetches libgpiod-dev and libgpiod3
# 2.1.3 from bookworm-backports with apt-get download (a private apt list: the system's sources
# are not changed), unpacks them into BUILD_DIR/gpiod2, and builds with them first on
# PKG_CONFIG_PATH. test_gpio_lines needs no /dev/gpiochip*: it checks parsing and the error paths;
# line requests and edge events on real lines are not exercised by it.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
dir=${1:-$top/build-gpiod2}
version=${HEADINGD_GPIOD2_VERSION:-2.1.3-1~bpo12+1}
mirror=${HEADINGD_DEBIAN_MIRROR:-http://deb.debian.org/debian}
apt_dir="$dir/apt"
prefix="$dir/gpiod2"
mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$prefix/debs"
echo "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $mirror bookworm-backports main" >"$apt_dir/sources.list"
apt_opts=(-o Dir::Etc::SourceList="$apt_dir/sources.list" -o Dir::Etc::SourceParts=/dev/null
	-o Dir::State::Lists="$apt_dir/lists" -o Dir::Cache="$apt_dir/cache"
	-o APT::Architectures::="$(dpkg --print-architecture)" -o Debug::NoLocking=1)
if ! ls "$prefix"/debs/libgpiod3_*.deb >/dev/null 2>&1; then
	apt-get "${apt_opts[@]}" update -qq
	(cd "$prefix/debs" && apt-get "${apt_opts[@]}" download -q "libgpiod-dev=$version" "libgpiod3=$version" 2>&1 | grep -v unsandboxed || true)
fi
for deb in "$prefix"/debs/*.deb; do dpkg-deb -x "$deb" "$prefix"; done
pcdir="$prefix/usr/lib/$(dpkg-architecture -qDEB_HOST_MULTIARCH)/pkgconfig"
sed -i "s|^prefix=/usr\$|prefix=$prefix/usr|" "$pcdir/libgpiod.pc"
PKG_CONFIG_PATH="$pcdir" cmake -S "$top" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
# The backend is chosen at configure time: exactly the 2.x one must be in the build.
{ grep -q 'gpio_line_handle_v2\.c\.o' "$dir/build.ninja" && ! grep -q 'gpio_line_handle_v1\.c\.o' "$dir/build.ninja"; } ||
	{ echo "check-gpiod2: the build did not pick the libgpiod 2 backend (src/sensor/gpio_line_handle_v2.c)" >&2; exit 1; }
cmake --build "$dir" -j "$(nproc)" --target test_gpio_lines headingd
# ldd's output is captured first: `ldd | grep -q` under pipefail fails at random when grep exits
# on the first match and ldd dies of SIGPIPE writing the rest (it failed a CI run that way).
linked=$(ldd "$dir/tests/test_gpio_lines")
grep "$prefix/.*libgpiod.so.3" >/dev/null <<<"$linked" ||
	{ echo "check-gpiod2: test_gpio_lines is not linked against $prefix's libgpiod.so.3; ldd says:" >&2
	  echo "$linked" >&2; exit 1; }
echo "== libgpiod $version: test_gpio_lines"
"$dir/tests/test_gpio_lines"
# Line requests and edge events need a GPIO chip: the VM test has one (tests/vm/gpio-mock).
echo "== libgpiod $version: real-kernel VM test (disruptor and data-ready lines on a mock chip)"
# The release tree's kernel download is reused when it is there (tools/scripts/test.sh ran it first).
cache="$top/build/qemu-i2c-stub/kernel-cache"
[ -d "$cache" ] || cache="$dir/qemu-i2c-stub/kernel-cache"
HEADINGD_BIN="$dir/headingd" HEADINGD_BINARY_DIR="$dir" HEADINGD_SOURCE_DIR="$top" HEADINGD_QEMU_CACHE="$cache" \
	bash "$top/tests/vm/test_qemu_i2c_stub.sh"
