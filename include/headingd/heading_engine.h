/* heading_engine: one sample in, one heading out. The pure per-sample pipeline that
 * `replay`, the daemon and the tests all drive:
 *
 *   calibration (A*W*(m-b), accel model) -> mounting (axis remap + boresight)
 *   -> accelerometer low-pass -> tilt compensation (East = m x a, North = a x East)
 *   -> gates (field, dip, gravity, rate, disruptor, saturation, hold-off)
 *   -> output smoother (correct across 0/360) -> true and grid north.
 *
 * No I/O and no globals: the shell computes the geomagnetic reference (geomag) and passes it
 * in, and the engine's state lives in the caller's struct. */
#ifndef HEADINGD_HEADING_ENGINE_H
#define HEADINGD_HEADING_ENGINE_H

#include <stdbool.h>

#include "headingd/calib_model.h"
#include "headingd/sample.h"

/* Reject bits: identical to headingd.heading_t's REJECT_* constants (lcm/heading_t.lcm). */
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
};
#define HEADING_REJECT_COUNT 9

/* "field", "dip", "gravity", "rate", "disruptor", "saturated", "holdoff", "sensor",
 * "uncalibrated": the names replay and the socket use. bit_index 0..HEADING_REJECT_COUNT-1. */
const char *heading_reject_name(unsigned bit_index);

/* Mounting: body = boresight * remap(sensor). axis_source[i] is the sensor axis (0..2) that
 * becomes body axis i, axis_sign[i] is +1 or -1 (config "axis_remap = -y, x, z"). */
struct mount_config {
	int axis_source[3];
	int axis_sign[3];
	double boresight[3][3];   /* rotation; identity when none configured */
};

struct gate_config {
	bool field_enabled;
	double field_tolerance_pct;       /* |m| vs expected total field, +- percent */
	bool dip_enabled;
	double dip_tolerance_deg;         /* dip vs expected inclination, +- degrees */
	bool gravity_enabled;
	double gravity_tolerance_mps2;    /* | |a| - 9.80665 | limit */
	bool rate_enabled;
	double max_turn_rate_dps;         /* faster heading change than this is not the robot */
	double holdoff_s;                 /* clean time needed after a gate before trusting again */
};

struct heading_engine_config {
	struct mount_config mount;
	struct gate_config gates;
	double accel_lowpass_hz;          /* first-order low-pass corner on accel; 0 = off */
	double heading_smoothing_s;       /* output smoother time constant; 0 = off */
	bool require_calibration;         /* flag headings invalid (UNCALIBRATED) without one */
};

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
	double heading_mag_deg;    /* last good value while invalid */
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
	double age_s;              /* age of the last good heading, 0 when this one is good */
	bool declination_flagged;
};

/* Gate counters for status reporting. */
struct heading_engine_counters {
	unsigned long samples, valid;
	unsigned long rejected[HEADING_REJECT_COUNT];
};

struct heading_engine {
	struct heading_engine_config config;
	struct calibration calibration;
	struct heading_reference reference;
	struct heading_engine_counters counters;
	/* state */
	bool have_accel_filtered;
	double accel_filtered_mps2[3];
	double last_t_s;
	bool have_last_raw_heading;
	double last_raw_heading_deg;
	double last_raw_t_s;
	bool have_good;
	double good_heading_deg;
	double good_t_s;
	double clean_since_s;      /* start of the current run of ungated samples */
	bool in_holdoff;
	bool have_smoothed;
	double smoothed_sin, smoothed_cos;
};

/* Sensible defaults: identity mount, all gates on (field 15 %, dip 5 deg, gravity 0.6 m/s^2,
 * rate 180 deg/s, hold-off 0.5 s), accel low-pass 5 Hz, smoothing off. */
void heading_engine_config_defaults(struct heading_engine_config *cfg);
int mount_config_parse_remap(const char *text, struct mount_config *mount);

void heading_engine_init(struct heading_engine *engine, const struct heading_engine_config *cfg,
			 const struct calibration *cal, const struct heading_reference *ref);
/* Live changes without losing the last good heading. */
void heading_engine_set_calibration(struct heading_engine *engine, const struct calibration *cal);
void heading_engine_set_reference(struct heading_engine *engine, const struct heading_reference *ref);

/* Process one sample. disruptor_active comes from the GPIO lines (daemon) or false. */
void heading_engine_step(struct heading_engine *engine, const struct sample *s, bool disruptor_active,
			 struct heading_output *out);

/* No fresh sample at t_s (bus error, sensor absent): an invalid output holding the last good
 * heading with REJECT_SENSOR. */
void heading_engine_step_missing(struct heading_engine *engine, double t_s, struct heading_output *out);

#endif
