#!/usr/bin/env bash
# Configure and build one tree. usage: tools/scripts/build.sh [release|asan]  (default release)
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
kind=${1:-release}
case "$kind" in
	release) dir="$top/build"; opts=(-DCMAKE_BUILD_TYPE=RelWithDebInfo) ;;
	asan) dir="$top/build-asan"; opts=(-DCMAKE_BUILD_TYPE=Debug -DHEADINGD_SANITIZE=ON) ;;
	*) echo "usage: $0 [release|asan]" >&2; exit 2 ;;
esac
cmake -S "$top" -B "$dir" -G Ninja "${opts[@]}" >/dev/null
cmake --build "$dir" -j "$(nproc)"
