/* daemon_motion: odometry from LCM into the heading engine (include/headingd/daemon/daemon_motion.h). */
#include "headingd/daemon/daemon_motion.h"

#include <math.h>
#include <stdio.h>
#include <sys/epoll.h>

#include "headingd/base/clock.h"
#include "headingd/daemon/daemon_state.h"
#include "headingd/base/log.h"

static void on_report(void *user, const struct motion_input *report)
{
	struct daemon_state *d = user;

	heading_engine_set_motion(&d->engine, report);
}

static void on_readable(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;

	(void)events;
	if (lcm_motion_handle(&d->motion, clock_monotonic_s()) < 0) {
		/* the failed instance is destroyed, its fd closed with it: the loop's slot goes
		 * too (the kernel already dropped the closed fd from epoll) */
		event_loop_remove(&d->loop, fd);
		log_warning("odometry: %s", d->motion.reason);
		daemon_state_note_error(d, d->motion.reason);
	}
}

static void watch(struct daemon_state *d)
{
	int fd = lcm_motion_fd(&d->motion);

	if (fd >= 0 && event_loop_add(&d->loop, fd, EPOLLIN, on_readable, d) < 0)
		log_warning("odometry: cannot watch the LCM descriptor; reports are not taken");
}

void daemon_motion_open(struct daemon_state *d)
{
	struct lcm_motion_config mc;
	struct error_info err;

	d->motion_open = false;
	if (d->cfg.motion.channel[0] == '\0')
		return;
	lcm_motion_config_defaults(&mc);
	snprintf(mc.channel, sizeof(mc.channel), "%s", d->cfg.motion.channel);
	snprintf(mc.url, sizeof(mc.url), "%s", d->cfg.motion.url[0] ? d->cfg.motion.url : d->cfg.lcm.url);
	error_info_clear(&err);
	if (lcm_motion_init(&d->motion, &mc, on_report, d, clock_monotonic_s(), &err) < 0) {
		log_warning("odometry: %s", err.text);
		return;
	}
	d->motion_open = true;
	if (err.code < 0) {
		log_warning("odometry: %s", err.text);
		daemon_state_note_error(d, err.text);
	} else {
		log_info("odometry: taking headingd.motion_t from %s on %s", mc.channel, mc.url);
	}
	watch(d);
}

void daemon_motion_close(struct daemon_state *d)
{
	int fd;

	if (!d->motion_open)
		return;
	fd = lcm_motion_fd(&d->motion);
	if (fd >= 0)
		event_loop_remove(&d->loop, fd);
	lcm_motion_close(&d->motion);
	d->motion_open = false;
}

void daemon_motion_tick(struct daemon_state *d, double now_s)
{
	if (d->motion_open && lcm_motion_tick(&d->motion, now_s) == 1) {
		log_info("odometry: LCM connected on %s", d->motion.config.url);
		watch(d);
	}
}

json_t *daemon_motion_status(struct daemon_state *d)
{
	char state[sizeof(d->motion.reason) + 16];
	double now = clock_monotonic_s();

	if (!d->motion_open)
		return json_pack("{s:n,s:s}", "channel", "state", "off");
	if (lcm_motion_connected(&d->motion))
		snprintf(state, sizeof(state), "ok");
	else
		snprintf(state, sizeof(state), "retrying: %s", d->motion.reason);
	return json_pack("{s:s,s:s,s:s,s:I,s:I,s:o,s:I}", "channel", d->motion.config.channel, "url",
			 d->motion.config.url, "state", state, "reports", (json_int_t)d->motion.counters.received,
			 "bad", (json_int_t)d->motion.counters.bad, "age_s",
			 d->motion.last_report_s > 0.0 ? json_real(now - d->motion.last_report_s) : json_null(),
			 "corrected", (json_int_t)d->engine.counters.motion_corrected);
}
