#!/usr/bin/env bash
# test_completion: tools/completion/headingd.bash, sourced into this shell and driven as
# bash drives it (COMP_WORDS/COMP_CWORD, then the function `complete` registered). Checks:
# the first word completes to the commands of `headingd --help`; each command's options are
# exactly the long options of its getopt table in src/cli/cmd_NAME.c; --input, --calibration
# and --config complete file names (and directories) in the current directory, --state-dir
# only directories; --method offers each command's methods; --bus offers sim.
set -euo pipefail
bin=${HEADINGD_BIN:?run through ctest}
src=${HEADINGD_SOURCE_DIR:?}
work=$(mktemp -d /tmp/headingd-completion.XXXXXX)
trap 'rm -rf "$work"' EXIT
failed=0
passed=0
expect() { # WHAT WANT GOT
	if [ "$2" = "$3" ]; then passed=$((passed + 1)); else echo "FAIL: $1: want '$2', got '$3'" >&2; failed=$((failed + 1)); fi
}

# shellcheck source=/dev/null
. "$src/tools/completion/headingd.bash"
fn=$(complete -p headingd | sed -E 's/.*-F ([^ ]+) headingd$/\1/')
expect "complete -F registers a function" "_headingd" "$fn"

# complete WORD...: the sorted, space-joined candidates for the last word.
complete_words() {
	COMP_WORDS=("$@")
	COMP_CWORD=$(($# - 1))
	COMP_LINE="$*"
	COMP_POINT=${#COMP_LINE}
	COMPREPLY=()
	"$fn" headingd "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD - 1]}"
	printf '%s\n' "${COMPREPLY[@]}" | sort | tr '\n' ' ' | sed 's/ $//'
}

commands=$("$bin" --help | awk '/^commands:/ { on = 1; next } on && /^  [a-z]/ { print $1 }' | sort | tr '\n' ' ' | sed 's/ $//')
expect "headingd <TAB>" "--help $commands" "$(complete_words headingd "")"
expect "headingd re<TAB>" "record replay" "$(complete_words headingd re)"

for cmd in $commands; do
	source="$src/src/cli/cmd_$cmd.c"
	[ -f "$source" ] || continue   # version: no options
	want=$(grep -oE '\{ ?"[a-z0-9-]+", ?(no|required|optional)_argument' "$source" |
		sed -E 's/\{ ?"([a-z0-9-]+)".*/--\1/' | sort | tr '\n' ' ' | sed 's/ $//')
	expect "headingd $cmd --<TAB> (the getopt table of cmd_$cmd.c)" "$want" "$(complete_words headingd "$cmd" --)"
done

cd "$work"
touch drive.lcmlog tumble.csv cal.json
mkdir logs
expect "fit --input <TAB>" "cal.json drive.lcmlog logs tumble.csv" "$(complete_words headingd fit --input "")"
expect "replay --calibration c<TAB>" "cal.json" "$(complete_words headingd replay --calibration c)"
expect "run --config t<TAB>" "tumble.csv" "$(complete_words headingd run --config t)"
expect "run --state-dir <TAB> (directories only)" "logs" "$(complete_words headingd run --state-dir "")"
expect "fit --method <TAB>" "auto diagonal ellipsoid minmax planar sphere" "$(complete_words headingd fit --method "")"
expect "calibrate --method <TAB>" "auto ellipsoid minmax planar" "$(complete_words headingd calibrate --method "")"
expect "probe --bus s<TAB>" "sim" "$(complete_words headingd probe --bus s)"
expect "replay --input x --ch<TAB>" "--channel" "$(complete_words headingd replay --input x --ch)"
expect "declination --lat <TAB> (a number: nothing)" "" "$(complete_words headingd declination --lat "")"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
