# bash completion for headingd(8): the commands, each command's options, the values of the
# options that take one of a few words, and file or directory names where one is expected.
# Installed as /usr/share/bash-completion/completions/headingd (loaded on first use by
# bash-completion); works on its own too: `. tools/completion/headingd.bash`.
# tests/e2e/test_completion.sh checks the options against the getopt tables of
# src/cli/cmd_*.c.

_headingd_commands="run probe calibrate status disruptor watch record fit replay declination version"

# The long options of each command (as its getopt table has them).
_headingd_options() {
	case $1 in
	run) echo "--config --socket --state-dir --lcm-url --seconds --help" ;;
	probe) echo "--bus --part --json --sim-part --accel-odr --accel-range --mag-odr --mag-range" \
		"--mag-offset-cancellation --help" ;;
	calibrate) echo "--socket --method --accel --report --yes --timeout --rollback --standalone --config --help" ;;
	status) echo "--socket --json --help" ;;
	disruptor) echo "forget --socket --help" ;;
	watch) echo "--socket --count --json --help" ;;
	record) echo "--output --socket --count --duration --help" ;;
	fit) echo "--input --channel --output --method --expected-field --range --max-residual --sensor-part" \
		"--accel --no-align --force --json --max-samples --config --date --help" ;;
	replay) echo "--input --channel --output --format --calibration --config --date --help" ;;
	declination) echo "--lat --lon --height --date --json --model --model-dir --help" ;;
	esac
}

# Complete file names (directories too, to walk into them).
_headingd_files() {
	compopt -o filenames 2>/dev/null
	local IFS=$'\n'
	COMPREPLY=($(compgen -f -- "$1"))
}

_headingd_dirs() {
	compopt -o filenames 2>/dev/null
	local IFS=$'\n'
	COMPREPLY=($(compgen -d -- "$1"))
}

_headingd() {
	local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
	COMPREPLY=()
	if [ "$COMP_CWORD" -eq 1 ]; then
		COMPREPLY=($(compgen -W "$_headingd_commands --help" -- "$cur"))
		return 0
	fi
	local cmd=${COMP_WORDS[1]}
	case $prev in
	--config | --input | --output | --calibration | --report | --socket)
		_headingd_files "$cur"
		return 0
		;;
	--state-dir | --model-dir)
		_headingd_dirs "$cur"
		return 0
		;;
	--method)
		if [ "$cmd" = calibrate ]; then
			COMPREPLY=($(compgen -W "auto ellipsoid minmax planar" -- "$cur"))
		else
			COMPREPLY=($(compgen -W "auto ellipsoid diagonal sphere planar minmax" -- "$cur"))
		fi
		return 0
		;;
	--bus)
		COMPREPLY=($(compgen -W "sim $(compgen -G '/dev/i2c-*' 2>/dev/null)" -- "$cur"))
		return 0
		;;
	--part) COMPREPLY=($(compgen -W "auto lsm303dlhc lsm303agr" -- "$cur")); return 0 ;;
	--sim-part) COMPREPLY=($(compgen -W "lsm303dlhc lsm303agr foreign" -- "$cur")); return 0 ;;
	--sensor-part) COMPREPLY=($(compgen -W "lsm303dlhc lsm303agr" -- "$cur")); return 0 ;;
	--channel) COMPREPLY=($(compgen -W "HEADING_RAW" -- "$cur")); return 0 ;;
	--format) COMPREPLY=($(compgen -W "json csv" -- "$cur")); return 0 ;;
	--model) COMPREPLY=($(compgen -W "wmm2025" -- "$cur")); return 0 ;;
	--lcm-url) COMPREPLY=($(compgen -W "udpm://239.255.76.67:7667?ttl=0 memq://" -- "$cur")); return 0 ;;
	--seconds | --timeout | --count | --duration | --lat | --lon | --height | --date | --expected-field | \
		--range | --max-residual | --max-samples | --accel-odr | --accel-range | --mag-odr | --mag-range)
		return 0   # a number or a date: nothing to offer
		;;
	esac
	COMPREPLY=($(compgen -W "$(_headingd_options "$cmd")" -- "$cur"))
	return 0
}
complete -F _headingd headingd
