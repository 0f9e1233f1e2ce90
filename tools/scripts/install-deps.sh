#!/usr/bin/env bash
# Install headingd's build and test dependencies from Debian bookworm (the same packages
# Raspberry Pi OS bookworm has). Idempotent: installs only what is missing.
#
#   tools/scripts/install-deps.sh                       native build and test dependencies
#   tools/scripts/install-deps.sh --cross ARCH DIR      also a cross build for ARCH (arm64 or armhf):
#       the cross compiler, qemu-user, the :ARCH -dev packages, and in DIR (the cross build
#       tree's cross-extra/) the packages that cannot be co-installed (see below).
set -euo pipefail

packages=(
	build-essential cmake ninja-build pkg-config git python3
	liblcm-dev liblcm-bin libglib2.0-dev         # LCM (lcm.pc requires glib)
	libgeographiclib-dev                          # World Magnetic Model, UTM convergence
	libgpiod-dev gpiod                            # data-ready and disruptor GPIO lines (1.6 API)
	libinih-dev libjansson-dev libsystemd-dev     # config, JSON, sd_notify
	liblapacke-dev liblapack-dev libblas-dev      # eigen/least-squares solves in the fits
	systemd                                       # systemd-analyze for unit checks
	iproute2 util-linux                           # private network namespaces for LCM tests
	clang libclang-rt-14-dev                      # libFuzzer (tools/scripts/fuzz.sh)
	qemu-system-x86 busybox-static cpio mawk      # the real-kernel i2c-stub VM test (tests/vm)
	make gcc-12                                   # its mock GPIO chip module, built against the VM kernel
	python3-pip python3-venv                     # the Python LCM subscriber test (pip lcm)
	dpkg-dev file                                 # CPack DEB: dpkg-shlibdeps, file
	debootstrap                                   # throwaway bookworm root for the package test
	lintian groff-base                            # the package test's lintian run; man page checks (groff)
)
cross_arch=""
cross_dir=""
if [ "${1:-}" = "--cross" ]; then
	cross_arch=${2:?usage: $0 --cross arm64|armhf BUILD_DIR}
	cross_dir=${3:?usage: $0 --cross arm64|armhf BUILD_DIR}
	case "$cross_arch" in
		arm64) triplet=aarch64-linux-gnu ;;
		armhf) triplet=arm-linux-gnueabihf ;;
		*) echo "install-deps: unsupported architecture $cross_arch (arm64, armhf)" >&2; exit 2 ;;
	esac
	# Multi-Arch: same, so co-installable with the native ones. libgeographiclib23 is the
	# runtime library only: libgeographiclib-dev is not Multi-Arch: same (extracted below).
	packages+=(crossbuild-essential-"$cross_arch" qemu-user-static)
	for p in libgpiod-dev libinih-dev libjansson-dev libsystemd-dev liblapacke-dev liblapack-dev \
		libblas-dev libglib2.0-dev libgeographiclib23 libstdc++6 libc6; do
		packages+=("$p:$cross_arch")
	done
fi
if [ "${HEADINGD_DEPS_EXTRA:-}" != "" ]; then
	read -r -a extra <<<"$HEADINGD_DEPS_EXTRA"
	packages+=("${extra[@]}")
fi

if [ -n "$cross_arch" ] && ! { dpkg --print-architecture; dpkg --print-foreign-architectures; } | grep -x "$cross_arch" >/dev/null; then
	[ "$(id -u)" -eq 0 ] || { echo "install-deps: run as root to add architecture $cross_arch" >&2; exit 1; }
	dpkg --add-architecture "$cross_arch"
	apt-get update -qq
fi

missing=()
for p in "${packages[@]}"; do
	dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep "install ok installed" >/dev/null || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
	echo "install-deps: all ${#packages[@]} packages present"
elif [ "$(id -u)" -ne 0 ]; then
	echo "install-deps: missing ${missing[*]}; run as root (sudo $0 $*)" >&2
	exit 1
else
	echo "install-deps: installing ${missing[*]}"
	export DEBIAN_FRONTEND=noninteractive
	apt-get update -qq
	apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ -n "$cross_arch" ] || exit 0
# liblcm1 and liblcm-dev (and liblcm-bin, which liblcm-dev depends on) are not Multi-Arch: same
# in bookworm, nor is libgeographiclib-dev: installing the :ARCH ones would remove the native
# ones (and the native lcm-gen). Unpack them into a private prefix instead and point their
# pkg-config files there. dpkg -S does not know these files, so the cross package's dependency
# on liblcm1 is taken from liblcm1's own shlibs file (CMakeLists.txt reads it).
extra="$cross_dir/cross-extra"
stamp="$extra/.stamp-$cross_arch"
if [ -f "$stamp" ]; then
	echo "install-deps: $extra is ready"
	exit 0
fi
rm -rf "$extra"
mkdir -p "$extra/debs"
(cd "$extra/debs" && apt-get download -q "liblcm1:$cross_arch" "liblcm-dev:$cross_arch" \
	"libgeographiclib-dev:$cross_arch" 2>&1 | grep -v 'unsandboxed' || true)
for deb in "$extra"/debs/*.deb; do
	dpkg-deb -x "$deb" "$extra"
done
dpkg-deb --ctrl-tarfile "$extra"/debs/liblcm1_*.deb | tar -xO ./shlibs >"$extra/liblcm1.shlibs"
libdir="$extra/usr/lib/$triplet"
# The -dev symlink points at the runtime library, which is installed (libgeographiclib23:ARCH).
geolib=$(readlink "$libdir/libGeographicLib.so")
ln -sf "/usr/lib/$triplet/$geolib" "$libdir/libGeographicLib.so"
sed -i "s|^prefix=/usr\$|prefix=$extra/usr|" "$libdir"/pkgconfig/lcm.pc "$libdir"/pkgconfig/geographiclib.pc
touch "$stamp"
echo "install-deps: unpacked liblcm1, liblcm-dev, libgeographiclib-dev ($cross_arch) into $extra"
