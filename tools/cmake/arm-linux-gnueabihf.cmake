# Cross toolchain for 32-bit Raspberry Pi OS / Debian armhf (ARMv7 hard-float: Pi 2 and later
# running the 32-bit image). Note Raspberry Pi OS's armhf is built for ARMv6 (Pi 1, Zero), Debian's
# armhf for ARMv7: a binary from this toolchain does not run on a Pi 1 or Zero (W).
#   tools/scripts/install-deps.sh --cross armhf BUILD_DIR
#   cmake -S . -B BUILD_DIR -G Ninja -DCMAKE_TOOLCHAIN_FILE=tools/cmake/arm-linux-gnueabihf.cmake
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(HEADINGD_CROSS_TRIPLET arm-linux-gnueabihf)
set(HEADINGD_QEMU_NAME qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
