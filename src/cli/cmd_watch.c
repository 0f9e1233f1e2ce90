/* cmd_watch: `headingd watch [--socket PATH] [--count N] [--json]`: a live view of the
 * daemon's headings. On a terminal one line is redrawn in place; otherwise one line per
 * message, so it can be piped or logged. */
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "headingd/cli/commands.h"
#include "headingd/publish/socket/socket_client.h"

static double number_or_nan(json_t *obj, const char *key)
{
	json_t *v = json_object_get(obj, key);

	return json_is_number(v) ? json_number_value(v) : NAN;
}

static void format_angle(char *buf, size_t len, double deg)
{
	if (isnan(deg))
		snprintf(buf, len, "   --  ");
	else
		snprintf(buf, len, "%6.1f°", deg);
}

static void print_heading(json_t *msg, int on_tty)
{
	char mag[16], tru[16], grid[16], gates[128] = "";
	json_t *reject = json_object_get(msg, "reject");
	int valid = json_is_true(json_object_get(msg, "valid"));
	size_t i;
	json_t *name;

	format_angle(mag, sizeof(mag), number_or_nan(msg, "heading_mag"));
	format_angle(tru, sizeof(tru), number_or_nan(msg, "heading_true"));
	format_angle(grid, sizeof(grid), number_or_nan(msg, "heading_grid"));
	json_array_foreach(reject, i, name) {
		size_t used = strlen(gates);

		snprintf(gates + used, sizeof(gates) - used, "%s%s", used ? "," : "", json_string_value(name));
	}
	printf("%smag %s  true %s  grid %s | pitch %6.1f° roll %6.1f° | field %5.1f µT dip %5.1f° | %s",
	       on_tty ? "\r\033[K" : "", mag, tru, grid, number_or_nan(msg, "pitch"),
	       number_or_nan(msg, "roll"), number_or_nan(msg, "field"), number_or_nan(msg, "dip"),
	       valid ? "OK" : "HELD");
	if (!valid)
		printf(" (%s) age %.1f s", gates[0] ? gates : "?", number_or_nan(msg, "age"));
	if (!on_tty)
		putchar('\n');
	fflush(stdout);
}

int cmd_watch_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "socket", required_argument, NULL, 's' },
		{ "count", required_argument, NULL, 'n' },
		{ "json", no_argument, NULL, 'j' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *path = SOCKET_CLIENT_DEFAULT_PATH;
	struct socket_client client;
	struct error_info err;
	long count = -1, seen = 0;
	int as_json = 0, opt, rc = 0;
	int on_tty = isatty(STDOUT_FILENO);

	while ((opt = getopt_long(argc, argv, "s:n:jh", options, NULL)) != -1) {
		switch (opt) {
		case 's':
			path = optarg;
			break;
		case 'n':
			count = strtol(optarg, NULL, 10);
			break;
		case 'j':
			as_json = 1;
			break;
		case 'h':
			printf("usage: headingd watch [--socket PATH] [--count N] [--json]\n");
			return 0;
		default:
			return 2;
		}
	}
	if (socket_client_connect(&client, path, &err) < 0) {
		fprintf(stderr, "headingd watch: %s\n", err.text);
		return 1;
	}
	json_t *cmd = json_pack("{s:s}", "cmd", "watch");

	rc = socket_client_send(&client, cmd, &err);
	json_decref(cmd);
	while (rc == 0 && (count < 0 || seen < count)) {
		json_t *msg = NULL;
		const char *cls;

		rc = socket_client_receive(&client, 5000, &msg, &err);
		if (rc < 0)
			break;
		cls = json_string_value(json_object_get(msg, "class"));
		if (cls && !strcmp(cls, "HEADING")) {
			if (as_json) {
				json_dumpf(msg, stdout, JSON_COMPACT | JSON_REAL_PRECISION(9));
				putchar('\n');
				fflush(stdout);
			} else {
				print_heading(msg, on_tty);
			}
			seen++;
		} else if (cls && !strcmp(cls, "ERROR")) {
			fprintf(stderr, "headingd watch: %s\n", json_string_value(json_object_get(msg, "message")));
			rc = -1;
		}
		json_decref(msg);
	}
	if (on_tty && !as_json)
		putchar('\n');
	socket_client_close(&client);
	if (rc < 0 && err.code) {
		fprintf(stderr, "headingd watch: %s\n", err.text);
		return 1;
	}
	return rc < 0 ? 1 : 0;
}
