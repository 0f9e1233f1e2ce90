/* sensor_link: the daemon's connection to the LSM303, whatever is behind the bus.
 *
 * Owns the bus (Linux i2c-dev, or the register-level simulator for [sensor] bus = sim) and
 * the driver, and keeps them alive: a failure at start-up or later puts the link into
 * RETRYING with backoff, and the next due poll reopens and re-initialises by itself. Control
 * registers are read back every verify_interval_s and the part re-initialised when they
 * changed. Thin shell: all register knowledge stays in lsm303. */
#ifndef HEADINGD_SENSOR_LINK_H
#define HEADINGD_SENSOR_LINK_H

#include <stdbool.h>

#include "headingd/base/backoff.h"
#include "headingd/sensor/bus.h"
#include "headingd/config/config.h"
#include "headingd/base/error_info.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/recording/raw_csv.h"
#include "headingd/base/sample.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sensor/stuck_detector.h"

enum sensor_link_state {
	SENSOR_LINK_STARTING,   /* never answered yet */
	SENSOR_LINK_OK,
	SENSOR_LINK_RETRYING,   /* failed; reopening with backoff */
};

struct sensor_link {
	struct config_sensor config;
	struct sim_params sim_params;
	struct sim_lsm303 *sim;        /* non-NULL for bus = sim */
	struct bus bus;
	bool bus_open;
	struct lsm303 dev;
	enum sensor_link_state state;
	struct backoff retry;
	struct stuck_detector stuck;   /* frozen outputs ([sensor] stuck_readings) */
	double last_verify_s;
	double last_sample_s;
	unsigned long failures;        /* transitions into RETRYING */
	unsigned long recoveries;      /* RETRYING -> OK */
	struct error_info last_error;  /* why it last failed (kept after recovery, for status) */
};

/* Store the settings; the first sensor_link_poll opens the bus. The simulator (bus = sim)
 * runs on CLOCK_MONOTONIC. Returns 0 or -ENOMEM. */
int sensor_link_init(struct sensor_link *link, const struct config_sensor *cfg, const struct sim_params *sim);
void sensor_link_close(struct sensor_link *link);

/* Poll at monotonic now_s. 0: a new sample in *out (and, on the simulator, its ground truth
 * in *truth with *has_truth set; truth NULL: not asked for, the simulator then works out no
 * truth angles); -EAGAIN: no new data yet; -ENODEV: the link is down and
 * retrying (last_error says why; a transition is also logged). */
int sensor_link_poll(struct sensor_link *link, double now_s, struct sample *out, struct raw_truth *truth,
		     bool *has_truth);

/* True when a working link has had no new sample for SENSOR_LINK_OVERDUE_PERIODS periods of
 * its data (the faster of the chosen accel and mag rates, or the poll period when slower):
 * the data stopped (a brown-out reset the part) and the outputs should say so. */
#define SENSOR_LINK_OVERDUE_PERIODS 3.0
bool sensor_link_data_overdue(const struct sensor_link *link, double now_s);

const char *sensor_link_state_name(enum sensor_link_state state);
/* "LSM303DLHC"/"LSM303AGR" once detected, else NULL. */
const char *sensor_link_part_name(const struct sensor_link *link);

#endif
