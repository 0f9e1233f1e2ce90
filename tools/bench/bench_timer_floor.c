/* bench_timer_floor: what this machine charges a process that does nothing but wake up at
 * 100 Hz on a timerfd (one epoll_wait and one read per tick, as headingd's loop does before
 * any work) and, optionally, write one HEADING-sized line to each of N reader processes over
 * a Unix stream socket (what headingd does for N watching clients). tools/bench/bench_daemon.sh
 * prints it next to the daemon's CPU: on a virtual machine a wake-up costs several times what
 * it does on a Raspberry Pi, and this floor drifts with the host's load, so the daemon's own
 * share is its CPU minus this one.
 * With MCAST 1 the loop also sends, per tick, one datagram of an LCM HEADING event's size
 * over UDP multicast with TTL 0 to a subscriber process (what LCM udpm and its subscriber
 * cost the kernel: the loopback delivery and the wake-up), on a group and port of its own
 * (239.255.76.68:7669) so that it never reaches an LCM program.
 * usage: bench_timer_floor SECONDS [READERS [RATE_HZ [MCAST]]]   (default rate 100 Hz)
 * prints "floor_pct P us_per_tick U" */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/timerfd.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define DEFAULT_RATE_HZ 100
#define MAX_READERS 16
#define LINE_BYTES 336 /* a HEADING line as headingd sends it */
#define DATAGRAM_BYTES 117 /* an LCM HEADING event as headingd publishes it (header, channel, message) */
#define MCAST_GROUP "239.255.76.68"
#define MCAST_PORT 7669

static double cpu_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* A child that reads until end of file, like a watching client; returns the writer's end. */
static int reader_start(void)
{
	int pair[2];
	pid_t pid;

	if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) < 0)
		return -1;
	pid = fork();
	if (pid < 0)
		return -1;
	if (pid == 0) {
		char buf[4096];

		close(pair[0]);
		while (read(pair[1], buf, sizeof(buf)) > 0)
			;
		_exit(0);
	}
	close(pair[1]);
	return pair[0];
}

/* A child that joins the group and reads its datagrams until killed; returns its pid (the
 * parent waits for its "joined" byte, so no datagram goes out before it listens). */
static pid_t mcast_reader_start(void)
{
	int ready[2];
	pid_t pid;
	char c = 0;

	if (pipe(ready) < 0)
		return -1;
	pid = fork();
	if (pid < 0)
		return -1;
	if (pid == 0) {
		struct sockaddr_in addr = { .sin_family = AF_INET, .sin_port = htons(MCAST_PORT) };
		struct ip_mreq mreq = { .imr_interface.s_addr = htonl(INADDR_ANY) };
		int one = 1, fd = socket(AF_INET, SOCK_DGRAM, 0);
		char buf[2048];

		close(ready[0]);
		addr.sin_addr.s_addr = htonl(INADDR_ANY);
		inet_pton(AF_INET, MCAST_GROUP, &mreq.imr_multiaddr);
		if (fd < 0 || setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) < 0 ||
		    bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0 ||
		    setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof(mreq)) < 0) {
			perror("bench_timer_floor: the multicast reader cannot join " MCAST_GROUP);
			_exit(1);
		}
		if (write(ready[1], &c, 1) != 1)
			_exit(1);
		while (recv(fd, buf, sizeof(buf), 0) >= 0)
			;
		_exit(0);
	}
	close(ready[1]);
	if (read(ready[0], &c, 1) != 1) {
		close(ready[0]);
		return -1;
	}
	close(ready[0]);
	return pid;
}

int main(int argc, char **argv)
{
	struct epoll_event ev = { .events = EPOLLIN };
	int seconds = argc > 1 ? atoi(argv[1]) : 5;
	int readers = argc > 2 ? atoi(argv[2]) : 0;
	int rate_hz = argc > 3 ? atoi(argv[3]) : DEFAULT_RATE_HZ;
	int mcast = argc > 4 ? atoi(argv[4]) : 0;
	struct sockaddr_in group = { .sin_family = AF_INET, .sin_port = htons(MCAST_PORT) };
	char datagram[DATAGRAM_BYTES];
	pid_t mcast_pid = -1;
	int mcast_fd = -1;
	struct itimerspec period;
	int reader_fd[MAX_READERS];
	char line[LINE_BYTES];
	int tfd, efd;
	double start, used;
	long ticks;

	if (seconds <= 0 || readers < 0 || readers > MAX_READERS || rate_hz < 1 || rate_hz > 10000 ||
	    mcast < 0 || mcast > 1) {
		fprintf(stderr, "usage: bench_timer_floor SECONDS [READERS (0-%d) [RATE_HZ (1-10000) [MCAST (0|1)]]]\n",
			MAX_READERS);
		return 1;
	}
	if (mcast) {
		unsigned char ttl = 0;

		inet_pton(AF_INET, MCAST_GROUP, &group.sin_addr);
		mcast_pid = mcast_reader_start();
		mcast_fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
		if (mcast_pid < 0 || mcast_fd < 0 ||
		    setsockopt(mcast_fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl)) < 0) {
			perror("bench_timer_floor: multicast needs a route (ip route add 224.0.0.0/4 dev lo)");
			return 1;
		}
		memset(datagram, 'x', sizeof(datagram));
	}
	memset(&period, 0, sizeof(period));
	period.it_interval.tv_nsec = 1000000000L / rate_hz;
	if (rate_hz == 1)
		period.it_interval = (struct timespec){ 1, 0 };
	period.it_value = period.it_interval;
	for (int i = 0; i < readers; i++) {
		reader_fd[i] = reader_start();
		if (reader_fd[i] < 0) {
			perror("bench_timer_floor: cannot start a reader");
			return 1;
		}
	}
	tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	efd = epoll_create1(EPOLL_CLOEXEC);
	if (tfd < 0 || efd < 0 || timerfd_settime(tfd, 0, &period, NULL) < 0 ||
	    epoll_ctl(efd, EPOLL_CTL_ADD, tfd, &ev) < 0) {
		perror("bench_timer_floor: timerfd and epoll must work");
		return 1;
	}
	memset(line, 'x', sizeof(line) - 1);
	line[sizeof(line) - 1] = '\n';
	start = cpu_s();
	for (ticks = 0; ticks < (long)seconds * rate_hz;) {
		uint64_t expirations;

		if (epoll_wait(efd, &ev, 1, 1000) != 1 || read(tfd, &expirations, sizeof(expirations)) <= 0)
			continue;
		ticks += (long)expirations;
		for (int i = 0; i < readers; i++)
			if (send(reader_fd[i], line, sizeof(line), MSG_DONTWAIT | MSG_NOSIGNAL) < 0)
				perror("bench_timer_floor: send");
		if (mcast_fd >= 0 && sendto(mcast_fd, datagram, sizeof(datagram), MSG_DONTWAIT,
					    (struct sockaddr *)&group, sizeof(group)) < 0)
			perror("bench_timer_floor: sendto " MCAST_GROUP);
	}
	used = cpu_s() - start;
	printf("floor_pct %.3f us_per_tick %.1f\n", 100.0 * used / seconds, 1e6 * used / (double)ticks);
	for (int i = 0; i < readers; i++)
		close(reader_fd[i]);
	if (mcast_pid > 0)
		kill(mcast_pid, SIGTERM);
	while (wait(NULL) > 0)
		;
	return 0;
}
