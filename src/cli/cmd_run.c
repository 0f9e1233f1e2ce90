/* cmd_run: `headingd run [--config FILE] [--socket PATH] [--state-dir DIR] [--lcm-url URL]
 * [--seconds S]`: the daemon (systemd runs it in the foreground; it never forks). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>

#include "headingd/cli/commands.h"
#include "headingd/daemon/daemon.h"

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headingd run [--config FILE] [--socket PATH] [--state-dir DIR] [--lcm-url URL] [--seconds S]\n"
		"  --config FILE    configuration (default %s)\n"
		"  --socket PATH    override [socket] path\n"
		"  --state-dir DIR  keep the calibration file in DIR instead of [calibration] file's directory\n"
		"  --lcm-url URL    override [lcm] url (e.g. memq:// for local-only)\n"
		"  --seconds S      stop by itself after S seconds (tests, benchmarks)\n",
		DAEMON_DEFAULT_CONFIG);
}

int cmd_run_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "config", required_argument, NULL, 'c' },
		{ "socket", required_argument, NULL, 's' },
		{ "state-dir", required_argument, NULL, 'd' },
		{ "lcm-url", required_argument, NULL, 'l' },
		{ "seconds", required_argument, NULL, 't' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	struct daemon_options opts = { .config_path = DAEMON_DEFAULT_CONFIG };
	int opt;

	while ((opt = getopt_long(argc, argv, "c:s:d:l:t:h", options, NULL)) != -1) {
		switch (opt) {
		case 'c':
			opts.config_path = optarg;
			break;
		case 's':
			opts.socket_path = optarg;
			break;
		case 'd':
			opts.state_dir = optarg;
			break;
		case 'l':
			opts.lcm_url = optarg;
			break;
		case 't':
			opts.run_seconds = strtod(optarg, NULL);
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	return daemon_run(&opts);
}
