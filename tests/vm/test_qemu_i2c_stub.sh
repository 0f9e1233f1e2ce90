#!/usr/bin/env bash
# test_qemu_i2c_stub: headingd against the real Linux I2C stack. Boots Debian's own amd64
# kernel (downloaded with apt-get at test time, cached in the build tree, never committed)
# under qemu-system-x86_64 with TCG (no KVM), from a busybox initramfs built here that
# carries $HEADINGD_BIN and its shared libraries. Inside (tests/vm/vm-test.sh): i2c-dev +
# i2c-stub emulating an LSM303DLHC and then an LSM303AGR; `headingd probe` and
# `headingd run` are checked for the detected part, the control registers written, the
# heading on the socket against the preloaded field, following register changes, and clear
# errors and recovery when the device stops answering. In the same boot (tests/vm/gpio-test.sh)
# the GPIO lines: disruptor and data-ready lines through libgpiod on a test-only gpiolib chip
# (tests/vm/gpio-mock/, built against the kernel's own linux-headers package at test time,
# because Debian's kernel ships neither gpio-mockup nor gpio-sim).
#
# Needs the packages in tests/vm/packages.txt. Prints "SKIPPED: reason" and exits 0 only
# when qemu or the kernel cannot be obtained; any FAIL from the VM, or a VM that does not
# finish, fails the test.
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=${HEADINGD_BIN:?HEADINGD_BIN must name the headingd binary}
work=${HEADINGD_BINARY_DIR:-${TMPDIR:-/tmp}}/qemu-i2c-stub
timeout_s=${HEADINGD_QEMU_TIMEOUT_S:-240}

skip() {
	echo "SKIPPED: $*"
	exit 0
}

qemu=$(command -v qemu-system-x86_64) ||
	skip "qemu-system-x86_64 not installed (apt-get install $(tr '\n' ' ' <"$here/packages.txt"))"
for tool in cpio dpkg-deb apt-get; do
	command -v "$tool" >/dev/null || skip "$tool not installed (see tests/vm/packages.txt)"
done
[ -x /bin/busybox ] || [ -x /usr/bin/busybox ] ||
	skip "busybox not installed (apt-get install busybox-static)"

mkdir -p "$work"
# HEADINGD_QEMU_CACHE: share one kernel download between build trees (one test at a time).
cache=${HEADINGD_QEMU_CACHE:-$work/kernel-cache}
"$here/fetch-kernel.sh" "$cache"
rc=$?
if [ $rc -eq 2 ]; then
	skip "Debian's kernel package could not be downloaded (no network to the Debian mirror?)"
elif [ $rc -ne 0 ]; then
	echo "FAIL: fetching the kernel failed (exit $rc)"
	exit 1
fi
kernel_dir="$cache/current"

# The GPIO checks need a GPIO chip: Debian's kernel has no gpio-mockup/gpio-sim, so a
# test-only one is built against the kernel's own headers (tests/vm/build-gpio-mock.sh).
# Not obtainable (no mirror, no gcc-12): the I2C checks still run and the GPIO ones are
# reported NOTRUN; a module that fails to build is a failure.
gpio_mock=
"$here/build-gpio-mock.sh" "$kernel_dir" >"$work/gpio-mock.log" 2>&1
grc=$?
if [ $grc -eq 0 ]; then
	gpio_mock="$kernel_dir/gpio/headingd_gpio_mock.ko"
	tail -n1 "$work/gpio-mock.log"
elif [ $grc -eq 2 ]; then
	export HEADINGD_QEMU_GPIO_WHY="$(tail -n1 "$work/gpio-mock.log")"
	echo "GPIO checks will not run: $HEADINGD_QEMU_GPIO_WHY"
else
	cat "$work/gpio-mock.log"
	echo "FAIL: building the GPIO mock module failed (exit $grc)"
	exit 1
fi

"$here/build-initramfs.sh" "$work/initramfs.cpio" "$bin" "$kernel_dir" ${gpio_mock:+"$gpio_mock"} || {
	echo "FAIL: building the initramfs failed"
	exit 1
}

log="$work/console.log"
echo "booting $(cat "$kernel_dir/package") under $("$qemu" --version | head -n1) (TCG), console log: $log"
start=$(date +%s.%N)
# TCG only: the test must behave the same on CI machines without /dev/kvm. No NIC (no
# network, no option ROM), serial console on stdio.
timeout --kill-after=10 "$timeout_s" "$qemu" -accel tcg -machine pc -m 256M -smp 1 \
	-nographic -no-reboot -nic none \
	-kernel "$kernel_dir/vmlinuz" -initrd "$work/initramfs.cpio" \
	-append "console=ttyS0 panic=-1 quiet" </dev/null >"$log" 2>&1
qrc=$?
took=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')

# Console lines end in \r\n.
tr -d '\r' <"$log" | grep -E '^QEMU-TEST ' | sed 's/^QEMU-TEST //'

passes=$(tr -d '\r' <"$log" | grep -c '^QEMU-TEST PASS: ')
fails=$(tr -d '\r' <"$log" | grep -c '^QEMU-TEST FAIL: ')
notrun=$(tr -d '\r' <"$log" | grep -c '^QEMU-TEST NOTRUN: ')
done_seen=$(tr -d '\r' <"$log" | grep -c '^QEMU-TEST DONE$')

echo "qemu: exit $qrc after ${took} s; $passes passed, $fails failed, $notrun not run"
if [ "$qrc" -eq 124 ] || [ "$qrc" -eq 137 ]; then
	echo "FAIL: the VM did not finish within ${timeout_s} s; last console lines:"
	tail -n 30 "$log"
	exit 1
fi
if [ "$done_seen" -eq 0 ]; then
	echo "FAIL: the VM stopped before the test finished; last console lines:"
	tail -n 30 "$log"
	exit 1
fi
if [ "$fails" -ne 0 ] || [ "$passes" -eq 0 ]; then
	echo "FAIL: $fails check(s) failed inside the VM"
	exit 1
fi
echo "PASS: all $passes checks passed"
exit 0
