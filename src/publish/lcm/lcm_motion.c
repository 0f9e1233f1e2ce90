/* lcm_motion: the robot's odometry from LCM (include/headingd/publish/lcm/lcm_motion.h). */
#include "headingd/publish/lcm/lcm_motion.h"

#include <arpa/inet.h>
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include "headingd/base/clock.h"
#include "headingd/publish/lcm/lcm_url.h"
#include "headingd_motion_t.h"

void lcm_motion_config_defaults(struct lcm_motion_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	snprintf(cfg->url, sizeof(cfg->url), "%s", LCM_PUBLISHER_DEFAULT_URL);
	cfg->retry_initial_s = 1.0;
	cfg->retry_max_s = 30.0;
}

/* Raw subscription, decoded here, so that a message of another type on the channel (its
 * fingerprint differs) or a truncated one is counted, not only printed by LCM. */
static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
	struct lcm_motion *m = user;
	struct motion_input in;
	headingd_motion_t msg;

	(void)channel;
	if (rbuf->data_size > INT32_MAX ||
	    headingd_motion_t_decode(rbuf->data, 0, (int)rbuf->data_size, &msg) < 0) {
		m->counters.bad++;
		return;
	}
	in.t_s = m->now_s;
	in.speed_mps = msg.speed_mps;
	in.yaw_rate_dps = msg.yaw_rate_dps;
	/* the robot's clock, for the differences (utime 0 or less: not set) */
	in.sent_s = msg.utime > 0 ? (double)msg.utime * 1e-6 : NAN;
	headingd_motion_t_decode_cleanup(&msg);
	if (!isfinite(in.speed_mps) || isinf(in.yaw_rate_dps)) {
		m->counters.bad++;
		return;
	}
	m->counters.received++;
	m->last_report_s = m->now_s;
	if (m->report)
		m->report(m->user, &in);
}

/* How long the loopback probe waits for its packet (lcm_url_udpm_loopback_probe): LCM's own
 * self-test would block the event loop for up to 10 s. */
#define LCM_MOTION_PROBE_MS 50

static void motion_disconnect(struct lcm_motion *m)
{
	if (m->lcm)
		lcm_destroy((lcm_t *)m->lcm);
	m->lcm = NULL;
	m->fd = -1;
}

static int motion_connect(struct lcm_motion *m, double now_s)
{
	struct error_info info;
	lcm_t *lcm = NULL;
	int probe = lcm_url_udpm_loopback_probe(m->config.url, LCM_MOTION_PROBE_MS);

	char why[256];

	/* as the publisher: never a URL lcm_url_check refuses (file:// would open a file) */
	if (probe == 0 && lcm_url_check(m->config.url, why, sizeof(why)) == 0)
		lcm = lcm_create(m->config.url);
	if (lcm) {
		int fd = lcm_subscribe(lcm, m->config.channel, on_message, m) ? lcm_get_fileno(lcm) : -1;

		if (fd >= 0) {
			m->lcm = lcm;
			m->fd = fd;
			backoff_succeeded(&m->retry);
			m->reason[0] = '\0';
			return 0;
		}
		lcm_destroy(lcm);
		error_info_set(&info, -EIO, "LCM: cannot subscribe to %s on %s", m->config.channel, m->config.url);
	} else {
		error_info_clear(&info);
		/* not the publisher's memq:// fallback: no robot process can send into that */
		lcm_url_diagnose(m->config.url,
				       "point [motion] url at a group that works here (headings go on without "
				       "odometry meanwhile)",
				       &info);
	}
	m->counters.connect_failures++;
	backoff_failed(&m->retry, now_s);
	snprintf(m->reason, sizeof(m->reason), "%s (retrying in %.0f s)", info.text, m->retry.next_try_s - now_s);
	return info.code < 0 ? info.code : -EIO;
}

int lcm_motion_init(struct lcm_motion *m, const struct lcm_motion_config *cfg, lcm_motion_report_fn report,
		    void *user, double now_s, struct error_info *err)
{
	memset(m, 0, sizeof(*m));
	m->fd = -1;
	if (cfg)
		m->config = *cfg;
	else
		lcm_motion_config_defaults(&m->config);
	if (m->config.channel[0] == '\0')
		return error_info_set(err, -EINVAL, "lcm_motion: no channel given");
	if (m->config.url[0] == '\0')
		snprintf(m->config.url, sizeof(m->config.url), "%s", LCM_PUBLISHER_DEFAULT_URL);
	if (!(m->config.retry_initial_s > 0.0))
		m->config.retry_initial_s = 1.0;
	if (!(m->config.retry_max_s >= m->config.retry_initial_s))
		m->config.retry_max_s = m->config.retry_initial_s;
	backoff_init(&m->retry, m->config.retry_initial_s, m->config.retry_max_s);
	m->report = report;
	m->user = user;
	if (motion_connect(m, now_s) < 0)
		error_info_set(err, -EAGAIN, "%s", m->reason);
	return 0;
}

void lcm_motion_close(struct lcm_motion *m)
{
	motion_disconnect(m);
}

int lcm_motion_tick(struct lcm_motion *m, double now_s)
{
	if (m->lcm || !backoff_due(&m->retry, now_s))
		return 0;
	return motion_connect(m, now_s) == 0 ? 1 : 0;
}

int lcm_motion_fd(const struct lcm_motion *m)
{
	return m->lcm ? m->fd : -1;
}

bool lcm_motion_connected(const struct lcm_motion *m)
{
	return m->lcm != NULL;
}

int lcm_motion_handle(struct lcm_motion *m, double now_s)
{
	if (!m->lcm)
		return 0;
	m->now_s = now_s;
	/* timeout 0: what is queued now, never a wait. lcm_handle_timeout select()s, which
	 * cannot take a descriptor past FD_SETSIZE; the loop saw this one readable, so
	 * lcm_handle does not wait either. */
	if ((m->fd < FD_SETSIZE ? lcm_handle_timeout((lcm_t *)m->lcm, 0) : lcm_handle((lcm_t *)m->lcm)) < 0) {
		struct error_info info;

		motion_disconnect(m);
		m->counters.connect_failures++;
		backoff_failed(&m->retry, now_s);
		error_info_set(&info, -EIO, "LCM: receiving on %s failed", m->config.url);
		snprintf(m->reason, sizeof(m->reason), "%s (retrying in %.0f s)", info.text, m->retry.next_try_s - now_s);
		return -1;
	}
	return 0;
}
