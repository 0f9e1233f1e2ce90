/* level_turn_sample.h: one reading of a level robot turning at 30 deg/s (sensor frame = body
 * frame FLU, gravity up along z), in a field of field_ut at inclination_deg, with step_y_ut
 * added along body y and 0.3 uT of white noise per axis (stream seed, reading i): the daemon
 * tests' ground truth for the step hold (test_daemon_status_step, test_daemon_reload_calibration). */
#ifndef HEADINGD_TESTS_LEVEL_TURN_SAMPLE_H
#define HEADINGD_TESTS_LEVEL_TURN_SAMPLE_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "headingd/base/sample.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"

static inline void level_turn_sample(double t, double field_ut, double inclination_deg, double step_y_ut,
				     uint64_t seed, long i, struct sample *s)
{
	double inc = inclination_deg * RAD_PER_DEG, h = 30.0 * t * RAD_PER_DEG;

	memset(s, 0, sizeof(*s));
	s->t_s = t;
	s->has_mag = s->has_accel = true;
	s->mag_ut[0] = field_ut * cos(inc) * cos(h);
	s->mag_ut[1] = field_ut * cos(inc) * sin(h) + step_y_ut;
	s->mag_ut[2] = -field_ut * sin(inc);
	for (int j = 0; j < 3; j++)
		s->mag_ut[j] += 0.3 * sim_noise_gaussian(seed, (uint64_t)(3 * i + j), 0);
	s->accel_mps2[2] = STANDARD_GRAVITY_MPS2;
}

#endif
