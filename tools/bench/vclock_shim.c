/* vclock_shim: an LD_PRELOAD library for tools/bench/compare_daemon_outputs.sh. The daemon's
 * CLOCK_MONOTONIC and CLOCK_REALTIME become virtual: fixed origins plus one sample period
 * (VCLOCK_PERIOD_NS, default 10 ms) per read of the timerfd armed with that interval (the
 * sample timer). Every sample then has the same time in every run, so two builds' outputs can
 * be compared sample by sample, byte for byte, whatever the machine's load. The timer itself
 * still paces the loop in real time; other clocks are left alone. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#define VCLOCK_MONOTONIC_ORIGIN_NS (1000LL * 1000000000LL)
#define VCLOCK_REALTIME_ORIGIN_NS (1700000000LL * 1000000000LL)

static int sample_fd = -1;
static uint64_t ticks;

static int64_t vclock_period_ns(void)
{
	const char *e = getenv("VCLOCK_PERIOD_NS");

	return e ? atoll(e) : 10000000LL;
}

int timerfd_settime(int fd, int flags, const struct itimerspec *value, struct itimerspec *old)
{
	static int (*real)(int, int, const struct itimerspec *, struct itimerspec *);

	if (!real)
		real = (int (*)(int, int, const struct itimerspec *, struct itimerspec *))dlsym(RTLD_NEXT, "timerfd_settime");
	if (value && (int64_t)value->it_interval.tv_sec * 1000000000LL + value->it_interval.tv_nsec == vclock_period_ns())
		sample_fd = fd;
	return real(fd, flags, value, old);
}

ssize_t read(int fd, void *buf, size_t n)
{
	static ssize_t (*real)(int, void *, size_t);
	ssize_t r;

	if (!real)
		real = (ssize_t (*)(int, void *, size_t))dlsym(RTLD_NEXT, "read");
	r = real(fd, buf, n);
	if (fd == sample_fd && r == (ssize_t)sizeof(uint64_t))
		ticks++;
	return r;
}

int clock_gettime(clockid_t clock, struct timespec *ts)
{
	static int (*real)(clockid_t, struct timespec *);
	int64_t t;

	if (!real)
		real = (int (*)(clockid_t, struct timespec *))dlsym(RTLD_NEXT, "clock_gettime");
	if (clock == CLOCK_MONOTONIC)
		t = VCLOCK_MONOTONIC_ORIGIN_NS;
	else if (clock == CLOCK_REALTIME)
		t = VCLOCK_REALTIME_ORIGIN_NS;
	else
		return real(clock, ts);
	t += (int64_t)ticks * vclock_period_ns();
	ts->tv_sec = t / 1000000000LL;
	ts->tv_nsec = t % 1000000000LL;
	return 0;
}
