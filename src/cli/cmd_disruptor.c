/* cmd_disruptor: `headingd disruptor forget NAME [--socket PATH]`: the running daemon drops
 * the field it learnt for a [disruptors] line (engine/disruptor_model.h); the line holds the
 * heading again until the field is learnt afresh. What is learnt shows in `headingd status`
 * (gpio.disruptors[].model). */
#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "headingd/cli/commands.h"
#include "headingd/publish/socket/socket_client.h"

static void usage(FILE *out)
{
	fprintf(out, "usage: headingd disruptor forget NAME [--socket PATH]\n"
		     "  drop the field the daemon learnt for the [disruptors] line NAME\n");
}

int cmd_disruptor_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "socket", required_argument, NULL, 's' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *path = SOCKET_CLIENT_DEFAULT_PATH;
	struct socket_client client;
	struct error_info err;
	json_t *reply = NULL, *cmd;
	int opt, rc;

	while ((opt = getopt_long(argc, argv, "s:h", options, NULL)) != -1) {
		switch (opt) {
		case 's':
			path = optarg;
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	if (argc - optind != 2 || strcmp(argv[optind], "forget") != 0) {
		usage(stderr);
		return 2;
	}
	if (socket_client_connect(&client, path, &err) < 0) {
		fprintf(stderr, "headingd disruptor: %s\n", err.text);
		return 1;
	}
	cmd = json_pack("{s:s,s:s,s:s}", "cmd", "disruptor", "action", "forget", "name", argv[optind + 1]);
	rc = socket_client_request(&client, cmd, "DISRUPTOR", 3000, &reply, &err);
	json_decref(cmd);
	socket_client_close(&client);
	if (rc < 0) {
		fprintf(stderr, "headingd disruptor: %s\n", err.text);
		return 1;
	}
	if (!strcmp(json_string_value(json_object_get(reply, "class")) ?: "", "ERROR")) {
		fprintf(stderr, "headingd disruptor: %s\n", json_string_value(json_object_get(reply, "message")) ?: "?");
		json_decref(reply);
		return 1;
	}
	printf("%s: model forgotten; the line holds the heading until it is learnt again\n", argv[optind + 1]);
	json_decref(reply);
	return 0;
}
