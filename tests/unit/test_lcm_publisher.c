/* test_lcm_publisher: every heading_t / raw_sample_t field survives encode -> LCM -> decode
 * exactly (memq:// round trip in this process), reject bits pass unchanged, missing location
 * is NaN, connect failures are retried with backoff on the caller's clock.
 *
 * udpm part: a forked child enters a private network namespace (unshare CLONE_NEWNET, falling
 * back to a user namespace), where lo starts down and there is no route: lcm_create must fail
 * with the "no multicast route" reason; the child then brings lo up with MULTICAST and adds
 * 224.0.0.0/4 dev lo (the Wi-Fi-comes-back case), tick() must reconnect and a heading must
 * loop back over real multicast. Nothing touches this machine's interfaces: the parent stays
 * in its namespace and the child's namespace dies with it. Skipped (with a message) only when
 * namespaces are not permitted. */
#include <errno.h>
#include <math.h>
#include <net/if.h>
#include <net/route.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "check.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd_heading_t.h"
#include "headingd_raw_sample_t.h"

struct heading_capture {
	int count;
	char channel[64];
	headingd_heading_t msg;
};

struct raw_capture {
	int count;
	headingd_raw_sample_t msg;
};

static void on_heading(const lcm_recv_buf_t *rbuf, const char *channel, const headingd_heading_t *msg,
		       void *user)
{
	(void)rbuf;
	struct heading_capture *cap = user;
	cap->count++;
	snprintf(cap->channel, sizeof(cap->channel), "%s", channel);
	cap->msg = *msg;
}

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, const headingd_raw_sample_t *msg,
		   void *user)
{
	(void)rbuf;
	(void)channel;
	struct raw_capture *cap = user;
	cap->count++;
	cap->msg = *msg;
}

/* Values chosen so that any mix-up of fields or a float/double truncation shows. */
static struct heading_output sample_output(void)
{
	struct heading_output out;
	memset(&out, 0, sizeof(out));
	out.t_s = 12.5;
	out.heading_mag_deg = 123.456789012345;
	out.heading_true_deg = 125.9876543210987;
	out.heading_grid_deg = 124.1111111111111;
	out.declination_deg = 2.5308641975308;
	out.convergence_deg = 1.8765432109876;
	out.pitch_deg = -3.14159265358979;
	out.roll_deg = 7.77777777777777;
	out.field_ut = 48.123456789;
	out.dip_deg = 66.6543210987;
	out.valid = true;
	out.reject = 0;
	out.age_s = 0.0;
	return out;
}

static void drain(lcm_t *lcm, int *counter, int want)
{
	for (int i = 0; i < 20 && *counter < want; i++)
		lcm_handle_timeout(lcm, 100);
}

static void test_memq_round_trip(void)
{
	struct lcm_publisher_config cfg;
	lcm_publisher_config_defaults(&cfg);
	snprintf(cfg.url, sizeof(cfg.url), "memq://");
	struct lcm_publisher pub;
	struct error_info err;
	error_info_clear(&err);
	CHECK_INT_EQ(lcm_publisher_init(&pub, &cfg, 0.0, &err), 0);
	CHECK(lcm_publisher_connected(&pub));
	CHECK(pub.reason[0] == '\0');
	CHECK(lcm_publisher_next_due_s(&pub, 0.0) < 0.0);
	if (!pub.lcm)
		return;
	lcm_t *lcm = pub.lcm;
	struct heading_capture cap = { 0 };
	headingd_heading_t_subscription_t *sub = headingd_heading_t_subscribe(lcm, "HEADING", on_heading, &cap);
	struct raw_capture rcap = { 0 };
	headingd_raw_sample_t_subscription_t *rsub =
		headingd_raw_sample_t_subscribe(lcm, "HEADING_RAW", on_raw, &rcap);

	/* Every field, exactly. */
	struct heading_output out = sample_output();
	const int64_t utime = 1735689600123456LL; /* 2025-01-01T00:00:00.123456Z */
	CHECK_INT_EQ(lcm_publisher_publish_heading(&pub, &out, utime), 0);
	drain(lcm, &cap.count, 1);
	CHECK_INT_EQ(cap.count, 1);
	CHECK(strcmp(cap.channel, "HEADING") == 0);
	CHECK_INT_EQ(cap.msg.utime, utime);
	CHECK(cap.msg.heading_mag == out.heading_mag_deg);
	CHECK(cap.msg.heading_true == out.heading_true_deg);
	CHECK(cap.msg.heading_grid == out.heading_grid_deg);
	CHECK(cap.msg.declination == out.declination_deg);
	CHECK(cap.msg.convergence == out.convergence_deg);
	CHECK(cap.msg.pitch == out.pitch_deg);
	CHECK(cap.msg.roll == out.roll_deg);
	CHECK(cap.msg.field == out.field_ut);
	CHECK(cap.msg.dip == out.dip_deg);
	CHECK_INT_EQ(cap.msg.valid, 1);
	CHECK_INT_EQ(cap.msg.reject, 0);
	CHECK_INT_EQ(cap.msg.age_us, 0);

	/* Each reject bit alone, then all at once: the wire value is the engine's bitmask. */
	const unsigned bits[] = { HEADING_REJECT_FIELD, HEADING_REJECT_DIP, HEADING_REJECT_GRAVITY,
				  HEADING_REJECT_RATE, HEADING_REJECT_DISRUPTOR, HEADING_REJECT_SATURATED,
				  HEADING_REJECT_HOLDOFF, HEADING_REJECT_SENSOR, HEADING_REJECT_UNCALIBRATED };
	const int32_t wire[] = { HEADINGD_HEADING_T_REJECT_FIELD, HEADINGD_HEADING_T_REJECT_DIP,
				 HEADINGD_HEADING_T_REJECT_GRAVITY, HEADINGD_HEADING_T_REJECT_RATE,
				 HEADINGD_HEADING_T_REJECT_DISRUPTOR, HEADINGD_HEADING_T_REJECT_SATURATED,
				 HEADINGD_HEADING_T_REJECT_HOLDOFF, HEADINGD_HEADING_T_REJECT_SENSOR,
				 HEADINGD_HEADING_T_REJECT_UNCALIBRATED };
	unsigned all = 0;
	for (size_t i = 0; i < sizeof(bits) / sizeof(bits[0]); i++) {
		out.valid = false;
		out.reject = bits[i];
		out.age_s = 0.25 * (double)(i + 1);
		all |= bits[i];
		int before = cap.count;
		CHECK_INT_EQ(lcm_publisher_publish_heading(&pub, &out, utime + (int64_t)i), 0);
		drain(lcm, &cap.count, before + 1);
		CHECK_INT_EQ(cap.count, before + 1);
		CHECK_INT_EQ(cap.msg.reject, wire[i]);
		CHECK_INT_EQ(cap.msg.valid, 0);
		CHECK_INT_EQ(cap.msg.age_us, 250000LL * (long long)(i + 1));
	}
	out.reject = all;
	int before = cap.count;
	lcm_publisher_publish_heading(&pub, &out, utime);
	drain(lcm, &cap.count, before + 1);
	CHECK_INT_EQ(cap.msg.reject, 511);

	/* No [location]: true/grid/declination/convergence are NaN on the wire. */
	out = sample_output();
	out.heading_true_deg = NAN;
	out.heading_grid_deg = NAN;
	out.declination_deg = NAN;
	out.convergence_deg = NAN;
	out.age_s = 1.0000005; /* rounds to the nearest microsecond */
	before = cap.count;
	lcm_publisher_publish_heading(&pub, &out, utime);
	drain(lcm, &cap.count, before + 1);
	CHECK_INT_EQ(cap.count, before + 1);
	CHECK(isnan(cap.msg.heading_true));
	CHECK(isnan(cap.msg.heading_grid));
	CHECK(isnan(cap.msg.declination));
	CHECK(isnan(cap.msg.convergence));
	CHECK(cap.msg.heading_mag == out.heading_mag_deg);
	CHECK_INT_EQ(cap.msg.age_us, 1000001);

	/* Never had a good heading (non-finite age): -1, not an overflowed integer. */
	out.age_s = INFINITY;
	before = cap.count;
	lcm_publisher_publish_heading(&pub, &out, utime);
	drain(lcm, &cap.count, before + 1);
	CHECK_INT_EQ(cap.msg.age_us, -1);

	/* Raw sample, every field. */
	struct sample s;
	memset(&s, 0, sizeof(s));
	s.t_s = 3.0;
	s.has_accel = s.has_mag = true;
	const double accel[3] = { 0.123456789, -0.987654321, 9.80665 };
	const double mag[3] = { 21.5, -3.25, -44.125 };
	const int16_t araw[3] = { 32767, -32768, 1234 };
	const int16_t mraw[3] = { -1, 2047, -2048 };
	for (int i = 0; i < 3; i++) {
		s.accel_mps2[i] = accel[i];
		s.mag_ut[i] = mag[i];
		s.accel_raw[i] = araw[i];
		s.mag_raw[i] = mraw[i];
	}
	s.saturated = SAMPLE_SAT_ACCEL_X | SAMPLE_SAT_MAG_Z;
	CHECK_INT_EQ(lcm_publisher_publish_raw(&pub, &s, utime + 7), 0);
	drain(lcm, &rcap.count, 1);
	CHECK_INT_EQ(rcap.count, 1);
	CHECK_INT_EQ(rcap.msg.utime, utime + 7);
	for (int i = 0; i < 3; i++) {
		CHECK(rcap.msg.accel_mps2[i] == accel[i]);
		CHECK(rcap.msg.mag_ut[i] == mag[i]);
		CHECK_INT_EQ(rcap.msg.accel_raw[i], araw[i]);
		CHECK_INT_EQ(rcap.msg.mag_raw[i], mraw[i]);
	}
	CHECK(isnan(rcap.msg.temperature_c));
	CHECK_INT_EQ(rcap.msg.saturated, SAMPLE_SAT_ACCEL_X | SAMPLE_SAT_MAG_Z);
	s.has_temperature = true;
	s.temperature_c = 23.875;
	lcm_publisher_publish_raw(&pub, &s, utime);
	drain(lcm, &rcap.count, 2);
	CHECK_INT_EQ(rcap.count, 2);
	CHECK(rcap.msg.temperature_c == 23.875);

	/* Raw publishing off: nothing sent, nothing counted as an error. */
	pub.config.publish_raw = false;
	CHECK_INT_EQ(lcm_publisher_publish_raw(&pub, &s, utime), 0);
	lcm_handle_timeout(lcm, 50);
	CHECK_INT_EQ(rcap.count, 2);

	CHECK_INT_EQ(pub.counters.published, 13);
	CHECK_INT_EQ(pub.counters.raw_published, 2);
	CHECK_INT_EQ(pub.counters.publish_errors, 0);

	headingd_heading_t_unsubscribe(lcm, sub);
	headingd_raw_sample_t_unsubscribe(lcm, rsub);
	lcm_publisher_close(&pub);
	CHECK(!lcm_publisher_connected(&pub));
	lcm_publisher_close(&pub); /* twice is harmless */
}

static void test_reconnect_backoff(void)
{
	struct lcm_publisher_config cfg;
	lcm_publisher_config_defaults(&cfg);
	snprintf(cfg.url, sizeof(cfg.url), "bogus://nowhere");
	cfg.retry_initial_s = 1.0;
	cfg.retry_max_s = 4.0;
	struct lcm_publisher pub;
	struct error_info err;
	error_info_clear(&err);
	int rc = lcm_publisher_init(&pub, &cfg, 100.0, &err);
	CHECK(rc < 0);
	CHECK_INT_EQ(err.code, rc);
	CHECK(!lcm_publisher_connected(&pub));
	CHECK_MSG(strstr(pub.reason, "bogus") && strstr(pub.reason, "memq://"), "reason: %s", pub.reason);
	CHECK_MSG(strstr(err.text, "bogus") != NULL, "err: %s", err.text);
	CHECK_NEAR(lcm_publisher_next_due_s(&pub, 100.0), 1.0, 1e-9);

	/* Publishing while disconnected is counted, not fatal. */
	struct heading_output out = sample_output();
	CHECK_INT_EQ(lcm_publisher_publish_heading(&pub, &out, 1), -ENOTCONN);
	CHECK_INT_EQ(pub.counters.dropped_unconnected, 1);

	/* Not due yet: no attempt. */
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 100.5), 0);
	CHECK_INT_EQ(pub.counters.connect_attempts, 1);
	/* Due: fails again; delays double 1 -> 2 -> 4 and stop at the cap. */
	CHECK(lcm_publisher_tick(&pub, 101.0) < 0);
	CHECK_NEAR(lcm_publisher_next_due_s(&pub, 101.0), 2.0, 1e-9);
	CHECK(lcm_publisher_tick(&pub, 103.0) < 0);
	CHECK_NEAR(lcm_publisher_next_due_s(&pub, 103.0), 4.0, 1e-9);
	CHECK(lcm_publisher_tick(&pub, 107.0) < 0);
	CHECK_NEAR(lcm_publisher_next_due_s(&pub, 107.0), 4.0, 1e-9);
	CHECK_INT_EQ(pub.counters.connect_attempts, 4);
	CHECK_INT_EQ(pub.counters.connect_failures, 4);

	/* The user fixes the URL (reload): the next due tick connects and clears the reason. */
	snprintf(pub.config.url, sizeof(pub.config.url), "memq://");
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 110.0), 0);
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 111.0), 1);
	CHECK(lcm_publisher_connected(&pub));
	CHECK(pub.reason[0] == '\0');
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 200.0), 0); /* connected: nothing to do */
	CHECK_INT_EQ(pub.counters.connect_attempts, 5);
	CHECK_INT_EQ(lcm_publisher_publish_heading(&pub, &out, 1), 0);
	lcm_publisher_close(&pub);
}

/* ---- udpm inside a private network namespace (forked child only) ---- */

static int netns_enter(void)
{
	if (unshare(CLONE_NEWNET) == 0)
		return 0;
	/* Unprivileged: a user namespace grants CAP_NET_ADMIN over the new network namespace. */
	if (unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0)
		return 0;
	return -errno;
}

/* ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo -- in the child's netns. */
static int netns_loopback_multicast(void)
{
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return -errno;
	struct ifreq ifr;
	memset(&ifr, 0, sizeof(ifr));
	snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "lo");
	int rc = ioctl(fd, SIOCGIFFLAGS, &ifr);
	if (rc == 0) {
		ifr.ifr_flags = (short)(ifr.ifr_flags | IFF_UP | IFF_MULTICAST);
		rc = ioctl(fd, SIOCSIFFLAGS, &ifr);
	}
	if (rc == 0) {
		struct rtentry rt;
		memset(&rt, 0, sizeof(rt));
		/* Copied in rather than cast: struct sockaddr is less aligned than sockaddr_in on
		 * 32-bit ARM (-Wcast-align). */
		struct sockaddr_in dst = { .sin_family = AF_INET }, mask = { .sin_family = AF_INET };
		dst.sin_addr.s_addr = htonl(0xE0000000u);  /* 224.0.0.0 */
		mask.sin_addr.s_addr = htonl(0xF0000000u); /* /4 */
		memcpy(&rt.rt_dst, &dst, sizeof(dst));
		memcpy(&rt.rt_genmask, &mask, sizeof(mask));
		rt.rt_flags = RTF_UP;
		char dev[] = "lo";
		rt.rt_dev = dev;
		rc = ioctl(fd, SIOCADDRT, &rt);
	}
	int saved = errno;
	close(fd);
	return rc == 0 ? 0 : -saved;
}

static int udpm_child(void)
{
	int rc = netns_enter();
	if (rc < 0) {
		printf("SKIP udpm: cannot create a private network namespace (%s); memq tests still ran\n",
		       strerror(-rc));
		return 77;
	}
	struct lcm_publisher_config cfg;
	lcm_publisher_config_defaults(&cfg); /* the real default: udpm://239.255.76.67:7667?ttl=0 */
	cfg.retry_initial_s = 0.5;
	struct lcm_publisher pub;
	struct error_info err;
	error_info_clear(&err);
	/* Fresh namespace: lo down, no route. This is the Pi with Wi-Fi down. */
	rc = lcm_publisher_init(&pub, &cfg, 0.0, &err);
	CHECK_INT_EQ(rc, -ENETUNREACH);
	CHECK_MSG(strstr(pub.reason, "no multicast route") && strstr(pub.reason, "ip route add 224.0.0.0/4 dev lo") &&
			  strstr(pub.reason, "memq://"),
		  "reason: %s", pub.reason);
	rc = netns_loopback_multicast();
	CHECK_MSG(rc == 0, "loopback multicast setup in netns: %s", strerror(-rc));
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 0.4), 0);   /* not due */
	CHECK_INT_EQ(lcm_publisher_tick(&pub, 0.5), 1);   /* network is back: reconnects */
	CHECK(pub.reason[0] == '\0');
	if (pub.lcm) {
		struct heading_capture cap = { 0 };
		headingd_heading_t_subscription_t *sub =
			headingd_heading_t_subscribe(pub.lcm, "HEADING", on_heading, &cap);
		struct heading_output out = sample_output();
		out.heading_true_deg = NAN;
		/* The first packets can race the receive thread's start-up: publish until one arrives. */
		for (int i = 0; i < 20 && cap.count == 0; i++) {
			lcm_publisher_publish_heading(&pub, &out, 42);
			lcm_handle_timeout(pub.lcm, 100);
		}
		CHECK(cap.count >= 1);
		CHECK(cap.msg.heading_mag == out.heading_mag_deg);
		CHECK(isnan(cap.msg.heading_true));
		CHECK_INT_EQ(cap.msg.utime, 42);
		CHECK_INT_EQ(pub.counters.publish_errors, 0);
		headingd_heading_t_unsubscribe(pub.lcm, sub);
	}
	lcm_publisher_close(&pub);
	printf("udpm in private netns: %d passed, %d failed\n", check_passed, check_failed);
	return check_failed == 0 ? 0 : 1;
}

static void test_udpm_netns(void)
{
	fflush(NULL);
	pid_t pid = fork();
	if (pid == 0) {
		int code = udpm_child();
		fflush(NULL); /* _exit skips stdio: flush the child's report first */
		_exit(code);
	}
	CHECK(pid > 0);
	if (pid < 0)
		return;
	int status = 0;
	CHECK(waitpid(pid, &status, 0) == pid);
	CHECK(WIFEXITED(status));
	int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
	if (code == 77)
		return; /* skip message printed by the child */
	CHECK_MSG(code == 0, "udpm child exit status %d", code);
}

/* Issue 13 item 1: whatever URL it is handed, the publisher never lets LCM open a file. */
static void test_file_url_refused(void)
{
	char dir[] = "/tmp/test_lcm_publisher.XXXXXX", url[128], path[96];
	struct lcm_publisher_config cfg;
	struct lcm_publisher pub;
	struct error_info err;

	CHECK(mkdtemp(dir) != NULL);
	snprintf(path, sizeof(path), "%s/written", dir);
	snprintf(url, sizeof(url), "file://%s?mode=w", path);
	lcm_publisher_config_defaults(&cfg);
	snprintf(cfg.url, sizeof(cfg.url), "%s", url);
	CHECK(lcm_publisher_init(&pub, &cfg, 0.0, &err) < 0);
	CHECK(!lcm_publisher_connected(&pub));
	CHECK_MSG(access(path, F_OK) != 0, "%s was created by the file:// provider", path);
	CHECK_MSG(strstr(err.text, "refused") != NULL, "err: %s", err.text);
	lcm_publisher_close(&pub);
	rmdir(dir);
}

int main(void)
{
	test_udpm_netns(); /* first: fork before this process has LCM threads */
	test_memq_round_trip();
	test_reconnect_backoff();
	test_file_url_refused();
	return check_exit();
}
