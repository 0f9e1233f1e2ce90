/* stuck_detector: a sensor whose outputs are frozen while it keeps reporting new data.
 *
 * Pure (no I/O, no clock). The status registers cannot show this failure (data-ready stays
 * set, see sim_lsm303.h STUCK), only the values can: a live sensor's outputs carry noise,
 * so the same raw vector again and again is not a measurement. Feed every NEW reading of
 * each sensor (the driver's fresh bits: a reading kept from an earlier poll is not new);
 * once a new reading has repeated the previous one max_identical times in a row (the same
 * vector read max_identical + 1 times), the sensor is stuck until a reading differs.
 *
 * Choosing N, with evidence (tests/unit/test_stuck_detector.c measures it through the driver and
 * the simulator at datasheet noise, 20000 live readings per range): two successive readings
 * agree on one axis with probability about 1 / (2 sqrt(pi) sigma) for a noise of sigma LSB
 * (>= 1), on all three axes with its cube. The magnetometer's 0.3 uT noise is 2.6 LSB at the
 * default 1.9 gauss range (p ~ 1e-3 per reading; longest chance run measured: 1) but only
 * 0.7 LSB at the coarsest 8.1 gauss (longest run measured: 4, p ~ 0.08). N = 15 repeats by
 * chance then have a probability below 1e-16 per reading even at 8.1 gauss, i.e. never in
 * the life of a robot at 220 Hz, and cost 15 / ODR of detection delay (0.2 s at 75 Hz). A
 * false verdict would cost one re-initialisation. The accelerometer is different: at rest on
 * the 16 g range (12 mg/LSB against 2 mg of noise) its outputs legitimately repeat for
 * seconds, so by default only the magnetometer (the heading's source) is judged;
 * max_identical[STUCK_SENSOR_ACCEL] can enable the accelerometer for fine ranges. */
#ifndef HEADINGD_STUCK_DETECTOR_H
#define HEADINGD_STUCK_DETECTOR_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/base/sample.h"

enum stuck_sensor {
	STUCK_SENSOR_ACCEL = 0,
	STUCK_SENSOR_MAG = 1,
	STUCK_SENSOR_COUNT
};

#define STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL 15u

struct stuck_detector_config {
	/* Repeats of the previous reading in a row that make "stuck"; 0 = not judged. */
	unsigned max_identical[STUCK_SENSOR_COUNT];
};

struct stuck_detector {
	struct stuck_detector_config config;
	int16_t last[STUCK_SENSOR_COUNT][3];
	bool have[STUCK_SENSOR_COUNT];
	unsigned repeats[STUCK_SENSOR_COUNT]; /* readings equal to the previous one, in a row */
	bool stuck[STUCK_SENSOR_COUNT];
	unsigned long episodes;               /* transitions into stuck (any sensor) */
};

/* Magnetometer STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL, accelerometer 0 (off). */
void stuck_detector_config_defaults(struct stuck_detector_config *cfg);
void stuck_detector_init(struct stuck_detector *d, const struct stuck_detector_config *cfg);
/* Forget the history (after a re-initialisation: the first readings start a new run). The
 * episode count stays. */
void stuck_detector_reset(struct stuck_detector *d);

/* One new reading of one sensor (raw counts). Returns true while that sensor is stuck. */
bool stuck_detector_feed(struct stuck_detector *d, enum stuck_sensor sensor, const int16_t raw[3]);

/* One poll's sample: feeds each sensor whose reading is new (accel_new / mag_new: the
 * driver's fresh bits) and not saturated (clipped outputs repeat legitimately, and the
 * saturation gate reports them; a saturated reading leaves the run as it was). Returns
 * true while any sensor is stuck. */
bool stuck_detector_feed_sample(struct stuck_detector *d, const struct sample *s, bool accel_new, bool mag_new);

/* Any sensor stuck now. */
bool stuck_detector_any(const struct stuck_detector *d);

/* "magnetometer" / "accelerometer". */
const char *stuck_sensor_name(enum stuck_sensor sensor);

#endif
