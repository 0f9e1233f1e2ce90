# Cross toolchain for 64-bit Raspberry Pi OS / Debian arm64 (Pi 3, 4, 5).
#   tools/scripts/install-deps.sh --cross arm64 BUILD_DIR
#   cmake -S . -B BUILD_DIR -G Ninja -DCMAKE_TOOLCHAIN_FILE=tools/cmake/aarch64-linux-gnu.cmake
# See cross-common.cmake for how libraries and build-time tools are found.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(HEADINGD_CROSS_TRIPLET aarch64-linux-gnu)
set(HEADINGD_QEMU_NAME qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
