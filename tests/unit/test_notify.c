/* test_notify: sd_notify messages as systemd would receive them.
 *
 * A datagram socket in a temp dir stands in for systemd's notify socket (NOTIFY_SOCKET);
 * the watchdog settings come from WATCHDOG_USEC/WATCHDOG_PID exactly as systemd sets them.
 * sd_notify sends synchronously, so after each call the datagram is either queued or not:
 * a non-blocking receive tells which, without sleeping. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "check.h"
#include "headingd/daemon/notify.h"

static int receiver = -1;

/* Next datagram as a string, or "" when none is queued. */
static const char *next_message(void)
{
	static char buf[1024];
	ssize_t n = recv(receiver, buf, sizeof(buf) - 1, MSG_DONTWAIT);

	if (n < 0)
		n = 0;
	buf[n] = '\0';
	return buf;
}

static void set_watchdog_env(const char *usec, long pid)
{
	char pidtext[32];

	snprintf(pidtext, sizeof(pidtext), "%ld", pid);
	setenv("WATCHDOG_USEC", usec, 1);
	setenv("WATCHDOG_PID", pidtext, 1);
}

int main(void)
{
	char dir[] = "/tmp/headingd-notify-XXXXXX";
	struct sockaddr_un addr = { .sun_family = AF_UNIX };
	struct notify n;
	const char *msg;

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	snprintf(addr.sun_path, sizeof(addr.sun_path), "%s/notify", dir);
	receiver = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (receiver < 0 || bind(receiver, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
		perror("notify receiver");
		return 1;
	}

	/* Outside systemd: everything is a silent no-op */
	unsetenv("NOTIFY_SOCKET");
	unsetenv("WATCHDOG_USEC");
	unsetenv("WATCHDOG_PID");
	notify_init(&n);
	CHECK(!n.watchdog_enabled);
	CHECK_INT_EQ(notify_watchdog_interval_us(&n), 0);
	CHECK_INT_EQ(notify_ready(&n, "ready"), 0);
	CHECK_INT_EQ(notify_watchdog(&n, true, 1000), 0);
	CHECK(!notify_watchdog_due(&n, 1000000000ull));
	CHECK(strcmp(next_message(), "") == 0);

	/* Under systemd with WatchdogSec=5 */
	setenv("NOTIFY_SOCKET", addr.sun_path, 1);
	set_watchdog_env("5000000", (long)getpid());
	notify_init(&n);
	CHECK(n.watchdog_enabled);
	CHECK_INT_EQ(n.watchdog_timeout_us, 5000000);
	CHECK_INT_EQ(notify_watchdog_interval_us(&n), 2500000);   /* half, as sd_watchdog_enabled(3) advises */

	CHECK_INT_EQ(notify_ready(&n, "running: LSM303AGR at 100 Hz"), 0);
	msg = next_message();
	CHECK_MSG(strcmp(msg, "READY=1\nSTATUS=running: LSM303AGR at 100 Hz") == 0, "got \"%s\"", msg);

	CHECK_INT_EQ(notify_status(&n, "sensor absent: retrying in 2 s\nsecond line dropped"), 0);
	msg = next_message();
	CHECK_MSG(strcmp(msg, "STATUS=sensor absent: retrying in 2 s") == 0, "got \"%s\"", msg);

	/* watchdog: due at once, pings only while healthy */
	CHECK(notify_watchdog_due(&n, 10000000));
	CHECK_INT_EQ(notify_watchdog(&n, false, 10000000), 0);
	CHECK(strcmp(next_message(), "") == 0);
	CHECK_INT_EQ(n.pings_withheld, 1);
	CHECK(notify_watchdog_due(&n, 10000000));       /* still due: nothing was sent */
	CHECK_INT_EQ(notify_watchdog(&n, true, 10000000), 0);
	msg = next_message();
	CHECK_MSG(strcmp(msg, "WATCHDOG=1") == 0, "got \"%s\"", msg);
	CHECK_INT_EQ(n.pings_sent, 1);
	CHECK(!notify_watchdog_due(&n, 10000000 + 2499999));
	CHECK(notify_watchdog_due(&n, 10000000 + 2500000));

	CHECK_INT_EQ(notify_reloading(&n, "reloading /etc/headingd/headingd.conf"), 0);
	msg = next_message();
	CHECK_MSG(strcmp(msg, "RELOADING=1\nSTATUS=reloading /etc/headingd/headingd.conf") == 0, "got \"%s\"", msg);
	CHECK_INT_EQ(notify_stopping(&n, NULL), 0);
	msg = next_message();
	CHECK_MSG(strcmp(msg, "STOPPING=1") == 0, "got \"%s\"", msg);
	CHECK(strcmp(next_message(), "") == 0);         /* nothing else was sent */

	/* WATCHDOG_PID of another process (a parent's duty): the watchdog stays off */
	set_watchdog_env("5000000", (long)getpid() + 1);
	notify_init(&n);
	CHECK(!n.watchdog_enabled);
	CHECK_INT_EQ(notify_watchdog(&n, true, 1), 0);
	CHECK(strcmp(next_message(), "") == 0);

	/* a receiver that went away: the error is reported, never fatal */
	set_watchdog_env("5000000", (long)getpid());
	notify_init(&n);
	close(receiver);
	unlink(addr.sun_path);
	CHECK(notify_ready(&n, "ready") < 0);
	CHECK(n.last_rc < 0);
	CHECK(notify_watchdog(&n, true, 1) < 0 && n.pings_sent == 0);

	rmdir(dir);
	return check_exit();
}
