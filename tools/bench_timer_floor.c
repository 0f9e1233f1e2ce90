/* bench_timer_floor: what this machine charges a process that does nothing but wake up at
 * 100 Hz on a timerfd (one epoll_wait and one read per tick, as headingd's loop does before
 * any work). tools/bench_daemon.sh prints it next to the daemon's CPU: on a virtual machine
 * a wake-up costs several times what it does on a Raspberry Pi, and this floor drifts with
 * the host's load, so the daemon's own share is its CPU minus this one.
 * usage: bench_timer_floor SECONDS     prints "floor_pct P us_per_tick U" */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/epoll.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#define RATE_HZ 100

static double cpu_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
	struct itimerspec period = { { 0, 1000000000L / RATE_HZ }, { 0, 1000000000L / RATE_HZ } };
	struct epoll_event ev = { .events = EPOLLIN };
	int seconds = argc > 1 ? atoi(argv[1]) : 5;
	int tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	int efd = epoll_create1(EPOLL_CLOEXEC);
	double start;
	long ticks;

	if (seconds <= 0 || tfd < 0 || efd < 0 || timerfd_settime(tfd, 0, &period, NULL) < 0 ||
	    epoll_ctl(efd, EPOLL_CTL_ADD, tfd, &ev) < 0) {
		fprintf(stderr, "usage: bench_timer_floor SECONDS (and timerfd/epoll must work)\n");
		return 1;
	}
	start = cpu_s();
	for (ticks = 0; ticks < (long)seconds * RATE_HZ;) {
		uint64_t expirations;

		if (epoll_wait(efd, &ev, 1, 1000) == 1 && read(tfd, &expirations, sizeof(expirations)) > 0)
			ticks += (long)expirations;
	}
	printf("floor_pct %.3f us_per_tick %.1f\n", 100.0 * (cpu_s() - start) / seconds,
	       1e6 * (cpu_s() - start) / (double)ticks);
	return 0;
}
