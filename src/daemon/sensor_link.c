/* sensor_link: open, poll, verify and recover the sensor (see sensor_link.h). */
#include "headingd/daemon/sensor_link.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#include "headingd/sensor/bus_linux.h"
#include "headingd/base/log.h"

/* Retry quickly at first (a loose wire that comes back), then settle at 2 s so a missing
 * board costs nothing; recovery after the device answers again is within one period. */
#define SENSOR_RETRY_INITIAL_S 0.1
/* 1.5 s: recovery within 2 s of the device answering again, with a margin for the poll. */
#define SENSOR_RETRY_MAX_S 1.5
/* A part that stops converting (a brown-out leaves it powered down with data-ready clear)
 * shows only as "no new data": read back its registers after this long without a sample
 * rather than waiting for the next verify_interval_s, so it is re-initialised in ~0.5 s. */
#define SENSOR_NO_DATA_VERIFY_S 0.5

static enum lsm303_part_id part_from_config(enum config_sensor_part part)
{
	switch (part) {
	case CONFIG_SENSOR_PART_LSM303DLHC:
		return LSM303_PART_DLHC;
	case CONFIG_SENSOR_PART_LSM303AGR:
		return LSM303_PART_AGR;
	default:
		return LSM303_PART_AUTO;
	}
}

static void settings_from_config(const struct config_sensor *cfg, struct lsm303_settings *s)
{
	lsm303_settings_defaults(s);
	s->part = part_from_config(cfg->part);
	s->accel_odr_hz = cfg->accel_odr_hz;
	s->accel_range_g = cfg->accel_range_g;
	/* mag_odr_hz 0 = auto: the slowest rate at or above the poll rate (the driver rounds up). */
	s->mag_odr_hz = cfg->mag_odr_hz > 0.0 ? cfg->mag_odr_hz : cfg->rate_hz;
	s->mag_range_gauss = cfg->mag_range_gauss;
	s->mag_offset_cancellation = cfg->mag_offset_cancellation;
}

int sensor_link_init(struct sensor_link *link, const struct config_sensor *cfg, const struct sim_params *sim)
{
	memset(link, 0, sizeof(*link));
	link->config = *cfg;
	if (sim)
		link->sim_params = *sim;
	link->state = SENSOR_LINK_STARTING;
	backoff_init(&link->retry, SENSOR_RETRY_INITIAL_S, SENSOR_RETRY_MAX_S);
	{
		struct stuck_detector_config stuck;

		stuck_detector_config_defaults(&stuck);
		stuck.max_identical[STUCK_SENSOR_MAG] = (unsigned)cfg->stuck_readings;
		/* Kept across reopens: a part still frozen after re-init is caught at once. */
		stuck_detector_init(&link->stuck, &stuck);
	}
	if (cfg->sim) {
		link->sim = sim_lsm303_create(&link->sim_params, SIM_CLOCK_MONOTONIC);
		if (!link->sim)
			return -ENOMEM;
	}
	return 0;
}

static void close_bus(struct sensor_link *link)
{
	if (link->bus_open)
		bus_close(&link->bus);
	link->bus_open = false;
	link->dev.configured = false;
}

void sensor_link_close(struct sensor_link *link)
{
	close_bus(link);
	if (link->sim)
		sim_lsm303_destroy(link->sim);
	link->sim = NULL;
}

static void link_failed(struct sensor_link *link, double now_s, const struct error_info *err)
{
	bool first = link->state != SENSOR_LINK_RETRYING;

	if (first || strcmp(link->last_error.text, err->text) != 0)
		log_error("sensor: %s (retrying every %.1f s at most)", err->text, SENSOR_RETRY_MAX_S);
	link->last_error = *err;
	if (first)
		link->failures++;
	link->state = SENSOR_LINK_RETRYING;
	backoff_failed(&link->retry, now_s);
	/* Close the device so the next attempt starts from a fresh open: an i2c adapter that
	 * was unplugged (USB) comes back as a new file. */
	close_bus(link);
}

static int open_link(struct sensor_link *link, double now_s, struct error_info *err)
{
	struct lsm303_settings settings;
	int rc;

	if (!link->bus_open) {
		if (link->sim) {
			sim_lsm303_bus(link->sim, &link->bus);
		} else {
			rc = bus_linux_open(&link->bus, link->config.bus, err);
			if (rc < 0)
				return rc;
		}
		link->bus_open = true;
	}
	settings_from_config(&link->config, &settings);
	rc = lsm303_open(&link->dev, &link->bus, &settings, err);
	if (rc < 0)
		return rc;
	link->last_verify_s = now_s;
	return 0;
}

static void link_up(struct sensor_link *link)
{
	if (link->state == SENSOR_LINK_RETRYING) {
		link->recoveries++;
		log_info("sensor: %s answers again on %s: recovered", sensor_link_part_name(link), link->bus.name);
	} else {
		log_info("sensor: %s on %s: accel %.0f Hz +-%.0f g, mag %.0f Hz", sensor_link_part_name(link),
			 link->bus.name, link->dev.chosen.accel_odr_hz, link->dev.chosen.accel_range_g,
			 link->dev.chosen.mag_odr_hz);
	}
	link->state = SENSOR_LINK_OK;
	backoff_succeeded(&link->retry);
}

int sensor_link_poll(struct sensor_link *link, double now_s, struct sample *out, struct raw_truth *truth,
		     bool *has_truth)
{
	struct error_info err;
	int rc;

	error_info_clear(&err);
	*has_truth = false;
	if (link->state != SENSOR_LINK_OK) {
		if (!backoff_due(&link->retry, now_s))
			return -ENODEV;
		rc = open_link(link, now_s, &err);
		if (rc < 0) {
			link_failed(link, now_s, &err);
			return -ENODEV;
		}
		link_up(link);
	}
	if ((link->config.verify_interval_s > 0.0 && now_s - link->last_verify_s >= link->config.verify_interval_s) ||
	    (link->last_sample_s > 0.0 && now_s - link->last_sample_s >= SENSOR_NO_DATA_VERIFY_S &&
	     now_s - link->last_verify_s >= SENSOR_NO_DATA_VERIFY_S)) {
		link->last_verify_s = now_s;
		rc = lsm303_verify(&link->dev, &err);
		if (rc == -ESTALE) {
			log_warning("sensor: %s; re-initialising", err.text);
			/* Kept for status: the cause of the gap in headings. */
			link->last_error = err;
			rc = lsm303_reinit(&link->dev, &err);
			if (rc == 0)
				link->recoveries++;
		}
		if (rc < 0) {
			link_failed(link, now_s, &err);
			return -ENODEV;
		}
	}
	rc = lsm303_sample_read(&link->dev, out, &err);
	if (rc == -EAGAIN)
		return rc;
	if (rc < 0) {
		link_failed(link, now_s, &err);
		return -ENODEV;
	}
	if (stuck_detector_feed_sample(&link->stuck, out, link->dev.fresh & LSM303_FRESH_ACCEL,
				       link->dev.fresh & LSM303_FRESH_MAG)) {
		error_info_set(&err, -EIO,
			       "the %s magnetometer's outputs are frozen (the same reading %d times in a row "
			       "while it reports new data): re-initialising it; power-cycle the sensor if this repeats",
			       sensor_link_part_name(link), link->config.stuck_readings + 1);
		link_failed(link, now_s, &err);
		return -ENODEV;
	}
	link->last_sample_s = now_s;
	/* Only while the driver holds a magnetometer reading: after a (re)initialisation the
	 * accelerometer's first conversion may come alone (it converts sooner, or the loop was
	 * preempted between the two configuration writes), and the truth of the mag outputs
	 * last read is then that of a reading from before the brown-out (a RAW 15.7 deg off at
	 * 30 deg/s in test_fault_injection's reset scenario under load). */
	if (truth && link->sim && link->dev.have[LSM303_SENSOR_MAG]) {
		struct sim_world_state state;

		/* The heading is the magnetometer's: score it against the truth of the mag outputs
		 * the driver read (the accel latches at its own rate, and reading it may already
		 * have latched a newer mag sample in the simulator). */
		sim_lsm303_truth_read(link->sim, 0x1E, &state);
		truth->heading_mag_deg = state.heading_deg;
		truth->pitch_deg = state.pitch_deg;
		truth->roll_deg = state.roll_deg;
		*has_truth = true;
	}
	return 0;
}

/* 3 periods: a poll that lands just before a conversion misses at most one; more is a
 * sensor that stopped producing, not jitter. */
bool sensor_link_data_overdue(const struct sensor_link *link, double now_s)
{
	double data_hz = fmax(link->dev.chosen.accel_odr_hz, link->dev.chosen.mag_odr_hz);
	double period_s = 1.0 / link->config.rate_hz;

	if (link->last_sample_s <= 0.0)
		return false;
	if (data_hz > 0.0)
		period_s = fmax(period_s, 1.0 / data_hz);
	return now_s - link->last_sample_s > SENSOR_LINK_OVERDUE_PERIODS * period_s;
}

const char *sensor_link_state_name(enum sensor_link_state state)
{
	switch (state) {
	case SENSOR_LINK_STARTING:
		return "starting";
	case SENSOR_LINK_OK:
		return "ok";
	default:
		return "retrying";
	}
}

const char *sensor_link_part_name(const struct sensor_link *link)
{
	return link->dev.part ? link->dev.part->display_name : NULL;
}
