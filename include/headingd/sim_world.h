/* sim_world: the physical world the simulated LSM303 lives in, as a pure function of
 * time and seed. It knows the ground truth (heading, pitch, roll) that tests compare
 * against. Conventions: include/headingd/frames.h. */
#ifndef HEADINGD_SIM_WORLD_H
#define HEADINGD_SIM_WORLD_H

#include <stdbool.h>
#include <stdint.h>

enum sim_motion {
	SIM_MOTION_STATIC,  /* fixed heading/pitch/roll */
	SIM_MOTION_SPIN,    /* yaw at spin_rate_dps about the vertical, fixed pitch/roll */
	SIM_MOTION_TUMBLE,  /* slow rotation covering the whole sphere of orientations */
	SIM_MOTION_DRIVE,   /* ground robot: wandering heading, small tilts (<= drive_tilt_deg) */
};

enum sim_part {
	SIM_PART_LSM303DLHC,
	SIM_PART_LSM303AGR,
	/* Not an LSM303: a foreign device at 0x19 whose WHO_AM_I_A (0x0F) reads 0x44
	 * (an LIS2DW12-like accelerometer) and nothing at 0x1E (-ENXIO). For the driver's
	 * "unknown device refused" test. */
	SIM_PART_FOREIGN,
};

enum sim_fault {
	SIM_FAULT_NONE,
	SIM_FAULT_NACK,    /* every transfer fails with -EREMOTEIO (a NACK burst) */
	SIM_FAULT_ABSENT,  /* device gone: -ENXIO */
	SIM_FAULT_STUCK,   /* outputs freeze at their last value; data-ready stays set */
	SIM_FAULT_EIO,     /* transfers fail with -EIO */
	SIM_FAULT_RESET,   /* the part loses its control registers (brown-out): reads back defaults */
};

struct sim_params {
	enum sim_part part;
	enum sim_motion motion;
	uint64_t seed;

	/* Earth field at the site, NED, microtesla (default: a mid-latitude field). */
	double earth_field_ned_ut[3];

	/* Static pose / starting pose, degrees. */
	double heading_deg, pitch_deg, roll_deg;
	double spin_rate_dps;    /* SPIN: yaw rate */
	double tumble_rate_dps;  /* TUMBLE: angular speed of the tumble */
	double drive_tilt_deg;   /* DRIVE: max tilt */

	/* Magnetic disturbances of the host, in the sensor frame: m_raw = S * R_mis * m_true + h. */
	double hard_iron_ut[3];
	double soft_iron[3][3];         /* S, identity when clean */
	double misalignment_deg[3];     /* roll, pitch, yaw of the mag frame relative to the accel frame */

	/* Noise (1-sigma, per axis, white) at datasheet-like levels. */
	double mag_noise_ut;
	double accel_noise_mps2;

	/* Linear acceleration and vibration added to the specific force. */
	double linear_accel_mps2;       /* amplitude of a slow (0.5 Hz) manoeuvre */
	double vibration_mps2;          /* amplitude of a 25 Hz vibration */

	/* Disruptor: a field added in the sensor frame while on (e.g. a motor). */
	double disruptor_ut[3];
	double disruptor_period_s;      /* 0 = never on */
	double disruptor_duty;          /* fraction of the period it is on, starting at phase 0 */

	/* Scheduled bus fault: from fault_start_s for fault_duration_s (0 = none). */
	enum sim_fault fault;
	double fault_start_s;
	double fault_duration_s;
};

/* What the world is at time t: ground truth plus the physical vectors the sensor sees
 * (before quantisation, in the sensor frame). */
struct sim_world_state {
	double t_s;
	double heading_deg;      /* true heading of the body x axis, clockwise from magnetic north */
	double pitch_deg;
	double roll_deg;
	double accel_mps2[3];    /* specific force incl. linear accel, vibration, noise */
	double mag_ut[3];        /* field incl. hard/soft iron, misalignment, disruptor, noise */
	double mag_clean_ut[3];  /* Earth field only, rotated into the accel frame (the truth) */
	bool disruptor_on;
	double temperature_c;
};

/* Defaults: DLHC, static at heading 0, level, Earth field (20, 0, 45) uT NED,
 * no iron, datasheet-like noise, seed 1. */
void sim_params_defaults(struct sim_params *p);

/* Evaluate the world at t_s. Deterministic: the same params and t give the same state
 * (noise is derived from seed and t, not from call order). */
void sim_world_at(const struct sim_params *p, double t_s, struct sim_world_state *out);

/* Active bus fault at t (SIM_FAULT_NONE when outside the scheduled window). */
enum sim_fault sim_world_fault_at(const struct sim_params *p, double t_s);

/* Names for config files and messages ("static", "spin", "tumble", "drive"; "lsm303dlhc", ...).
 * _parse returns 0 or -EINVAL. */
const char *sim_motion_name(enum sim_motion m);
int sim_motion_parse(const char *name, enum sim_motion *out);
const char *sim_part_name(enum sim_part p);
int sim_part_parse(const char *name, enum sim_part *out);
const char *sim_fault_name(enum sim_fault f);
int sim_fault_parse(const char *name, enum sim_fault *out);

#endif
