/* subscribe_heading_tool: example C subscriber for headingd's LCM headings.
 *
 *   subscribe_heading_tool [--url URL] [--channel HEADING] [--count N] [--timeout S]
 *
 * Prints one JSON object per headingd.heading_t message (NaN, i.e. "no [location]", printed
 * as null). --count N exits after N messages (0 = run until interrupted); --timeout S exits
 * with status 1 if S seconds pass before --count messages arrived. The URL defaults to
 * $LCM_DEFAULT_URL, else headingd's default udpm://239.255.76.67:7667?ttl=0.
 *
 * It only needs LCM and the generated binding, so it builds on its own too:
 *   cc -o subscribe_heading subscribe_heading_tool.c \
 *      -I tools/bindings/lcm/c tools/bindings/lcm/c/headingd_heading_t.c $(pkg-config --cflags --libs lcm)
 * The loop is the LCM-recommended one: poll() on lcm_get_fileno(), then lcm_handle(). */
#include <math.h>
#include <poll.h>
#include <stdbool.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "headingd_heading_t.h"

#define DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static const char *const reject_names[] = { "field", "dip", "gravity", "rate", "disruptor",
					    "saturated", "holdoff", "sensor", "uncalibrated", "tilt", "calibration",
					    "yaw" };

static void print_number(const char *key, double v)
{
	if (isfinite(v))
		printf("\"%s\":%.17g,", key, v);
	else
		printf("\"%s\":null,", key);
}

struct subscriber {
	long received;
};

static void on_heading(const lcm_recv_buf_t *rbuf, const char *channel, const headingd_heading_t *m,
		       void *user)
{
	(void)rbuf;
	struct subscriber *sub = user;
	sub->received++;
	printf("{\"channel\":\"%s\",\"utime\":%lld,", channel, (long long)m->utime);
	print_number("heading_mag", m->heading_mag);
	print_number("heading_true", m->heading_true);
	print_number("heading_grid", m->heading_grid);
	print_number("declination", m->declination);
	print_number("convergence", m->convergence);
	print_number("pitch", m->pitch);
	print_number("roll", m->roll);
	print_number("field", m->field);
	print_number("dip", m->dip);
	printf("\"valid\":%s,\"reject\":%d,\"reject_names\":[", m->valid ? "true" : "false", (int)m->reject);
	bool first = true;
	for (unsigned bit = 0; bit < sizeof(reject_names) / sizeof(reject_names[0]); bit++) {
		if ((unsigned)m->reject & (1u << bit)) {
			printf("%s\"%s\"", first ? "" : ",", reject_names[bit]);
			first = false;
		}
	}
	printf("],\"age_us\":%lld}\n", (long long)m->age_us);
	fflush(stdout);
}

static double monotonic_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void usage(FILE *f)
{
	fprintf(f, "usage: subscribe_heading_tool [--url URL] [--channel CHANNEL] [--count N] [--timeout S]\n");
}

int main(int argc, char **argv)
{
	const char *url = getenv("LCM_DEFAULT_URL");
	if (!url || !*url)
		url = DEFAULT_URL;
	const char *channel = "HEADING";
	long count = 0;
	double timeout_s = 0.0;
	for (int a = 1; a < argc; a++) {
		const char *arg = argv[a];
		if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
			usage(stdout);
			return 0;
		}
		if (a + 1 >= argc) {
			usage(stderr);
			return 2;
		}
		const char *val = argv[++a];
		if (strcmp(arg, "--url") == 0)
			url = val;
		else if (strcmp(arg, "--channel") == 0)
			channel = val;
		else if (strcmp(arg, "--count") == 0)
			count = strtol(val, NULL, 10);
		else if (strcmp(arg, "--timeout") == 0)
			timeout_s = strtod(val, NULL);
		else {
			usage(stderr);
			return 2;
		}
	}

	lcm_t *lcm = lcm_create(url);
	if (!lcm) {
		fprintf(stderr, "subscribe_heading_tool: cannot open LCM at %s: for udpm this usually means "
				"no multicast route (bring up a network interface, or `ip route add 224.0.0.0/4 "
				"dev lo` for local use)\n", url);
		return 1;
	}
	struct sigaction sa;
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);

	struct subscriber sub = { 0 };
	headingd_heading_t_subscription_t *subscription = headingd_heading_t_subscribe(lcm, channel, on_heading, &sub);
	const double deadline = timeout_s > 0.0 ? monotonic_s() + timeout_s : 0.0;
	struct pollfd pfd = { .fd = lcm_get_fileno(lcm), .events = POLLIN };
	int status = 0;
	while (!stop_requested && (count == 0 || sub.received < count)) {
		int wait_ms = 500;
		if (deadline > 0.0) {
			double left = deadline - monotonic_s();
			if (left <= 0.0) {
				fprintf(stderr, "subscribe_heading_tool: timeout after %.1f s with %ld of %ld messages\n",
					timeout_s, sub.received, count);
				status = 1;
				break;
			}
			wait_ms = left < 0.5 ? (int)(left * 1000.0) + 1 : 500;
		}
		int rc = poll(&pfd, 1, wait_ms);
		if (rc > 0 && lcm_handle(lcm) != 0) {
			fprintf(stderr, "subscribe_heading_tool: lcm_handle failed\n");
			status = 1;
			break;
		}
	}
	headingd_heading_t_unsubscribe(lcm, subscription);
	lcm_destroy(lcm);
	return status;
}
