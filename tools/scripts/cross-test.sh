#!/usr/bin/env bash
# Cross-build headingd for a Raspberry Pi architecture and run its tests under qemu-user.
#   tools/scripts/cross-test.sh [arm64|armhf]        (default arm64; build tree: build-<arch>/)
# HEADINGD_CROSS_PACKAGE=1 also builds the .deb for that architecture.
#
# ctest runs each test executable through CMAKE_CROSSCOMPILING_EMULATOR (qemu-aarch64 -L /).
# Left out, by name (tests/CMakeLists.txt has no labels yet), because qemu-user cannot run them
# as written, not because they fail on ARM:
#   - every tests/*/test_*.sh: bash runs $HEADINGD_BIN, an ARM ELF, directly; without a binfmt_misc
#     registration (this container has none, and registering one changes the host kernel's
#     table) the kernel refuses it with ENOEXEC;
#   - test_replay, test_replay_disruptors, test_replay_hard_iron, test_geomag, test_cmd_fit: they
#     popen()/system() the headingd CLI and wmm_convert_tool
#     through /bin/sh, which is the host's, with the same ENOEXEC;
#   - test_bus_linux: it drives real i2c-dev ioctls, and qemu-user translates none of them
#     (I2C_SLAVE/I2C_SMBUS come back ENOSYS instead of the kernel's answer).
# Everything else (drivers on the simulator, fits, tilt, gates, WMM, socket server, ...) runs
# as ARM code.
#
# Known ARM failures (real differences from x86-64, reported to the module's owner) run too, but
# on their own and without failing this script until fixed; the script says loudly what they did.
# HEADINGD_CROSS_KNOWN_FAIL overrides the list ("" = none: every test counts).
#   (none at present; arm64's test_calib_ellipsoid degeneracy failure was fixed in calib_ellipsoid.c)
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
arch=${1:-arm64}
case "$arch" in
	arm64) toolchain=aarch64-linux-gnu.cmake ;;
	armhf) toolchain=arm-linux-gnueabihf.cmake ;;
	*) echo "usage: $0 [arm64|armhf]" >&2; exit 2 ;;
esac
dir=${HEADINGD_CROSS_BUILD_DIR:-$top/build-$arch}
"$top/tools/scripts/install-deps.sh" --cross "$arch" "$dir"
cmake -S "$top" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DCMAKE_TOOLCHAIN_FILE="$top/tools/cmake/$toolchain" >/dev/null
cmake --build "$dir" -j "$(nproc)"
if [ "${HEADINGD_CROSS_PACKAGE:-0}" = 1 ]; then
	(cd "$dir" && cpack -G DEB >/dev/null && ls "$dir"/headingd_*_"$arch".deb)
fi

known_default="" # per-arch lists of known failures go here, each reported to its owner
known=${HEADINGD_CROSS_KNOWN_FAIL-$known_default}
exclude='^test_(replay|replay_disruptors|replay_hard_iron|geomag|bus_linux|cmd_fit)$'
for script in "$top"/tests/*/test_*.sh; do
	exclude="$exclude|^$(basename "$script" .sh)\$"
done
known_re=""
for t in $known; do
	known_re="$known_re${known_re:+|}^$t\$"
done
echo "== tests: $arch build under qemu-user (not run here: shell tests, test_replay, test_replay_disruptors, test_replay_hard_iron, test_geomag, test_cmd_fit, test_bus_linux${known:+; known ARM failures run separately: $known})"
status=0
ctest --test-dir "$dir" --output-on-failure -j 2 -E "$exclude${known_re:+|$known_re}" || status=1
if [ -n "$known_re" ]; then
	echo "== known $arch failures (not counted; fix the module, then drop it from HEADINGD_CROSS_KNOWN_FAIL's default)"
	if ctest --test-dir "$dir" --output-on-failure -R "$known_re" >"$dir/known-failures.log" 2>&1; then
		echo "NOTE: the known $arch failures ($known) now PASS: remove them from tools/scripts/cross-test.sh"
	else
		grep -E 'CHECK failed' "$dir/known-failures.log" | sed 's/^/KNOWN FAILURE: /' || true
	fi
fi
exit $status
