#!/usr/bin/env bash
# The whole test suite: installs dependencies, builds the release and the ASan+UBSan trees,
# and runs ctest in both. This is README's test command and what .ci/run calls.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/tools/install-deps.sh"
"$top/tools/build.sh" release
"$top/tools/build.sh" asan
status=0
echo "== tests: release build"
ctest --test-dir "$top/build" --output-on-failure -j 2 || status=1
echo "== tests: ASan + UBSan build"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	ctest --test-dir "$top/build-asan" --output-on-failure -j 2 || status=1
exit $status
