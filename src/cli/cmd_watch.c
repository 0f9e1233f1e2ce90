/* cmd_watch: `headingd watch [--socket PATH] [--count N] [--json]`: a live view of the
 * daemon's headings. On a terminal one line is redrawn in place; otherwise one line per
 * message, so it can be piped or logged.
 *
 * On the simulator the daemon's RAW messages carry the world model's true heading: watch
 * asks for them and shows the truth and the error beside the estimate. A RAW follows the
 * HEADING of the same sample (same "t"), so each HEADING waits for it and is shown when it
 * comes, or as it is when the next HEADING comes first (a real sensor, or no sample). */
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "headingd/base/vec3.h"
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

/* truth_deg: the simulator's true magnetic heading of this sample, NaN when there is none. */
static void print_heading(json_t *msg, double truth_deg, int on_tty)
{
	char mag[16], tru[16], grid[16], gates[128] = "";
	json_t *reject = json_object_get(msg, "reject");
	int valid = json_is_true(json_object_get(msg, "valid"));
	double heading_deg = number_or_nan(msg, "heading_mag"), age_s = number_or_nan(msg, "age");
	size_t i;
	json_t *name;

	format_angle(mag, sizeof(mag), heading_deg);
	format_angle(tru, sizeof(tru), number_or_nan(msg, "heading_true"));
	format_angle(grid, sizeof(grid), number_or_nan(msg, "heading_grid"));
	json_array_foreach(reject, i, name) {
		size_t used = strlen(gates);

		snprintf(gates + used, sizeof(gates) - used, "%s%s", used ? "," : "", json_string_value(name));
	}
	printf("%smag %s  true %s  grid %s", on_tty ? "\r\033[K" : "", mag, tru, grid);
	if (isfinite(truth_deg)) {
		char truth[16];

		format_angle(truth, sizeof(truth), truth_deg);
		if (isfinite(heading_deg))
			printf(" | sim truth %s err %+5.1f°", truth, angle_diff_deg(heading_deg, truth_deg));
		else
			printf(" | sim truth %s err   --  ", truth);
	}
	printf(" | pitch %6.1f° roll %6.1f° | field %5.1f µT dip %5.1f° | %s", number_or_nan(msg, "pitch"),
	       number_or_nan(msg, "roll"), number_or_nan(msg, "field"), number_or_nan(msg, "dip"),
	       valid ? "OK" : "HELD");
	/* age < 0: the engine has not had one good heading yet. */
	if (!valid && !(age_s >= 0.0))
		printf(" (%s) last good: never", gates[0] ? gates : "?");
	else if (!valid)
		printf(" (%s) last good %.1f s ago", gates[0] ? gates : "?", age_s);
	if (!on_tty)
		putchar('\n');
	fflush(stdout);
}

/* A HEADING waiting for the RAW of its sample. */
struct watch_pending {
	json_t *heading;
};

static void pending_flush(struct watch_pending *p, double truth_deg, int on_tty)
{
	if (!p->heading)
		return;
	print_heading(p->heading, truth_deg, on_tty);
	json_decref(p->heading);
	p->heading = NULL;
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
	/* The human view also asks for RAW, for the simulator's truth; --json stays HEADING only. */
	json_t *cmd = json_pack("{s:s,s:b}", "cmd", "watch", "raw", !as_json);
	struct watch_pending pending = { NULL };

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
				pending_flush(&pending, NAN, on_tty);
				pending.heading = json_incref(msg);
			}
			seen++;
		} else if (cls && !strcmp(cls, "RAW")) {
			if (pending.heading &&
			    number_or_nan(msg, "t") == number_or_nan(pending.heading, "t"))
				pending_flush(&pending, number_or_nan(msg, "true_heading_mag"), on_tty);
		} else if (cls && !strcmp(cls, "ERROR")) {
			fprintf(stderr, "headingd watch: %s\n", json_string_value(json_object_get(msg, "message")));
			rc = -1;
		}
		json_decref(msg);
	}
	if (pending.heading && rc == 0) {
		/* the last one: give its RAW a moment to arrive */
		json_t *msg = NULL;

		if (socket_client_receive(&client, 200, &msg, &err) == 0 &&
		    !strcmp(json_string_value(json_object_get(msg, "class")) ?: "", "RAW") &&
		    number_or_nan(msg, "t") == number_or_nan(pending.heading, "t"))
			pending_flush(&pending, number_or_nan(msg, "true_heading_mag"), on_tty);
		json_decref(msg);
	}
	pending_flush(&pending, NAN, on_tty);
	if (on_tty && !as_json)
		putchar('\n');
	socket_client_close(&client);
	if (rc < 0 && err.code) {
		fprintf(stderr, "headingd watch: %s\n", err.text);
		return 1;
	}
	return rc < 0 ? 1 : 0;
}
