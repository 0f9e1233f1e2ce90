/* heading: the engine's public face, what the heading engine produces and the layers above
 * it publish (publish/ includes only this and motion_input.h of the engine): the heading
 * output, its reject bits and their names, the geomagnetic reference it is given, and the
 * gate counters. Data only, apart from the reject names (heading.c). */
#ifndef HEADINGD_HEADING_H
#define HEADINGD_HEADING_H

#include <stdbool.h>

/* Reject bits: identical to headingd.heading_t's REJECT_* constants (tools/bindings/lcm/heading_t.lcm). */
enum heading_reject {
	HEADING_REJECT_FIELD = 1u << 0,
	HEADING_REJECT_DIP = 1u << 1,
	HEADING_REJECT_GRAVITY = 1u << 2,
	HEADING_REJECT_RATE = 1u << 3,
	HEADING_REJECT_DISRUPTOR = 1u << 4,
	HEADING_REJECT_SATURATED = 1u << 5,
	HEADING_REJECT_HOLDOFF = 1u << 6,
	HEADING_REJECT_SENSOR = 1u << 7,
	HEADING_REJECT_UNCALIBRATED = 1u << 8,
	HEADING_REJECT_TILT = 1u << 9,
	/* the stored calibration was refused (damaged, implausible) and none is in force: a
	 * heading through no calibration at all must not pass as a calibrated one */
	HEADING_REJECT_CALIBRATION = 1u << 10,
	/* the heading disagrees with the turn the robot's odometry reports (gate_odometry.h) */
	HEADING_REJECT_YAW = 1u << 11,
};
#define HEADING_REJECT_COUNT 12

/* "field", "dip", "gravity", "rate", "disruptor", "saturated", "holdoff", "sensor",
 * "uncalibrated", "tilt", "calibration", "yaw": the names replay and the socket use. bit_index 0..11. */
const char *heading_reject_name(unsigned bit_index);

/* The geomagnetic reference at the configured site, from geomag (shell) or absent. */
struct heading_reference {
	bool has_location;
	double declination_deg;
	double convergence_deg;
	double inclination_deg;
	double total_field_ut;
	bool outside_model_validity;      /* declination flagged: model used outside its years */
};

struct heading_output {
	double t_s;
	double heading_mag_deg;    /* last good value while invalid (NaN before the first) */
	double heading_true_deg;   /* NAN without location */
	double heading_grid_deg;   /* NAN without location */
	double declination_deg;    /* NAN without location */
	double convergence_deg;    /* NAN without location */
	double pitch_deg;
	double roll_deg;
	double field_ut;
	double dip_deg;
	bool valid;
	unsigned reject;           /* enum heading_reject bits */
	double age_s;              /* age of the last good heading, 0 when this one is good,
	                            * -1 when there has been none yet */
	bool declination_flagged;
};

/* Gate counters for status reporting: samples seen (step + step_missing), samples output
 * valid, and per reject bit the samples on which that bit was set. */
struct heading_engine_counters {
	unsigned long samples, valid;
	unsigned long rejected[HEADING_REJECT_COUNT];
	unsigned long motion_corrected;   /* samples whose accel had the odometry's taken out */
	unsigned long noise_ceiling;      /* samples on which the noise asked for tolerances beyond
	                                   * gate noise_max_factor (gates.h) */
};

#endif
