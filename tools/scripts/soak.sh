#!/bin/bash
# Longer manual soak: tests/soak/test_soak.sh (200 Hz, 50 socket clients) for as long as asked,
# then the fault injection and data safety tests. Usage: tools/scripts/soak.sh [SECONDS] [BUILD_DIR]
#   tools/scripts/soak.sh 3600 /tmp/build     one hour of socket churn
set -euo pipefail
SECS=${1:-1800}
BUILD=${2:-build}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
export HEADINGD_BIN="$BUILD/headingd" HEADINGD_SOURCE_DIR="$SRC" HEADINGD_BINARY_DIR="$BUILD"
[ -x "$HEADINGD_BIN" ] || { echo "no $HEADINGD_BIN: build first (cmake --build $BUILD)" >&2; exit 1; }
HEADINGD_SOAK_SECONDS=$SECS bash "$SRC/tests/soak/test_soak.sh"
HEADINGD_FAULT_CYCLES_SECONDS=$((SECS / 10 > 30 ? SECS / 10 : 30)) bash "$SRC/tests/e2e/test_fault_injection.sh"
HEADINGD_KILL_ITERATIONS=$((SECS / 30 > 10 ? SECS / 30 : 10)) bash "$SRC/tests/e2e/test_data_safety.sh"
