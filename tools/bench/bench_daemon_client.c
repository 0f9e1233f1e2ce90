/* bench_daemon_client: one socket client of tools/bench/bench_daemon.sh. Connects to a running
 * headingd, sends {"cmd":"watch"} and for --seconds S measures, for every HEADING line, the
 * latency from the sensor read to this client: CLOCK_MONOTONIC at receive minus the
 * message's "t" (the sample's CLOCK_MONOTONIC read time, set by the lsm303 driver). Prints
 * one line: messages, p50, p99 and max in microseconds.
 * usage: bench_daemon_client SOCKET SECONDS */
#include <errno.h>

#include "headingd/base/clock.h"
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "headingd/base/clock.h"

#define MAX_SAMPLES 200000

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static double percentile(const double *sorted, size_t n, double p)
{
	size_t i = (size_t)(p * (double)(n - 1) + 0.5);

	return n ? sorted[i] : 0.0;
}

int main(int argc, char **argv)
{
	static char buf[1 << 16];
	static double latency_us[MAX_SAMPLES];
	struct sockaddr_un addr;
	size_t used = 0, n = 0;
	double end_s;
	int fd;

	if (argc != 3) {
		fprintf(stderr, "usage: bench_daemon_client SOCKET SECONDS\n");
		return 2;
	}
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	memset(&addr, 0, sizeof(addr));
	addr.sun_family = AF_UNIX;
	snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", argv[1]);
	if (fd < 0 || connect(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
		fprintf(stderr, "bench_daemon_client: cannot connect to %s: %s\n", argv[1], strerror(errno));
		return 1;
	}
	if (write(fd, "{\"cmd\":\"watch\"}\n", 16) != 16) {
		fprintf(stderr, "bench_daemon_client: cannot send watch: %s\n", strerror(errno));
		return 1;
	}
	end_s = clock_monotonic_s() + strtod(argv[2], NULL);
	while (clock_monotonic_s() < end_s && n < MAX_SAMPLES) {
		struct pollfd pfd = { .fd = fd, .events = POLLIN };
		ssize_t got;
		char *line, *nl;

		if (poll(&pfd, 1, 1000) <= 0)
			continue;
		got = read(fd, buf + used, sizeof(buf) - 1 - used);
		if (got <= 0)
			break;
		used += (size_t)got;
		buf[used] = '\0';
		double now_s = clock_monotonic_s();

		line = buf;
		while ((nl = strchr(line, '\n')) != NULL) {
			*nl = '\0';
			char *t = strstr(line, "\"t\":");

			if (strstr(line, "\"class\":\"HEADING\"") && t && n < MAX_SAMPLES)
				latency_us[n++] = (now_s - strtod(t + 4, NULL)) * 1e6;
			line = nl + 1;
		}
		used -= (size_t)(line - buf);
		memmove(buf, line, used);
	}
	close(fd);
	qsort(latency_us, n, sizeof(latency_us[0]), compare_double);
	printf("messages %zu p50_us %.0f p99_us %.0f max_us %.0f\n", n, percentile(latency_us, n, 0.50),
	       percentile(latency_us, n, 0.99), n ? latency_us[n - 1] : 0.0);
	return n > 0 ? 0 : 1;
}
