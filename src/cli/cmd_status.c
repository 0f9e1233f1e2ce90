/* cmd_status: `headingd status [--socket PATH] [--json]`: the running daemon's STATUS. */
#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/cli/commands.h"
#include "headingd/publish/socket/socket_client.h"

/* Print nested objects as "a.b: value" lines: readable without knowing every field. */
static void print_flat(const char *prefix, json_t *value)
{
	const char *key;
	json_t *item;
	char name[256];

	if (json_is_object(value)) {
		json_object_foreach(value, key, item) {
			if (!strcmp(key, "class"))
				continue;
			snprintf(name, sizeof(name), "%s%s%s", prefix, *prefix ? "." : "", key);
			print_flat(name, item);
		}
		return;
	}
	char *text = json_dumps(value, JSON_ENCODE_ANY | JSON_COMPACT | JSON_REAL_PRECISION(6));

	printf("%-32s %s\n", prefix, text ? text : "?");
	free(text);
}

int cmd_status_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "socket", required_argument, NULL, 's' },
		{ "json", no_argument, NULL, 'j' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *path = SOCKET_CLIENT_DEFAULT_PATH;
	struct socket_client client;
	struct error_info err;
	json_t *reply = NULL;
	int as_json = 0, opt;

	while ((opt = getopt_long(argc, argv, "s:jh", options, NULL)) != -1) {
		switch (opt) {
		case 's':
			path = optarg;
			break;
		case 'j':
			as_json = 1;
			break;
		case 'h':
			printf("usage: headingd status [--socket PATH] [--json]\n");
			return 0;
		default:
			return 2;
		}
	}
	if (socket_client_connect(&client, path, &err) < 0) {
		fprintf(stderr, "headingd status: %s\n", err.text);
		return 1;
	}
	json_t *cmd = json_pack("{s:s}", "cmd", "status");
	int rc = socket_client_request(&client, cmd, "STATUS", 3000, &reply, &err);

	json_decref(cmd);
	socket_client_close(&client);
	if (rc < 0) {
		fprintf(stderr, "headingd status: %s\n", err.text);
		return 1;
	}
	if (!strcmp(json_string_value(json_object_get(reply, "class")), "ERROR")) {
		fprintf(stderr, "headingd status: %s\n", json_string_value(json_object_get(reply, "message")));
		json_decref(reply);
		return 1;
	}
	if (as_json) {
		json_dumpf(reply, stdout, JSON_INDENT(2) | JSON_REAL_PRECISION(9));
		putchar('\n');
	} else {
		print_flat("", reply);
	}
	json_decref(reply);
	return 0;
}
