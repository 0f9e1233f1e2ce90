/* stuck_detector: frozen outputs judged by their values (see stuck_detector.h). */
#include "headingd/sensor/stuck_detector.h"

#include <string.h>

void stuck_detector_config_defaults(struct stuck_detector_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->max_identical[STUCK_SENSOR_MAG] = STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL;
}

void stuck_detector_init(struct stuck_detector *d, const struct stuck_detector_config *cfg)
{
	memset(d, 0, sizeof(*d));
	if (cfg)
		d->config = *cfg;
	else
		stuck_detector_config_defaults(&d->config);
}

void stuck_detector_reset(struct stuck_detector *d)
{
	unsigned long episodes = d->episodes;
	struct stuck_detector_config cfg = d->config;

	stuck_detector_init(d, &cfg);
	d->episodes = episodes;
}

bool stuck_detector_feed(struct stuck_detector *d, enum stuck_sensor sensor, const int16_t raw[3])
{
	unsigned limit;
	bool same;

	if ((unsigned)sensor >= STUCK_SENSOR_COUNT)
		return false;
	limit = d->config.max_identical[sensor];
	same = d->have[sensor] && memcmp(d->last[sensor], raw, sizeof(d->last[sensor])) == 0;
	memcpy(d->last[sensor], raw, sizeof(d->last[sensor]));
	d->have[sensor] = true;
	if (!same) {
		d->repeats[sensor] = 0;
		d->stuck[sensor] = false;
		return false;
	}
	if (d->repeats[sensor] < ~0u)
		d->repeats[sensor]++;
	if (limit > 0 && d->repeats[sensor] >= limit && !d->stuck[sensor]) {
		d->stuck[sensor] = true;
		d->episodes++;
	}
	return d->stuck[sensor];
}

bool stuck_detector_feed_sample(struct stuck_detector *d, const struct sample *s, bool accel_new, bool mag_new)
{
	if (accel_new && !(s->saturated & SAMPLE_SAT_ACCEL_ANY))
		stuck_detector_feed(d, STUCK_SENSOR_ACCEL, s->accel_raw);
	if (mag_new && !(s->saturated & SAMPLE_SAT_MAG_ANY))
		stuck_detector_feed(d, STUCK_SENSOR_MAG, s->mag_raw);
	return stuck_detector_any(d);
}

bool stuck_detector_any(const struct stuck_detector *d)
{
	for (int s = 0; s < STUCK_SENSOR_COUNT; s++)
		if (d->stuck[s])
			return true;
	return false;
}

const char *stuck_sensor_name(enum stuck_sensor sensor)
{
	return sensor == STUCK_SENSOR_ACCEL ? "accelerometer" : "magnetometer";
}
