/* lsm303_sim_read.h: the driver tests' shared step: advance the simulator's virtual clock in
 * 1 ms steps until the driver has a new reading from both sensors. */
#ifndef HEADINGD_TESTS_LSM303_SIM_READ_H
#define HEADINGD_TESTS_LSM303_SIM_READ_H

#include <errno.h>

#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"

/* 0 with *s holding fresh accel and mag readings, -ETIMEDOUT after 2 s of virtual time,
 * or the driver's bus error. */
static inline int read_both(struct lsm303 *dev, struct sim_lsm303 *sim, double *t, struct sample *s)
{
	unsigned got = 0;

	for (int i = 0; i < 2000 && got != (LSM303_FRESH_ACCEL | LSM303_FRESH_MAG); i++) {
		int rc;

		*t += 0.001;
		sim_lsm303_set_time(sim, *t);
		rc = lsm303_sample_read(dev, s, NULL);
		if (rc == 0)
			got |= dev->fresh;
		else if (rc != -EAGAIN)
			return rc;
	}
	return got == (LSM303_FRESH_ACCEL | LSM303_FRESH_MAG) ? 0 : -ETIMEDOUT;
}

#endif
