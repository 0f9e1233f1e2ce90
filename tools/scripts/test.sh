#!/usr/bin/env bash
# The whole test suite: installs dependencies, builds the release and the ASan+UBSan trees and
# runs ctest in both; builds the Debian package and tests it in a throwaway bookworm root;
# cross-builds for arm64, runs its unit and simulator tests under qemu-user, and tests the arm64
# package too; fuzzes every parser for a bounded time (tools/scripts/fuzz.sh); builds the GPIO module
# against libgpiod 2.x (tools/scripts/check-gpiod2.sh). This is
# README's test command and what .ci/run calls.
#   HEADINGD_SKIP_PACKAGE=1   leave out the package tests (they need Debian's mirror)
#   HEADINGD_CROSS_ARCHES="arm64 armhf"   cross architectures to test (default arm64; "" = none)
#   HEADINGD_FUZZ_SECONDS=N   libFuzzer time per parser (default 10: the run stays under 20 min;
#                             tools/scripts/fuzz.sh alone fuzzes longer)
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
"$top/tools/scripts/install-deps.sh"
"$top/tools/scripts/build.sh" release
"$top/tools/scripts/build.sh" asan
status=0
step() { echo "== $1 ($((SECONDS / 60)) min $((SECONDS % 60)) s into tools/scripts/test.sh)"; }
step "tests: release build"
ctest --test-dir "$top/build" --output-on-failure -j 2 || status=1
step "tests: ASan + UBSan build"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	ctest --test-dir "$top/build-asan" --output-on-failure -j 2 || status=1

debs=()
if [ "${HEADINGD_SKIP_PACKAGE:-0}" != 1 ]; then
	step "package: amd64 .deb"
	rm -f "$top"/build/headingd_*.deb
	(cd "$top/build" && cpack -G DEB >/dev/null) || status=1
	debs+=("$top"/build/headingd_*.deb)
fi
for arch in ${HEADINGD_CROSS_ARCHES-arm64}; do
	step "cross: $arch build and tests under qemu-user"
	rm -f "$top/build-$arch"/headingd_*.deb
	HEADINGD_CROSS_PACKAGE=$([ "${HEADINGD_SKIP_PACKAGE:-0}" = 1 ] && echo 0 || echo 1) \
		"$top/tools/scripts/cross-test.sh" "$arch" || status=1
	[ "${HEADINGD_SKIP_PACKAGE:-0}" = 1 ] || debs+=("$top/build-$arch"/headingd_*_"$arch".deb)
done
step "fuzz: every parser under libFuzzer + ASan/UBSan, bounded"
"$top/tools/scripts/fuzz.sh" --seconds "${HEADINGD_FUZZ_SECONDS:-10}" || status=1
step "libgpiod 2.x: build and test_gpio_lines against bookworm-backports' libgpiod 2.1.3"
"$top/tools/scripts/check-gpiod2.sh" "$top/build-gpiod2" || status=1
if [ ${#debs[@]} -gt 0 ]; then
	step "package tests: ${debs[*]##*/}"
	"$top/tools/packaging/test-deb.sh" "$top/build/pkgtest" "${debs[@]}" || status=1
fi
step "done, status $status"
exit $status
