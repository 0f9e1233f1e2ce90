#!/usr/bin/env bash
# test_man_pages: headingd(8) against the code. Every command `headingd --help` lists has its
# own ".SS" section in the page, and every long option in the getopt table of
# src/cli/cmd_NAME.c (but --help) is described in section NAME (named, as \-\-option, in
# the tag line after a .TP, not only in the synopsis); `headingd --help`
# points to both pages; groff finds nothing to warn about in either page (-ww). The
# configuration page is checked against the key table by tests/unit/test_conf_man.c.
set -euo pipefail
bin=${HEADINGD_BIN:?run through ctest}
src=${HEADINGD_SOURCE_DIR:?}
man=${HEADINGD_BINARY_DIR:?}/man
failed=0
bad() { echo "FAIL: $*" >&2; failed=$((failed + 1)); }

for page in "$man/headingd.8" "$man/headingd.conf.5"; do
	[ -s "$page" ] || { bad "$page not built"; continue; }
	warnings=$(groff -man -Tutf8 -ww -z "$page" 2>&1) || bad "groff failed on $page"
	[ -z "$warnings" ] || bad "groff warns about $page: $warnings"
done
help=$("$bin" --help)
grep -q 'headingd(8)' <<<"$help" && grep -q 'headingd.conf(5)' <<<"$help" ||
	bad "headingd --help does not point to headingd(8) and headingd.conf(5)"

commands=$(awk '/^commands:/ { on = 1; next } on && /^  [a-z]/ { print $1 }' <<<"$help")
[ "$(wc -w <<<"$commands")" -ge 9 ] || bad "headingd --help lists only: $commands"
options_checked=0
for cmd in $commands; do
	section=$(awk -v want=".SS $cmd" '$0 == want { on = 1; next } on && /^\.S[SH] / { exit } on' "$man/headingd.8")
	[ -n "$section" ] || { bad "headingd(8) has no section for '$cmd'"; continue; }
	tags=$(awk 'prev == ".TP" { print $0 " " } { prev = $0 }' <<<"$section")
	source="$src/src/cli/cmd_$cmd.c"
	[ -f "$source" ] || continue   # version: main.c, no options
	options=$(grep -oE '\{ ?"[a-z0-9-]+", ?(no|required|optional)_argument' "$source" |
		sed -E 's/\{ ?"([a-z0-9-]+)".*/\1/' | grep -vx help)
	[ -n "$options" ] || bad "no getopt table found in $source"
	for opt in $options; do
		escaped=${opt//-/\\-}
		pattern="\\-\\-$escaped"   # as roff writes it: \-\-state\-dir
		grep -qF -e "$pattern " -e "$pattern\"" <<<"$tags" ||
			bad "headingd(8) section '$cmd' does not describe --$opt"
		options_checked=$((options_checked + 1))
	done
done
echo "$(wc -w <<<"$commands") commands and $options_checked options found in headingd(8)"
if [ "$failed" -ne 0 ]; then echo "0 passed, $failed failed"; exit 1; fi
echo "PASS: headingd(8) names every command and option; both pages are clean roff"
