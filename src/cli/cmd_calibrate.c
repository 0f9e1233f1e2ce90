/* cmd_calibrate: `headingd calibrate`: recalibrate through the running daemon, which owns the
 * bus. It starts a session, shows coverage progress with guidance, asks for the fit, shows
 * the quality report and the heading error to expect, and applies it (--yes or a prompt).
 *
 *   headingd calibrate [--socket PATH] [--method auto|ellipsoid|minmax|planar] [--accel]
 *                      [--report FILE.svg] [--yes] [--timeout S]
 *   headingd calibrate --rollback [--socket PATH]
 *   headingd calibrate --standalone --config FILE [...]   (no daemon: open the bus here)
 *
 * Exit status: 0 applied (or rolled back), 1 error or refused, 2 fit rejected,
 * 3 not applied (declined, cancelled, or no --yes without a terminal). */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "headingd/calib/calib_file.h"
#include "headingd/calib/calib_report_svg.h"
#include "headingd/cli/commands.h"
#include "headingd/daemon/daemon.h"
#include "headingd/publish/socket/socket_client.h"
#include "headingd/base/clock.h"

struct calibrate_args {
	const char *socket_path, *method, *report, *config;
	bool accel, yes, rollback, standalone;
	double timeout_s;
};

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headingd calibrate [--socket PATH] [--method auto|ellipsoid|minmax|planar] [--accel]\n"
		"                          [--report FILE.svg] [--yes] [--timeout S]\n"
		"       headingd calibrate --rollback [--socket PATH]\n"
		"       headingd calibrate --standalone --config FILE [options]\n"
		"Tumble the robot slowly through every orientation (a ground robot: turn it on the spot with\n"
		"--method planar) until coverage reaches the goal, or press Enter to fit what there is.\n");
}

static const char *class_of(json_t *msg)
{
	return json_string_value(json_object_get(msg, "class")) ?: "";
}

static const char *state_of(json_t *msg)
{
	return json_string_value(json_object_get(msg, "state")) ?: "";
}

static int fail_reply(json_t *msg)
{
	fprintf(stderr, "headingd calibrate: %s\n", json_string_value(json_object_get(msg, "message")) ?: "error");
	return 1;
}

static void show_progress(json_t *msg, bool tty, double *last_print_s)
{
	double coverage = json_number_value(json_object_get(msg, "coverage"));
	double goal = json_number_value(json_object_get(msg, "goal"));
	long samples = (long)json_integer_value(json_object_get(msg, "samples"));
	const char *guidance = json_string_value(json_object_get(msg, "guidance")) ?: "";
	double share = goal > 0.0 ? coverage / goal : 0.0;
	int filled = (int)(share * 30.0 + 0.5);
	char bar[31];

	if (filled > 30)
		filled = 30;
	memset(bar, '#', (size_t)filled);
	memset(bar + filled, '.', (size_t)(30 - filled));
	bar[30] = '\0';
	if (tty) {
		printf("\r\033[K[%s] %3.0f%% of goal, %ld samples  %.70s", bar, 100.0 * share, samples, guidance);
		fflush(stdout);
	} else if (clock_monotonic_s() - *last_print_s >= 2.0) {
		printf("coverage %.0f%% of goal (%.0f%% of the sphere), %ld samples; %s\n", 100.0 * share,
		       100.0 * coverage, samples, guidance);
		fflush(stdout);
		*last_print_s = clock_monotonic_s();
	}
}

/* Enter on stdin ends collection early; EOF (no terminal, /dev/null) just stops listening. */
static bool enter_pressed(bool *stdin_open)
{
	struct pollfd pfd = { .fd = STDIN_FILENO, .events = POLLIN };
	char buf[256];
	ssize_t n;

	if (!*stdin_open || poll(&pfd, 1, 0) <= 0)
		return false;
	n = read(STDIN_FILENO, buf, sizeof(buf));
	if (n <= 0) {
		*stdin_open = false;
		return false;
	}
	return memchr(buf, '\n', (size_t)n) != NULL;
}

static int send_action(struct socket_client *c, const char *action, json_t *extra, json_t **reply, int timeout_ms,
		       struct error_info *err)
{
	json_t *cmd = json_pack("{s:s,s:s}", "cmd", "calibrate", "action", action);
	int rc;

	if (extra)
		json_object_update(cmd, extra);
	rc = socket_client_request(c, cmd, "CALIBRATE", timeout_ms, reply, err);
	/* Progress objects keep arriving while a session runs: wait for the answer to ours. */
	while (rc == 0 && !strcmp(class_of(*reply), "CALIBRATE") &&
	       strcmp(json_string_value(json_object_get(*reply, "action")) ?: "", action) != 0) {
		json_decref(*reply);
		*reply = NULL;
		rc = socket_client_receive(c, timeout_ms, reply, err);
	}
	json_decref(cmd);
	return rc;
}

static void print_report(json_t *report)
{
	json_t *al = json_object_get(report, "alignment");

	printf("\nmethod: %s\n  why: %s\n", json_string_value(json_object_get(report, "method")),
	       json_string_value(json_object_get(report, "reason")));
	printf("samples: %lld (%lld outliers rejected)\n", json_integer_value(json_object_get(report, "samples")),
	       json_integer_value(json_object_get(report, "outliers")));
	printf("residual: %.2f %% of the field; coverage %.0f %%, largest gap %.0f deg\n",
	       json_number_value(json_object_get(report, "residual_rms_pct")),
	       json_number_value(json_object_get(report, "coverage_pct")),
	       json_number_value(json_object_get(report, "largest_gap_deg")));
	printf("field: fitted %.1f uT, expected %.1f uT\n", json_number_value(json_object_get(report, "fitted_field")),
	       json_number_value(json_object_get(report, "expected_field")));
	if (json_object_get(al, "verdict"))
		printf("mag-to-accel alignment: %s\n", json_string_value(json_object_get(al, "verdict")));
	else if (json_object_get(al, "skipped"))
		printf("mag-to-accel alignment: not estimated (%s)\n", json_string_value(json_object_get(al, "skipped")));
	printf("expected heading error: about %.2f deg (1 sigma)\n",
	       json_number_value(json_object_get(report, "expected_error_deg")));
	printf("verdict: %s: %s\n", json_is_true(json_object_get(report, "accepted")) ? "ACCEPTED" : "REJECTED",
	       json_string_value(json_object_get(report, "verdict")));
}

static int write_report_svg(const char *path, json_t *fitted, struct error_info *err)
{
	json_t *report = json_object_get(fitted, "report");
	json_t *samples = json_object_get(fitted, "samples");
	const char *file = json_string_value(json_object_get(fitted, "file"));
	struct calib_report_summary sum;
	struct calibration cal;
	struct calib_file_meta meta;
	size_t n = json_array_size(samples), i;
	double (*raw)[3] = calloc(n + 1, sizeof(*raw));
	json_t *row;
	FILE *out;
	int rc;

	calibration_identity(&cal);
	if (!file || !raw || calib_file_parse(file, strlen(file), "the daemon's fit", &cal, &meta, err) < 0) {
		free(raw);
		return !raw ? -ENOMEM : !file ? error_info_set(err, -EPROTO, "the daemon sent no calibration") : err->code;
	}
	json_array_foreach(samples, i, row) {
		for (int k = 0; k < 3; k++)
			raw[i][k] = json_number_value(json_array_get(row, (size_t)k));
	}
	memset(&sum, 0, sizeof(sum));
	sum.method = json_string_value(json_object_get(report, "method"));
	sum.reason = json_string_value(json_object_get(report, "reason"));
	sum.residual_rms_pct = json_number_value(json_object_get(report, "residual_rms_pct"));
	sum.coverage_pct = json_number_value(json_object_get(report, "coverage_pct"));
	sum.largest_gap_deg = json_number_value(json_object_get(report, "largest_gap_deg"));
	sum.expected_error_deg = json_number_value(json_object_get(report, "expected_error_deg"));
	sum.field_reference_ut = json_number_value(json_object_get(report, "field_reference"));
	sum.fitted_field_ut = json_number_value(json_object_get(report, "fitted_field"));
	sum.expected_field_ut = json_number_value(json_object_get(report, "expected_field"));
	/* the rotation applied: an estimate left out is not in the calibration */
	sum.alignment_deg = json_is_true(json_object_get(json_object_get(report, "alignment"), "applied"))
		? json_number_value(json_object_get(json_object_get(report, "alignment"), "angle_deg"))
		: NAN;
	sum.accepted = json_is_true(json_object_get(report, "accepted"));
	sum.verdict = json_string_value(json_object_get(report, "verdict"));
	sum.sample_count = (size_t)json_integer_value(json_object_get(report, "samples"));
	sum.outlier_count = (size_t)json_integer_value(json_object_get(report, "outliers"));
	out = fopen(path, "we");
	if (!out) {
		free(raw);
		return error_info_set(err, -errno, "cannot create %s: %s", path, strerror(errno));
	}
	rc = calib_report_svg_write(out, (const double (*)[3])raw, n, &cal, &sum, err);
	if (fclose(out) != 0 && rc == 0)
		rc = error_info_set(err, -EIO, "cannot write %s", path);
	free(raw);
	return rc;
}

static bool confirm(bool yes)
{
	char line[16];

	if (yes)
		return true;
	if (!isatty(STDIN_FILENO)) {
		printf("not applied: no terminal to ask on (pass --yes to apply without asking)\n");
		return false;
	}
	printf("Apply this calibration now? [y/N] ");
	fflush(stdout);
	if (!fgets(line, sizeof(line), stdin))
		return false;
	return line[0] == 'y' || line[0] == 'Y';
}

static int run_session(const struct calibrate_args *a)
{
	struct socket_client c;
	struct error_info err;
	json_t *msg = NULL, *extra;
	bool tty = isatty(STDOUT_FILENO), stdin_open = true;
	double start_s = clock_monotonic_s(), last_print_s = 0.0;
	int status = 1, rc;

	if (socket_client_connect(&c, a->socket_path, &err) < 0) {
		fprintf(stderr, "headingd calibrate: %s\n", err.text);
		return 1;
	}
	if (a->rollback) {
		rc = send_action(&c, "rollback", NULL, &msg, 10000, &err);
		if (rc == 0 && !strcmp(class_of(msg), "CALIBRATE")) {
			printf("rolled back: %s is the previous calibration again, in force now\n",
			       json_string_value(json_object_get(msg, "path")));
			status = 0;
		} else {
			status = rc < 0 ? (fprintf(stderr, "headingd calibrate: %s\n", err.text), 1) : fail_reply(msg);
		}
		goto out;
	}
	extra = json_pack("{s:s,s:b,s:f}", "method", a->method, "accel", a->accel, "timeout", a->timeout_s);
	rc = send_action(&c, "start", extra, &msg, 5000, &err);
	json_decref(extra);
	if (rc < 0 || strcmp(class_of(msg), "CALIBRATE")) {
		status = rc < 0 ? (fprintf(stderr, "headingd calibrate: %s\n", err.text), 1) : fail_reply(msg);
		goto out;
	}
	printf("collecting: tumble the sensor slowly through every orientation; Enter fits what there is\n");
	for (;;) {
		const char *state = state_of(msg);

		if (!strcmp(class_of(msg), "CALIBRATE")) {
			show_progress(msg, tty, &last_print_s);
			if (!strcmp(state, "ready") || !strcmp(state, "timeout"))
				break;
		}
		if (enter_pressed(&stdin_open))
			break;
		if (a->timeout_s > 0.0 && clock_monotonic_s() - start_s > a->timeout_s + 2.0)
			break;
		json_decref(msg);
		msg = NULL;
		rc = socket_client_receive(&c, 1000, &msg, &err);
		if (rc == -ETIMEDOUT)
			continue;
		if (rc < 0) {
			fprintf(stderr, "\nheadingd calibrate: %s\n", err.text);
			goto out;
		}
		if (!strcmp(class_of(msg), "ERROR")) {
			status = fail_reply(msg);
			goto out;
		}
	}
	if (tty)
		putchar('\n');
	printf("collection done (%s); fitting...\n", state_of(msg));
	json_decref(msg);
	msg = NULL;
	extra = json_pack("{s:b}", "samples", a->report != NULL);
	rc = send_action(&c, "fit", extra, &msg, 30000, &err);
	json_decref(extra);
	if (rc < 0 || strcmp(class_of(msg), "CALIBRATE")) {
		status = rc < 0 ? (fprintf(stderr, "headingd calibrate: %s\n", err.text), 1) : fail_reply(msg);
		goto out;
	}
	print_report(json_object_get(msg, "report"));
	if (a->report) {
		if (write_report_svg(a->report, msg, &err) < 0)
			fprintf(stderr, "headingd calibrate: report not written: %s\n", err.text);
		else
			printf("report: %s\n", a->report);
	}
	if (!json_is_true(json_object_get(json_object_get(msg, "report"), "accepted"))) {
		printf("the fit was rejected: the previous calibration stays in force\n");
		json_decref(msg);
		msg = NULL;
		send_action(&c, "cancel", NULL, &msg, 5000, &err);
		status = 2;
		goto out;
	}
	if (!confirm(a->yes)) {
		json_decref(msg);
		msg = NULL;
		send_action(&c, "cancel", NULL, &msg, 5000, &err);
		printf("cancelled: the previous calibration stays in force\n");
		status = 3;
		goto out;
	}
	json_decref(msg);
	msg = NULL;
	rc = send_action(&c, "apply", NULL, &msg, 10000, &err);
	if (rc == 0 && !strcmp(class_of(msg), "CALIBRATE")) {
		printf("applied and saved to %s (the previous one is kept: `headingd calibrate --rollback`)\n",
		       json_string_value(json_object_get(msg, "path")));
		status = 0;
	} else {
		status = rc < 0 ? (fprintf(stderr, "headingd calibrate: %s\n", err.text), 1) : fail_reply(msg);
	}
out:
	json_decref(msg);
	socket_client_close(&c);
	return status;
}

/* --standalone: no daemon owns the bus, so run one here on a private socket for the length
 * of the session and talk to it exactly as to the system's daemon. */
static int run_standalone(struct calibrate_args *a)
{
	char dir[] = "/tmp/headingd-calibrate.XXXXXX";
	char sock[sizeof(dir) + 16];
	struct daemon_options opts = { 0 };
	pid_t child;
	int status;

	if (!mkdtemp(dir)) {
		fprintf(stderr, "headingd calibrate: cannot create a temporary directory: %s\n", strerror(errno));
		return 1;
	}
	snprintf(sock, sizeof(sock), "%s/s.sock", dir);
	opts.config_path = a->config;
	opts.socket_path = sock;
	opts.lcm_url = "memq://";
	child = fork();
	if (child == 0) {
		int null_fd = open("/dev/null", O_RDONLY);

		if (null_fd >= 0)
			dup2(null_fd, STDIN_FILENO);
		_exit(daemon_run(&opts));
	}
	for (int i = 0; i < 100 && access(sock, F_OK) != 0; i++) {
		if (waitpid(child, &status, WNOHANG) == child) {
			fprintf(stderr, "headingd calibrate: could not open the sensor with %s (see above)\n", a->config);
			rmdir(dir);
			return 1;
		}
		usleep(50000);
	}
	a->socket_path = sock;
	status = run_session(a);
	kill(child, SIGTERM);
	waitpid(child, NULL, 0);
	unlink(sock);
	rmdir(dir);
	return status;
}

int cmd_calibrate_main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "socket", required_argument, NULL, 's' },  { "method", required_argument, NULL, 'm' },
		{ "accel", no_argument, NULL, 'a' },         { "report", required_argument, NULL, 'r' },
		{ "yes", no_argument, NULL, 'y' },           { "timeout", required_argument, NULL, 't' },
		{ "rollback", no_argument, NULL, 'R' },      { "standalone", no_argument, NULL, 'S' },
		{ "config", required_argument, NULL, 'c' },  { "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	struct calibrate_args a = {
		.socket_path = SOCKET_CLIENT_DEFAULT_PATH, .method = "auto", .timeout_s = 300.0,
		.config = DAEMON_DEFAULT_CONFIG,
	};
	int opt;

	while ((opt = getopt_long(argc, argv, "s:m:ar:yt:RSc:h", options, NULL)) != -1) {
		switch (opt) {
		case 's': a.socket_path = optarg; break;
		case 'm': a.method = optarg; break;
		case 'a': a.accel = true; break;
		case 'r': a.report = optarg; break;
		case 'y': a.yes = true; break;
		case 't': a.timeout_s = strtod(optarg, NULL); break;
		case 'R': a.rollback = true; break;
		case 'S': a.standalone = true; break;
		case 'c': a.config = optarg; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 1;
		}
	}
	signal(SIGPIPE, SIG_IGN);
	return a.standalone ? run_standalone(&a) : run_session(&a);
}
