#!/usr/bin/env bash
# Bounded libFuzzer run over every parser: builds the fuzz tree (clang, ASan+UBSan, libFuzzer)
# in build-fuzz/ and runs each tests/fuzz/fuzz_<target>.c for a fixed time from its seed corpus.
#
#   tools/scripts/fuzz.sh [--seconds S] [TARGET...]     default 20 s per target, every target
#   tools/scripts/fuzz.sh --minimize TARGET CRASH_FILE  shrink a crash input (libFuzzer -minimize_crash)
#   tools/scripts/fuzz.sh --list                        the targets
#
# Prints one summary line per target and exits 1 if any target crashed, leaked, timed out
# (-timeout=5 per input) or ran out of memory (-rss_limit_mb=1024), 2 on a usage or toolchain
# problem. Crash inputs land in tests/fuzz/crashes/<target>/ (git-ignored); reproduce one with
# build-fuzz/tests/fuzz/fuzz_<target> FILE, or without libFuzzer with the normal build's
# build/tests/fuzz/replay_<target> FILE. New inputs found go to build-fuzz/fuzz-corpus/<target>/,
# never into the committed seed corpus (tests/fuzz/corpus/<target>/): merge interesting ones by
# hand (fuzz_<target> -merge=1 tests/fuzz/corpus/<target> build-fuzz/fuzz-corpus/<target>).
# Needs clang with the compiler-rt runtime (Debian: clang libclang-rt-14-dev); installs them
# through tools/scripts/install-deps.sh when missing and running as root.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
build="$top/build-fuzz"
seconds=20
minimize=""
list=0
targets=()

while [ $# -gt 0 ]; do
	case "$1" in
		--seconds) seconds=${2:?--seconds needs a number}; shift 2 ;;
		--minimize) minimize=${2:?--minimize needs TARGET FILE}; crash_file=${3:?--minimize needs TARGET FILE}; shift 3 ;;
		--list) list=1; shift ;;
		-h|--help) sed -n '2,18p' "$0"; exit 0 ;;
		-*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
		*) targets+=("$1"); shift ;;
	esac
done
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: --seconds wants a whole number of seconds" >&2; exit 2 ;; esac

all_targets=()
for f in "$top"/tests/fuzz/fuzz_*.c; do
	t=$(basename "$f" .c)
	all_targets+=("${t#fuzz_}")
done
if [ "$list" = 1 ]; then
	printf '%s\n' "${all_targets[@]}"
	exit 0
fi
[ -n "$minimize" ] && targets=("$minimize")
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
	[ -f "$top/tests/fuzz/fuzz_$t.c" ] || { echo "fuzz.sh: no target '$t' (have: ${all_targets[*]})" >&2; exit 2; }
done

# --- toolchain: clang that can link -fsanitize=fuzzer ---
probe_dir=$(mktemp -d)
trap 'rm -rf "$probe_dir"' EXIT
fuzzer_links() {
	printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n);\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' \
		>"$probe_dir/probe.c"
	command -v clang >/dev/null 2>&1 &&
		clang -fsanitize=fuzzer,address,undefined "$probe_dir/probe.c" -o "$probe_dir/probe" >/dev/null 2>&1
}
if ! fuzzer_links; then
	echo "fuzz.sh: clang with libFuzzer not found; installing clang and its runtime (libclang-rt-14-dev)"
	HEADINGD_DEPS_EXTRA="clang libclang-rt-14-dev" "$top/tools/scripts/install-deps.sh" ||
		{ echo "fuzz.sh: could not install clang; run: apt-get install clang libclang-rt-14-dev" >&2; exit 2; }
	fuzzer_links || { echo "fuzz.sh: clang still cannot link -fsanitize=fuzzer: is libclang-rt-*-dev for this clang installed?" >&2; exit 2; }
fi

# --- build: only the fuzz binaries (the rest of the tree is the gcc builds' business) ---
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
	-DHEADINGD_FUZZ=ON -DHEADINGD_SANITIZE=ON >"$build/fuzz-cmake.log" 2>&1 ||
	{ cat "$build/fuzz-cmake.log" >&2; echo "fuzz.sh: configuring $build failed" >&2; exit 2; }
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
cmake --build "$build" -j 2 --target "${build_targets[@]}" >"$build/fuzz-build.log" 2>&1 ||
	{ tail -n 40 "$build/fuzz-build.log" >&2; echo "fuzz.sh: building the fuzz targets failed (log: $build/fuzz-build.log)" >&2; exit 2; }

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

if [ -n "$minimize" ]; then
	out="$top/tests/fuzz/crashes/$minimize/minimized-$(basename "$crash_file")"
	mkdir -p "$(dirname "$out")"
	"$build/tests/fuzz/fuzz_$minimize" -minimize_crash=1 -max_total_time=60 -timeout=5 \
		-exact_artifact_path="$out" "$crash_file" || true
	[ -f "$out" ] || { echo "fuzz.sh: $crash_file does not crash fuzz_$minimize: nothing to minimise" >&2; exit 1; }
	echo "fuzz.sh: minimised input ($(wc -c <"$out") bytes): $out"
	exit 0
fi

# --- run each target for the bounded time ---
failed=0
summary=()
for t in "${targets[@]}"; do
	seeds="$top/tests/fuzz/corpus/$t"
	work="$build/fuzz-corpus/$t"
	crashes="$top/tests/fuzz/crashes/$t"
	log="$build/fuzz-$t.log"
	mkdir -p "$work" "$crashes"
	[ -d "$seeds" ] || { echo "fuzz.sh: seed corpus $seeds is missing" >&2; exit 2; }
	echo "== fuzz $t: ${seconds} s from $(find "$seeds" -type f | wc -l) seeds"
	set +e
	"$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=1024 \
		-print_final_stats=1 -artifact_prefix="$crashes/" "$work" "$seeds" >"$log" 2>&1
	rc=$?
	set -e
	runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
	cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
	corpus=$(find "$work" -type f | wc -l)
	if [ "$rc" -eq 0 ]; then
		summary+=("fuzz: $t: ok, ${runs:-?} runs in ${seconds} s, coverage ${cov:-?} edges, corpus $corpus")
	else
		failed=1
		artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -n 1)
		kind=$(grep -o -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer): [a-z-]+|runtime error: .*|property broken: .*' "$log" || true)
		summary+=("fuzz: $t: FAILED (exit $rc): ${kind:-see log} input ${artifact:-(none written)}; log $log")
		echo "--- last lines of $log:"
		grep -v '^#' "$log" | tail -n 40
	fi
done
echo "== fuzz summary"
printf '%s\n' "${summary[@]}"
exit $failed
