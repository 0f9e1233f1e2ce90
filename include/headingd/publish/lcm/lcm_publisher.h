/* lcm_publisher: publishes headingd.heading_t and headingd.raw_sample_t on LCM.
 *
 * The imperative shell around lcm_create/lcm_publish. It never blocks the loop on a network
 * problem and never makes one fatal:
 *  - lcm_create fails (returns NULL) when the udpm provider's self-test cannot loop a packet
 *    back, typically because there is no multicast route (a Pi whose Wi-Fi is down). The
 *    publisher then stays disconnected, records why in `reason` (for the log and the status
 *    reply), and lcm_publisher_tick() retries with exponential backoff on the caller's clock.
 *  - publish errors are counted, never returned as fatal.
 *
 * Field mapping (struct heading_output -> headingd_heading_t):
 *   utime        = the caller's wall-clock time of the sample, microseconds since the Unix
 *                  epoch (heading_output.t_s is monotonic, so the caller supplies utime_us)
 *   heading_true, heading_grid, declination, convergence = NaN when no [location] is
 *                  configured (IEEE NaN on the wire; subscribers test with isnan())
 *   reject       = heading_output.reject unchanged: enum heading_reject bits are identical to
 *                  heading_t.REJECT_* by design (checked at compile time in lcm_publisher.c)
 *   age_us       = round(age_s * 1e6)
 * struct sample -> headingd_raw_sample_t: temperature_c = NaN when the part has none. */
#ifndef HEADINGD_LCM_PUBLISHER_H
#define HEADINGD_LCM_PUBLISHER_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/engine/heading.h"
#include "headingd/base/sample.h"
#include "headingd/publish/lcm/lcm_url.h"

#define LCM_PUBLISHER_DEFAULT_URL LCM_URL_DEFAULT
#define LCM_PUBLISHER_DEFAULT_CHANNEL "HEADING"
#define LCM_PUBLISHER_DEFAULT_RAW_CHANNEL "HEADING_RAW"

#define LCM_PUBLISHER_URL_MAX 256
#define LCM_PUBLISHER_CHANNEL_MAX 64

struct lcm_publisher_config {
	char url[LCM_PUBLISHER_URL_MAX];
	char channel[LCM_PUBLISHER_CHANNEL_MAX];
	char raw_channel[LCM_PUBLISHER_CHANNEL_MAX];  /* "" = do not publish raw samples */
	bool publish_raw;
	double retry_initial_s;   /* first retry delay after a failed lcm_create */
	double retry_max_s;       /* backoff cap */
};

struct lcm_publisher_counters {
	unsigned long published;          /* heading messages sent */
	unsigned long raw_published;      /* raw sample messages sent */
	unsigned long publish_errors;     /* lcm_publish returned an error */
	unsigned long dropped_unconnected;/* messages skipped while there was no LCM instance */
	unsigned long connect_attempts;
	unsigned long connect_failures;
};

struct lcm_publisher {
	struct lcm_publisher_config config;
	void *lcm;                 /* lcm_t *, NULL while disconnected */
	double retry_delay_s;      /* current backoff step */
	double next_attempt_s;     /* caller's clock: when tick() tries again */
	struct lcm_publisher_counters counters;
	int last_error;            /* negative errno of the last connect or publish failure, 0 none */
	char reason[ERROR_INFO_TEXT_MAX + 32]; /* why disconnected and what to do; "" when connected */
};

/* URL udpm default (ttl=0), channels HEADING / HEADING_RAW, raw publishing on,
 * retry 1 s doubling to 30 s. */
void lcm_publisher_config_defaults(struct lcm_publisher_config *cfg);

/* Store the config and try lcm_create once at now_s (any monotonic clock, seconds).
 * Returns 0 when connected, else a negative errno with err (and pub->reason) saying why and
 * what to do; the publisher is usable either way and tick() keeps retrying. */
int lcm_publisher_init(struct lcm_publisher *pub, const struct lcm_publisher_config *cfg,
		       double now_s, struct error_info *err);

/* Destroy the LCM instance. Safe to call twice and on a zeroed struct. */
void lcm_publisher_close(struct lcm_publisher *pub);

/* Call from the loop (e.g. once per sample or on a timer). When disconnected and now_s has
 * reached the next attempt, tries lcm_create. Returns 1 when it just connected, 0 when nothing
 * changed (connected, or not yet due), or a negative errno when an attempt failed (reason
 * updated, next attempt scheduled). Never blocks beyond lcm_create's own self-test. */
int lcm_publisher_tick(struct lcm_publisher *pub, double now_s);

/* Seconds from now_s until tick() wants to run, or -1 when connected (nothing pending):
 * lets the loop size its epoll timeout. */
double lcm_publisher_next_due_s(const struct lcm_publisher *pub, double now_s);

bool lcm_publisher_connected(const struct lcm_publisher *pub);

/* Publish one heading. utime_us: wall-clock time of the sample in microseconds since the
 * Unix epoch. Returns 0 or a negative errno (-ENOTCONN while disconnected, -EIO when
 * lcm_publish failed); errors are counted and never need handling beyond logging. */
int lcm_publisher_publish_heading(struct lcm_publisher *pub, const struct heading_output *out,
				  int64_t utime_us);

/* Publish one raw sample on raw_channel (no-op returning 0 when raw publishing is off). */
int lcm_publisher_publish_raw(struct lcm_publisher *pub, const struct sample *s, int64_t utime_us);

/* Pure conversions used by the publisher (and tests): fill the generated LCM structs. The
 * argument types are the lcm-gen structs headingd_heading_t / headingd_raw_sample_t. */
struct _headingd_heading_t;
struct _headingd_raw_sample_t;
void lcm_publisher_heading_fill(struct _headingd_heading_t *msg, const struct heading_output *out,
				int64_t utime_us);
void lcm_publisher_raw_fill(struct _headingd_raw_sample_t *msg, const struct sample *s,
			    int64_t utime_us);

#endif
