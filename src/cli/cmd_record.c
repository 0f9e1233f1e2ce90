/* cmd_record: `headingd record --output RAW.csv [--socket PATH] [--count N] [--duration S]`:
 * raw samples from the running daemon in the raw CSV format that `fit` and `replay` read.
 * On the simulator the daemon adds ground truth, written as true_heading_mag, true_pitch,
 * true_roll columns so recordings can be scored; with [disruptors] lines, a disruptor_NAME
 * column each (0/1: the line's state at the sample), so that `replay` learns their fields
 * offline as the daemon does. */
#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/cli/commands.h"
#include "headingd/recording/raw_csv_write.h"
#include "headingd/publish/socket/socket_client.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "headingd/base/clock.h"

/* This row's lines in the header's order (a name the row lacks: inactive). */
static unsigned record_lines(char header[][RAW_CSV_DISRUPTOR_NAME_MAX], size_t header_count, const char **names,
			     size_t count, unsigned lines)
{
	unsigned out = 0;

	for (size_t i = 0; i < header_count; i++)
		for (size_t j = 0; j < count; j++)
			if (!strcmp(header[i], names[j]) && ((lines >> j) & 1u))
				out |= 1u << i;
	return out;
}

int cmd_record_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "output", required_argument, NULL, 'o' },
		{ "socket", required_argument, NULL, 's' },
		{ "count", required_argument, NULL, 'n' },
		{ "duration", required_argument, NULL, 'd' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *path = SOCKET_CLIENT_DEFAULT_PATH, *output = NULL;
	struct socket_client client;
	struct error_info err;
	long count = -1, written = 0;
	double duration_s = -1.0, start_s;
	bool header_done = false;
	char line_names[RAW_CSV_DISRUPTORS_MAX][RAW_CSV_DISRUPTOR_NAME_MAX];
	size_t line_count = 0;
	FILE *out;
	int opt, rc;

	while ((opt = getopt_long(argc, argv, "o:s:n:d:h", options, NULL)) != -1) {
		switch (opt) {
		case 'o':
			output = optarg;
			break;
		case 's':
			path = optarg;
			break;
		case 'n':
			count = strtol(optarg, NULL, 10);
			break;
		case 'd':
			duration_s = strtod(optarg, NULL);
			break;
		case 'h':
			printf("usage: headingd record --output RAW.csv [--socket PATH] [--count N] [--duration S]\n");
			return 0;
		default:
			return 2;
		}
	}
	if (!output) {
		fprintf(stderr, "headingd record: --output RAW.csv is required ('-' for stdout)\n");
		return 2;
	}
	if (socket_client_connect(&client, path, &err) < 0) {
		fprintf(stderr, "headingd record: %s\n", err.text);
		return 1;
	}
	out = strcmp(output, "-") ? fopen(output, "we") : stdout;
	if (!out) {
		fprintf(stderr, "headingd record: cannot create %s: %m\n", output);
		socket_client_close(&client);
		return 1;
	}
	json_t *cmd = json_pack("{s:s,s:b}", "cmd", "watch", "raw", 1);

	rc = socket_client_send(&client, cmd, &err);
	json_decref(cmd);
	start_s = clock_monotonic_s();
	while (rc == 0 && (count < 0 || written < count) &&
	       (duration_s < 0 || clock_monotonic_s() - start_s < duration_s)) {
		json_t *msg = NULL;
		struct sample s;
		struct raw_truth truth;
		bool has_truth;
		const char *cls;

		rc = socket_client_receive(&client, 5000, &msg, &err);
		if (rc < 0)
			break;
		cls = json_string_value(json_object_get(msg, "class"));
		if (cls && !strcmp(cls, "RAW") && socket_protocol_parse_raw(msg, &s, &truth, &has_truth, NULL) == 0 &&
		    s.has_accel && s.has_mag) {
			const char *names[RAW_CSV_DISRUPTORS_MAX];
			unsigned lines;
			size_t n = socket_protocol_parse_raw_lines(msg, names, RAW_CSV_DISRUPTORS_MAX, &lines);

			if (!header_done) {
				/* the daemon's [disruptors] lines, in its order, one column each */
				fprintf(out, "# recorded by headingd record from %s\n", path);
				line_count = n;
				for (size_t i = 0; i < n; i++)
					snprintf(line_names[i], sizeof(line_names[i]), "%s", names[i]);
				raw_csv_write_header_lines(out, has_truth, names, n);
				header_done = true;
			}
			raw_csv_write_row_lines(out, &s, has_truth ? &truth : NULL,
						record_lines(line_names, line_count, names, n, lines), line_count);
			written++;
		} else if (cls && !strcmp(cls, "ERROR")) {
			fprintf(stderr, "headingd record: %s\n", json_string_value(json_object_get(msg, "message")));
			rc = -1;
		}
		json_decref(msg);
	}
	socket_client_close(&client);
	if (out != stdout && fclose(out) != 0) {
		fprintf(stderr, "headingd record: cannot write %s: %m\n", output);
		return 1;
	}
	if (rc < 0 && err.code) {
		fprintf(stderr, "headingd record: %s\n", err.text);
		return 1;
	}
	fprintf(stderr, "headingd record: %ld samples written to %s\n", written, output);
	return rc < 0 ? 1 : 0;
}
