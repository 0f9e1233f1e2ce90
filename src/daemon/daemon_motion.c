/* daemon_motion: odometry from LCM into the heading engine (include/headingd/daemon/daemon_motion.h). */
#include "headingd/daemon/daemon_motion.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/epoll.h>

#include "headingd/base/clock.h"
#include "headingd/base/log.h"

static void on_report(void *user, const struct motion_input *report)
{
	struct daemon_motion *m = user;

	heading_engine_set_motion(m->engine, report);
}

static void on_readable(void *ctx, int fd, uint32_t events)
{
	struct daemon_motion *m = ctx;

	(void)events;
	if (lcm_motion_handle(&m->lcm, clock_monotonic_s()) < 0) {
		/* the failed instance is destroyed, its fd closed with it: the loop's slot goes
		 * too (the kernel already dropped the closed fd from epoll) */
		event_loop_remove(m->loop, fd);
		log_warning("odometry: %s", m->lcm.reason);
		daemon_note_error(&m->note, m->lcm.reason);
	}
}

static void watch(struct daemon_motion *m)
{
	int fd = lcm_motion_fd(&m->lcm);

	if (fd >= 0 && event_loop_add(m->loop, fd, EPOLLIN, on_readable, m) < 0)
		log_warning("odometry: cannot watch the LCM descriptor; reports are not taken");
}

void daemon_motion_init(struct daemon_motion *m, struct event_loop *loop, struct heading_engine *engine,
			struct daemon_note note)
{
	memset(m, 0, sizeof(*m));
	m->loop = loop;
	m->engine = engine;
	m->note = note;
}

void daemon_motion_open(struct daemon_motion *m, const struct config_motion *cfg, const char *lcm_url, double now_s)
{
	struct lcm_motion_config mc;
	struct error_info err;

	m->open = false;
	if (cfg->channel[0] == '\0')
		return;
	lcm_motion_config_defaults(&mc);
	snprintf(mc.channel, sizeof(mc.channel), "%s", cfg->channel);
	snprintf(mc.url, sizeof(mc.url), "%s", cfg->url[0] ? cfg->url : lcm_url);
	error_info_clear(&err);
	if (lcm_motion_init(&m->lcm, &mc, on_report, m, now_s, &err) < 0) {
		log_warning("odometry: %s", err.text);
		return;
	}
	m->open = true;
	if (err.code < 0) {
		log_warning("odometry: %s", err.text);
		daemon_note_error(&m->note, err.text);
	} else {
		log_info("odometry: taking headingd.motion_t from %s on %s", mc.channel, mc.url);
	}
	watch(m);
}

void daemon_motion_close(struct daemon_motion *m)
{
	int fd;

	if (!m->open)
		return;
	fd = lcm_motion_fd(&m->lcm);
	if (fd >= 0)
		event_loop_remove(m->loop, fd);
	lcm_motion_close(&m->lcm);
	m->open = false;
}

void daemon_motion_tick(struct daemon_motion *m, double now_s)
{
	if (m->open && lcm_motion_tick(&m->lcm, now_s) == 1) {
		log_info("odometry: LCM connected on %s", m->lcm.config.url);
		watch(m);
	}
}

json_t *daemon_motion_status(const struct daemon_motion *m, unsigned long corrected, double now_s)
{
	char state[sizeof(m->lcm.reason) + 16];

	if (!m->open)
		return json_pack("{s:n,s:s}", "channel", "state", "off");
	if (lcm_motion_connected(&m->lcm))
		snprintf(state, sizeof(state), "ok");
	else
		snprintf(state, sizeof(state), "retrying: %s", m->lcm.reason);
	return json_pack("{s:s,s:s,s:s,s:I,s:I,s:o,s:I}", "channel", m->lcm.config.channel, "url",
			 m->lcm.config.url, "state", state, "reports", (json_int_t)m->lcm.counters.received,
			 "bad", (json_int_t)m->lcm.counters.bad, "age_s",
			 m->lcm.last_report_s > 0.0 ? json_real(now_s - m->lcm.last_report_s) : json_null(),
			 "corrected", (json_int_t)corrected);
}
