/* heading_engine: one sample in, one heading out. The pure per-sample pipeline that
 * `replay`, the daemon and the tests all drive:
 *
 *   calibration (A*W*(m-b), accel model) -> mounting (axis remap + boresight)
 *   -> hard-iron change learnt since the calibration (hard_iron_tracker.h; when enabled)
 *   -> accelerometer low-pass -> tilt compensation (East = m x a, North = a x East)
 *   -> gates (field, dip, gravity, rate, disruptor, saturation, yaw with odometry, hold-off)
 *   -> output smoother (correct across 0/360) -> true and grid north.
 *
 * No I/O and no globals: the shell computes the geomagnetic reference (geomag) and passes it
 * in, and the engine's state lives in the caller's struct. */
#ifndef HEADINGD_HEADING_ENGINE_H
#define HEADINGD_HEADING_ENGINE_H

#include <stdbool.h>

#include "headingd/engine/calib_model.h"
#include "headingd/engine/disruptor_model.h"
#include "headingd/engine/heading.h"
#include "headingd/engine/gates.h"
#include "headingd/engine/gate_noise.h"
#include "headingd/engine/gate_odometry.h"
#include "headingd/engine/gate_jump.h"
#include "headingd/engine/gate_shift.h"
#include "headingd/engine/gate_step.h"
#include "headingd/engine/hard_iron_tracker.h"
#include "headingd/engine/motion.h"
#include "headingd/engine/heading_filter.h"
#include "headingd/engine/mount.h"
#include "headingd/base/sample.h"

struct heading_engine_config {
	struct mount_config mount;        /* mount.h */
	struct gate_config gates;         /* gates.h */
	double accel_lowpass_hz;          /* first-order low-pass corner on accel; 0 = off */
	double heading_smoothing_s;       /* output smoother time constant; 0 = off */
	bool require_calibration;         /* flag headings invalid (UNCALIBRATED) without one */
	double motion_max_age_s;          /* odometry older than this corrects nothing (motion.h) */
	double motion_accel_window_s;     /* dv/dt: least-squares slope over this much odometry */
	struct gate_odometry_config yaw_gate; /* the heading against the odometry's yaw rate */
	struct disruptor_model_config disruptors; /* learnt disruptor fields (disruptor_model.h) */
	struct hard_iron_tracker_config hard_iron; /* hard_iron_tracker.h; enabled false = off */
};

/* Engine state: owned by the caller, only touched by the functions below. */
struct heading_engine {
	struct heading_engine_config config;
	struct calibration calibration;
	bool calibration_refused;      /* the stored one was refused and none is in force */
	struct heading_reference reference;
	struct heading_engine_counters counters;

	struct heading_filter_lowpass accel_lowpass;
	struct heading_filter_smoother smoother;
	struct gate_holdoff holdoff;
	struct gate_tilt tilt;         /* the tilt gate's slow average (gates.h) */
	struct gate_local local;       /* the local field and dip averages (gates.h) */
	struct gate_noise noise;       /* the sensor's noise here (gate_noise.h) */
	struct gate_shift shift;       /* sustained shifts from the recent field (gate_shift.h) */
	struct gate_jump jump;         /* the hold after a jump of the heading (gate_jump.h) */
	struct gate_step step;         /* the episode after a step of the body field (gate_step.h) */
	double last_mag_raw_ut[3];     /* the last reading, to tell a fresh one from a repeat */
	struct motion_state motion;    /* the robot's odometry, when it sends any (motion.h) */
	struct gate_odometry yaw_gate; /* its yaw rate's reference heading (gate_odometry.h) */
	struct disruptor_set disruptors; /* the [disruptors] lines' learnt fields */
	struct hard_iron_tracker hard_iron; /* the offset change learnt since the calibration */
	bool hard_iron_holding;        /* it held the last sample (hard_iron_tracker_holding) */
	bool have_good;
	double good_raw_heading_deg;   /* last trusted tilt heading (the rate gate's reference) */
	double good_heading_deg;       /* last trusted output (smoothed) heading */
	double good_t_s;
};

/* How a sample is treated (heading_engine.c):
 * - reject bits FIELD..SATURATED and TILT are gates: the output holds the last good heading
 *   (NaN before the first), valid = false, and a hold-off in proportion to the firing
 *   (HOLDOFF; gate_holdoff_update: 2 x its duration, 0.1 to 0.5 s by default) follows
 *   before the magnetometer is trusted again. The tolerances follow the noise learnt from
 *   the readings (gate_noise.h).
 * - YAW (gate_odometry.h): while the odometry reports a yaw rate, the heading must follow the
 *   turn it reports since the last trusted heading; a gate like the others above.
 * - SENSOR: no accel or mag in the sample, or no heading exists (zero vector, field along
 *   gravity, x axis vertical): held like a gate, but no hold-off of its own.
 * - UNCALIBRATED (require_calibration and no magnetometer calibration) is a flag, not a
 *   gate: the computed heading is reported, but valid stays false.
 * - CALIBRATION (the stored calibration was refused: heading_engine_set_calibration_refused)
 *   is a flag like UNCALIBRATED, whatever require_calibration says.
 * - hard iron (hard_iron_tracker.h): with a magnetometer calibration the tracker's
 *   correction is taken off the calibrated field before the tilt and the gates; while it has
 *   seen a step it cannot resolve yet, a sample the gates trust is held with FIELD (the
 *   field does not fit the calibration), without a hold-off of its own.
 * pitch, roll, field and dip always describe the current sample (NaN when missing). */

/* Sensible defaults: hard-iron tracking off (the shell turns it on), identity mount, gates on (field 15 %, dip 5 deg, gravity 0.6 m/s^2,
 * rate 180 deg/s + 5 deg, each at least 5 sigma of the noise; hold-off 2 x the firing
 * within 0.1..0.5 s) except tilt (ground robots; off), accel low-pass
 * 5 Hz, smoothing off, calibration not required. (mount_config_parse_remap is in mount.h.) */
void heading_engine_config_defaults(struct heading_engine_config *cfg);

/* cal NULL = uncalibrated (calibration_identity); ref NULL = no location. */
void heading_engine_init(struct heading_engine *engine, const struct heading_engine_config *cfg,
			 const struct calibration *cal, const struct heading_reference *ref);
/* Live changes without losing the last good heading. */
void heading_engine_set_calibration(struct heading_engine *engine, const struct calibration *cal);
void heading_engine_set_reference(struct heading_engine *engine, const struct heading_reference *ref);
/* The stored calibration was refused and none is in force (true) / a good one is (false). */
void heading_engine_set_calibration_refused(struct heading_engine *engine, bool refused);
/* A reloaded configuration (gates, filters, mount). */
void heading_engine_set_config(struct heading_engine *engine, const struct heading_engine_config *cfg);

/* The sensor was re-initialised (it came back after a brown-out or a register reset): what
 * the engine learnt from its readings (the accel low-pass, the tilt and the local field and
 * dip averages) starts afresh from the readings after it. The last good heading, the
 * calibration and the odometry stay. */
void heading_engine_sensor_restarted(struct heading_engine *engine);

/* The robot's odometry (motion.h), whenever a report arrives, on the samples' clock. Until
 * the report is motion_max_age_s old, every sample's accelerometer reading has the robot's
 * linear acceleration taken out before the low-pass and the tilt compensation, and its heading
 * must agree with the reported yaw rate (the yaw gate). Returns 0,
 * or -1 for a report motion_state_update refuses. */
int heading_engine_set_motion(struct heading_engine *engine, const struct motion_input *in);

/* Process one sample. disruptor_active: a disruptor without a model is active (the gate
 * holds), or false. */
void heading_engine_step(struct heading_engine *engine, const struct sample *s, bool disruptor_active,
			 struct heading_output *out);
/* The same with the [disruptors] lines by index (bit i = line i active, at most
 * DISRUPTOR_MODEL_LINES_MAX): each line's field is learnt while it is active
 * (disruptor_model.h); a learnt one is subtracted before the tilt and the gates, so the
 * heading is published; a line still learning (or with config.disruptors.learn off) holds
 * the heading as disruptor_active does. */
void heading_engine_step_lines(struct heading_engine *engine, const struct sample *s, unsigned lines_active,
			       struct heading_output *out);

/* Line i's model (for status and saving), or NULL past the last line. */
const struct disruptor_model *heading_engine_disruptor(const struct heading_engine *engine, unsigned i);
/* Replace line i's model by a saved one (disruptor_model_refit'ed), or forget it (NULL):
 * the line holds again until it is learnt afresh. */
void heading_engine_set_disruptor(struct heading_engine *engine, unsigned i, const struct disruptor_model *m);

/* No fresh sample at t_s (bus error, sensor absent): an invalid output holding the last good
 * heading with REJECT_SENSOR. */
void heading_engine_step_missing(struct heading_engine *engine, double t_s, struct heading_output *out);

#endif
