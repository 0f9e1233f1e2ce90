/* lcm_publisher: LCM output of headings and raw samples, with reconnect on the caller's clock.
 * See include/headingd/publish/lcm/lcm_publisher.h for the field mapping and the failure policy. */
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/publish/lcm/lcm_url.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <lcm/lcm.h>

#include "headingd_heading_t.h"
#include "headingd_raw_sample_t.h"

/* The engine's reject bits go onto the wire unchanged, so they must equal the .lcm constants. */
_Static_assert(HEADING_REJECT_FIELD == HEADINGD_HEADING_T_REJECT_FIELD, "reject bit field");
_Static_assert(HEADING_REJECT_DIP == HEADINGD_HEADING_T_REJECT_DIP, "reject bit dip");
_Static_assert(HEADING_REJECT_GRAVITY == HEADINGD_HEADING_T_REJECT_GRAVITY, "reject bit gravity");
_Static_assert(HEADING_REJECT_RATE == HEADINGD_HEADING_T_REJECT_RATE, "reject bit rate");
_Static_assert(HEADING_REJECT_DISRUPTOR == HEADINGD_HEADING_T_REJECT_DISRUPTOR, "reject bit disruptor");
_Static_assert(HEADING_REJECT_SATURATED == HEADINGD_HEADING_T_REJECT_SATURATED, "reject bit saturated");
_Static_assert(HEADING_REJECT_HOLDOFF == HEADINGD_HEADING_T_REJECT_HOLDOFF, "reject bit holdoff");
_Static_assert(HEADING_REJECT_SENSOR == HEADINGD_HEADING_T_REJECT_SENSOR, "reject bit sensor");
_Static_assert(HEADING_REJECT_UNCALIBRATED == HEADINGD_HEADING_T_REJECT_UNCALIBRATED,
	       "reject bit uncalibrated");
_Static_assert(HEADING_REJECT_TILT == HEADINGD_HEADING_T_REJECT_TILT, "reject bit tilt");
_Static_assert(HEADING_REJECT_CALIBRATION == HEADINGD_HEADING_T_REJECT_CALIBRATION, "reject bit calibration");
_Static_assert(HEADING_REJECT_YAW == HEADINGD_HEADING_T_REJECT_YAW, "reject bit yaw");
_Static_assert(HEADING_REJECT_COUNT == 12, "a new reject bit needs a REJECT_* constant in heading_t.lcm");

void lcm_publisher_config_defaults(struct lcm_publisher_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	snprintf(cfg->url, sizeof(cfg->url), "%s", LCM_PUBLISHER_DEFAULT_URL);
	snprintf(cfg->channel, sizeof(cfg->channel), "%s", LCM_PUBLISHER_DEFAULT_CHANNEL);
	snprintf(cfg->raw_channel, sizeof(cfg->raw_channel), "%s", LCM_PUBLISHER_DEFAULT_RAW_CHANNEL);
	cfg->publish_raw = true;
	cfg->retry_initial_s = 1.0;
	cfg->retry_max_s = 30.0;
}

static const char *publisher_url(const struct lcm_publisher *pub)
{
	return pub->config.url[0] ? pub->config.url : LCM_PUBLISHER_DEFAULT_URL;
}

static int publisher_connect(struct lcm_publisher *pub, double now_s)
{
	char why[256];

	pub->counters.connect_attempts++;
	/* The daemon checks its URLs at load; checking here too means no caller of this module
	 * can make LCM open a file (file://), whatever it is handed. */
	lcm_t *lcm = lcm_url_check(publisher_url(pub), why, sizeof(why)) == 0 ? lcm_create(publisher_url(pub)) : NULL;
	if (lcm) {
		pub->lcm = lcm;
		pub->retry_delay_s = pub->config.retry_initial_s;
		pub->reason[0] = '\0';
		pub->last_error = 0;
		return 0;
	}
	struct error_info info;
	error_info_clear(&info);
	int code = lcm_url_diagnose(publisher_url(pub), NULL, &info);
	pub->counters.connect_failures++;
	pub->last_error = code;
	double delay = pub->retry_delay_s > 0.0 ? pub->retry_delay_s : pub->config.retry_initial_s;
	pub->next_attempt_s = now_s + delay;
	snprintf(pub->reason, sizeof(pub->reason), "%s (retrying in %.0f s)", info.text, delay);
	pub->retry_delay_s = fmin(delay * 2.0, pub->config.retry_max_s);
	return code;
}

int lcm_publisher_init(struct lcm_publisher *pub, const struct lcm_publisher_config *cfg,
		       double now_s, struct error_info *err)
{
	memset(pub, 0, sizeof(*pub));
	if (cfg)
		pub->config = *cfg;
	else
		lcm_publisher_config_defaults(&pub->config);
	if (!(pub->config.retry_initial_s > 0.0))
		pub->config.retry_initial_s = 1.0;
	if (!(pub->config.retry_max_s >= pub->config.retry_initial_s))
		pub->config.retry_max_s = pub->config.retry_initial_s;
	if (pub->config.channel[0] == '\0')
		snprintf(pub->config.channel, sizeof(pub->config.channel), "%s",
			 LCM_PUBLISHER_DEFAULT_CHANNEL);
	pub->retry_delay_s = pub->config.retry_initial_s;
	int rc = publisher_connect(pub, now_s);
	if (rc < 0)
		error_info_set(err, rc, "%s", pub->reason);
	return rc;
}

void lcm_publisher_close(struct lcm_publisher *pub)
{
	if (pub->lcm)
		lcm_destroy((lcm_t *)pub->lcm);
	pub->lcm = NULL;
}

int lcm_publisher_tick(struct lcm_publisher *pub, double now_s)
{
	if (pub->lcm || now_s < pub->next_attempt_s)
		return 0;
	int rc = publisher_connect(pub, now_s);
	return rc < 0 ? rc : 1;
}

double lcm_publisher_next_due_s(const struct lcm_publisher *pub, double now_s)
{
	if (pub->lcm)
		return -1.0;
	return pub->next_attempt_s > now_s ? pub->next_attempt_s - now_s : 0.0;
}

bool lcm_publisher_connected(const struct lcm_publisher *pub)
{
	return pub->lcm != NULL;
}

void lcm_publisher_heading_fill(struct _headingd_heading_t *msg, const struct heading_output *out,
				int64_t utime_us)
{
	memset(msg, 0, sizeof(*msg));
	msg->utime = utime_us;
	msg->heading_mag = out->heading_mag_deg;
	msg->heading_true = out->heading_true_deg;
	msg->heading_grid = out->heading_grid_deg;
	msg->declination = out->declination_deg;
	msg->convergence = out->convergence_deg;
	msg->pitch = out->pitch_deg;
	msg->roll = out->roll_deg;
	msg->field = out->field_ut;
	msg->dip = out->dip_deg;
	msg->valid = out->valid ? 1 : 0;
	msg->reject = (int32_t)out->reject;
	/* A non-finite age means "never had a good heading": -1 says so without overflowing. */
	msg->age_us = isfinite(out->age_s) && out->age_s >= 0.0 ? (int64_t)llround(out->age_s * 1e6) : -1;
}

void lcm_publisher_raw_fill(struct _headingd_raw_sample_t *msg, const struct sample *s,
			    int64_t utime_us)
{
	memset(msg, 0, sizeof(*msg));
	msg->utime = utime_us;
	for (int i = 0; i < 3; i++) {
		msg->accel_mps2[i] = s->has_accel ? s->accel_mps2[i] : (double)NAN;
		msg->mag_ut[i] = s->has_mag ? s->mag_ut[i] : (double)NAN;
		msg->accel_raw[i] = s->accel_raw[i];
		msg->mag_raw[i] = s->mag_raw[i];
	}
	msg->temperature_c = s->has_temperature ? s->temperature_c : (double)NAN;
	msg->saturated = (int32_t)s->saturated;
}

/* Both messages are fixed-size, about 100 bytes: encoded on the stack and handed to
 * lcm_publish, where the generated *_publish allocates and frees a buffer per message. */
#define MESSAGE_BYTES_MAX 256

/* lcm_publish of what encode returned (its size, or < 0 when it failed). */
static int publish_encoded(void *lcm, const char *channel, const uint8_t *buf, int encoded)
{
	return encoded < 0 ? encoded : lcm_publish((lcm_t *)lcm, channel, buf, (unsigned)encoded);
}

static int publish_result(struct lcm_publisher *pub, int rc, unsigned long *ok_counter)
{
	if (rc == 0) {
		(*ok_counter)++;
		return 0;
	}
	pub->counters.publish_errors++;
	pub->last_error = -EIO;
	return -EIO;
}

int lcm_publisher_publish_heading(struct lcm_publisher *pub, const struct heading_output *out,
				  int64_t utime_us)
{
	if (!pub->lcm) {
		pub->counters.dropped_unconnected++;
		return -ENOTCONN;
	}
	headingd_heading_t msg;
	uint8_t buf[MESSAGE_BYTES_MAX];
	lcm_publisher_heading_fill(&msg, out, utime_us);
	int size = headingd_heading_t_encoded_size(&msg);
	int rc = size <= (int)sizeof(buf)
			 ? publish_encoded(pub->lcm, pub->config.channel, buf,
					   headingd_heading_t_encode(buf, 0, size, &msg))
			 : headingd_heading_t_publish((lcm_t *)pub->lcm, pub->config.channel, &msg);
	return publish_result(pub, rc, &pub->counters.published);
}

int lcm_publisher_publish_raw(struct lcm_publisher *pub, const struct sample *s, int64_t utime_us)
{
	if (!pub->config.publish_raw || pub->config.raw_channel[0] == '\0')
		return 0;
	if (!pub->lcm) {
		pub->counters.dropped_unconnected++;
		return -ENOTCONN;
	}
	headingd_raw_sample_t msg;
	uint8_t buf[MESSAGE_BYTES_MAX];
	lcm_publisher_raw_fill(&msg, s, utime_us);
	int size = headingd_raw_sample_t_encoded_size(&msg);
	int rc = size <= (int)sizeof(buf)
			 ? publish_encoded(pub->lcm, pub->config.raw_channel, buf,
					   headingd_raw_sample_t_encode(buf, 0, size, &msg))
			 : headingd_raw_sample_t_publish((lcm_t *)pub->lcm, pub->config.raw_channel, &msg);
	return publish_result(pub, rc, &pub->counters.raw_published);
}
