/* headingd: one binary, one subcommand per job (like `chronyc`/`gpsd` tools). */
#include <stdio.h>
#include <string.h>

#include "headingd/cli/commands.h"

struct command {
	const char *name;
	int (*main)(int argc, char **argv);
	const char *summary;
};

static const struct command commands[] = {
	{ "run", cmd_run_main, "run the daemon: poll the sensor, publish headings on LCM and the socket" },
	{ "probe", cmd_probe_main, "detect the LSM303 on a bus and print one sample" },
	{ "calibrate", cmd_calibrate_main, "recalibrate through the running daemon (or --standalone)" },
	{ "status", cmd_status_main, "show the running daemon's status" },
	{ "disruptor", cmd_disruptor_main, "forget the field the daemon learnt for a [disruptors] line" },
	{ "watch", cmd_watch_main, "live view of heading, pitch, roll, field and gates" },
	{ "record", cmd_record_main, "record raw samples from the daemon to CSV" },
	{ "fit", cmd_fit_main, "fit a calibration to a raw recording (CSV or LCM log)" },
	{ "replay", cmd_replay_main, "compute headings for a raw recording (CSV or LCM log), one JSON line per sample" },
	{ "declination", cmd_declination_main, "magnetic declination, inclination, field and grid convergence" },
};

static void usage(FILE *out)
{
	fprintf(out, "usage: headingd <command> [options]   (headingd <command> --help)\n\ncommands:\n");
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		fprintf(out, "  %-12s %s\n", commands[i].name, commands[i].summary);
	fprintf(out, "  %-12s %s\n", "version", "print the version");
	fprintf(out, "\nmanual pages: headingd(8) (every command and option), headingd.conf(5) (every key)\n");
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		usage(stderr);
		return 2;
	}
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
		usage(stdout);
		return 0;
	}
	if (!strcmp(argv[1], "version") || !strcmp(argv[1], "--version")) {
		printf("headingd %s\n", HEADINGD_VERSION);
		return 0;
	}
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (!strcmp(argv[1], commands[i].name))
			return commands[i].main(argc - 1, argv + 1);
	fprintf(stderr, "headingd: unknown command '%s'\n", argv[1]);
	usage(stderr);
	return 2;
}
