#!/usr/bin/env bash
# Replays every fuzz target's seed corpus (tests/fuzz/corpus/<target>/) once through the plain
# driver replay_<target> (tests/fuzz/replay_main.c) built in this tree: no libFuzzer or clang
# needed, and in the ASan+UBSan tree every input also runs under the sanitizers. The corpus
# holds the crash inputs of fixed bugs, so this is the fuzzers' regression test; tools/scripts/fuzz.sh
# is the (bounded) search for new ones.
#
# Also checks the corpus itself: every target has seeds, every corpus directory has a target,
# and the whole corpus stays small (< 200 KB), as committed test data should.
set -uo pipefail
src=${HEADINGD_SOURCE_DIR:?run through ctest (HEADINGD_SOURCE_DIR unset)}
bin=${HEADINGD_BINARY_DIR:?run through ctest (HEADINGD_BINARY_DIR unset)}
corpus="$src/tests/fuzz/corpus"
max_corpus_bytes=$((200 * 1024))
passed=0
failed=0

pass() { passed=$((passed + 1)); echo "ok: $*"; }
fail() { failed=$((failed + 1)); echo "FAIL: $*"; }

targets=()
for f in "$src"/tests/fuzz/fuzz_*.c; do
	t=$(basename "$f" .c)
	targets+=("${t#fuzz_}")
done
[ ${#targets[@]} -gt 0 ] || { echo "FAIL: no tests/fuzz/fuzz_*.c"; echo "0 passed, 1 failed"; exit 1; }

for t in "${targets[@]}"; do
	replay="$bin/tests/fuzz/replay_$t"
	seeds="$corpus/$t"
	n=$(find "$seeds" -type f 2>/dev/null | wc -l)
	if [ "$n" -eq 0 ]; then
		fail "$t: no seed corpus in $seeds"
		continue
	fi
	if [ ! -x "$replay" ]; then
		fail "$t: $replay was not built: the top-level CMakeLists.txt must add_subdirectory(tests/fuzz) in every build (the libFuzzer binaries stay behind HEADINGD_FUZZ inside it)"
		continue
	fi
	log=$(mktemp)
	if "$replay" "$seeds" >"$log" 2>&1; then
		pass "$t: $(tail -n 1 "$log")"
	else
		fail "$t: replaying $seeds crashed or broke a property:"
		grep -v '^replay: .* bytes)$' "$log" | tail -n 30
		echo "  (last input: $(grep -o '^replay: [^ ]*' "$log" | tail -n 1 | cut -d' ' -f2))"
	fi
	rm -f "$log"
done

for d in "$corpus"/*/; do
	t=$(basename "$d")
	if [ -f "$src/tests/fuzz/fuzz_$t.c" ]; then
		pass "corpus/$t has a target"
	else
		fail "corpus/$t has no tests/fuzz/fuzz_$t.c: rename or remove it"
	fi
done

bytes=$(find "$corpus" -type f -printf '%s\n' | awk '{ s += $1 } END { print s + 0 }')
if [ "$bytes" -lt "$max_corpus_bytes" ]; then
	pass "corpus is $bytes bytes (< $max_corpus_bytes)"
else
	fail "corpus is $bytes bytes, over $max_corpus_bytes: keep seeds small (libFuzzer -merge=1 into an empty dir minimises a corpus)"
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
