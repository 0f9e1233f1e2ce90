/* lcm_motion: receives the robot's odometry (headingd.motion_t) from LCM for the heading
 * engine (motion.h).
 *
 * The imperative shell around its own lcm_t: lcm_create + lcm_subscribe, the instance's file
 * descriptor for the caller's event loop, lcm_handle_timeout(0) when it is readable. Like
 * lcm_publisher it never blocks and never makes a network problem fatal: lcm_create fails
 * without a multicast route, and lcm_motion_tick() retries with backoff on the caller's
 * clock, `reason` saying why (lcm_url_diagnose). Its own instance, so that receiving
 * follows its own [motion] url and a reconnect of either side leaves the other alone.
 *
 * A report is handed to the callback with the caller's monotonic arrival time (the
 * message's utime comes from another clock); a message that does not decode as
 * headingd.motion_t (another type on the channel, a truncated one), or whose speed is not
 * finite, is counted in `bad` and dropped. */
#ifndef HEADINGD_LCM_MOTION_H
#define HEADINGD_LCM_MOTION_H

#include <stdbool.h>

#include "headingd/base/backoff.h"
#include "headingd/base/error_info.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/engine/motion_input.h"

struct lcm_motion_config {
	char url[LCM_PUBLISHER_URL_MAX];
	char channel[LCM_PUBLISHER_CHANNEL_MAX];
	double retry_initial_s;
	double retry_max_s;
};

typedef void (*lcm_motion_report_fn)(void *user, const struct motion_input *report);

struct lcm_motion_counters {
	unsigned long received;       /* reports handed on */
	unsigned long bad;            /* did not decode, or not finite */
	unsigned long connect_failures;
};

struct lcm_motion {
	struct lcm_motion_config config;
	void *lcm;                    /* lcm_t *, NULL while disconnected */
	int fd;                       /* the instance's descriptor, -1 while disconnected */
	struct backoff retry;
	lcm_motion_report_fn report;
	void *user;
	double now_s;                 /* arrival time for the reports being handled */
	double last_report_s;         /* caller's clock; 0 = none yet */
	struct lcm_motion_counters counters;
	char reason[ERROR_INFO_TEXT_MAX + 32]; /* why disconnected and what to do; "" when connected */
};

/* Retry 1 s doubling to 30 s. */
void lcm_motion_config_defaults(struct lcm_motion_config *cfg);

/* Connects at once; on failure stays disconnected (0 is still returned to mean "set up"),
 * with reason set and a retry due. -EINVAL for an empty channel. */
int lcm_motion_init(struct lcm_motion *m, const struct lcm_motion_config *cfg, lcm_motion_report_fn report,
		    void *user, double now_s, struct error_info *err);
void lcm_motion_close(struct lcm_motion *m);

/* Reconnect when due. Returns 1 when it connected just now (the fd is new), 0 otherwise. */
int lcm_motion_tick(struct lcm_motion *m, double now_s);

/* The descriptor to watch for EPOLLIN, -1 while disconnected. */
int lcm_motion_fd(const struct lcm_motion *m);

/* The descriptor is readable: handle what is queued, without blocking. A failure of the
 * instance disconnects it (its fd is closed: the caller then drops it from its loop) and
 * schedules a retry; returns -1 then, 0 otherwise. */
int lcm_motion_handle(struct lcm_motion *m, double now_s);

bool lcm_motion_connected(const struct lcm_motion *m);

#endif
