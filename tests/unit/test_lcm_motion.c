/* test_lcm_motion: the odometry receiver over memq:// (LCM's in-process provider, so nothing
 * leaves this process): reports arrive with the caller's arrival time and the message's
 * values exactly; another type on the channel, a truncated message and a non-finite speed
 * are counted as bad and not handed on; a URL without a route is a disconnected receiver
 * that says why and retries on the caller's clock. */
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/publish/lcm/lcm_motion.h"
#include "headingd_heading_t.h"
#include "headingd_motion_t.h"

struct capture {
	int count;
	struct motion_input last;
};

static void on_report(void *user, const struct motion_input *report)
{
	struct capture *c = user;

	c->count++;
	c->last = *report;
}

/* What is queued on the receiver's descriptor, without waiting long. */
static void pump(struct lcm_motion *m, double now_s)
{
	struct pollfd p = { .fd = lcm_motion_fd(m), .events = POLLIN };

	while (poll(&p, 1, 50) == 1)
		CHECK_INT_EQ(lcm_motion_handle(m, now_s), 0);
}

static void test_memq(void)
{
	struct lcm_motion_config cfg;
	struct lcm_motion m;
	struct error_info err;
	struct capture cap = { 0 };
	headingd_motion_t msg = { .utime = 1, .speed_mps = 1.25, .yaw_rate_dps = -7.5 };
	headingd_heading_t other;
	static const unsigned char junk[3] = { 1, 2, 3 };

	lcm_motion_config_defaults(&cfg);
	snprintf(cfg.url, sizeof(cfg.url), "memq://");
	snprintf(cfg.channel, sizeof(cfg.channel), "MOTION");
	error_info_clear(&err);
	CHECK_INT_EQ(lcm_motion_init(&m, &cfg, on_report, &cap, 10.0, &err), 0);
	CHECK(err.code == 0);
	CHECK(lcm_motion_connected(&m) && lcm_motion_fd(&m) >= 0 && m.reason[0] == '\0');
	if (!m.lcm)
		return;

	CHECK_INT_EQ(headingd_motion_t_publish(m.lcm, "MOTION", &msg), 0);
	pump(&m, 12.5);
	CHECK_INT_EQ(cap.count, 1);
	CHECK_NEAR(cap.last.t_s, 12.5, 0);
	CHECK(cap.last.speed_mps == 1.25 && cap.last.yaw_rate_dps == -7.5);
	CHECK_NEAR(m.last_report_s, 12.5, 0);

	/* unknown yaw rate passes as NaN; another channel is not ours */
	msg.yaw_rate_dps = NAN;
	CHECK_INT_EQ(headingd_motion_t_publish(m.lcm, "MOTION", &msg), 0);
	CHECK_INT_EQ(headingd_motion_t_publish(m.lcm, "OTHER", &msg), 0);
	pump(&m, 13.0);
	CHECK_INT_EQ(cap.count, 2);
	CHECK(isnan(cap.last.yaw_rate_dps));

	/* bad: a heading_t on the channel, 3 bytes, a NaN speed */
	memset(&other, 0, sizeof(other));
	CHECK_INT_EQ(headingd_heading_t_publish(m.lcm, "MOTION", &other), 0);
	CHECK_INT_EQ(lcm_publish(m.lcm, "MOTION", junk, sizeof(junk)), 0);
	msg.speed_mps = NAN;
	CHECK_INT_EQ(headingd_motion_t_publish(m.lcm, "MOTION", &msg), 0);
	pump(&m, 14.0);
	CHECK_INT_EQ(cap.count, 2);
	CHECK_INT_EQ(m.counters.bad, 3);
	CHECK_INT_EQ(m.counters.received, 2);
	lcm_motion_close(&m);
	CHECK(!lcm_motion_connected(&m) && lcm_motion_fd(&m) == -1);
}

static void test_no_route(void)
{
	struct lcm_motion_config cfg;
	struct lcm_motion m;
	struct error_info err;

	lcm_motion_config_defaults(&cfg);
	/* not a multicast group: lcm_create fails, the diagnosis says so */
	snprintf(cfg.url, sizeof(cfg.url), "udpm://10.1.2.3:7667?ttl=0");
	snprintf(cfg.channel, sizeof(cfg.channel), "MOTION");
	error_info_clear(&err);
	CHECK_INT_EQ(lcm_motion_init(&m, &cfg, on_report, NULL, 100.0, &err), 0);
	CHECK(err.code == -EAGAIN);
	CHECK(!lcm_motion_connected(&m) && lcm_motion_fd(&m) == -1);
	CHECK_MSG(strstr(m.reason, "not a multicast address") && strstr(m.reason, "retrying in 1 s"), "reason: %s",
		  m.reason);
	CHECK_INT_EQ(m.counters.connect_failures, 1);
	CHECK_INT_EQ(lcm_motion_tick(&m, 100.5), 0);   /* not due yet */
	CHECK_INT_EQ(m.counters.connect_failures, 1);
	CHECK_INT_EQ(lcm_motion_tick(&m, 101.0), 0);   /* due: tried again, failed again */
	CHECK_INT_EQ(m.counters.connect_failures, 2);
	CHECK_MSG(strstr(m.reason, "retrying in 2 s") != NULL, "reason: %s", m.reason);
	CHECK_INT_EQ(lcm_motion_handle(&m, 101.0), 0); /* nothing to handle while disconnected */
	lcm_motion_close(&m);

	/* no channel: a programming error, refused */
	cfg.channel[0] = '\0';
	CHECK_INT_EQ(lcm_motion_init(&m, &cfg, on_report, NULL, 0.0, &err), -EINVAL);
}

int main(void)
{
	test_memq();
	test_no_route();
	return check_exit();
}
