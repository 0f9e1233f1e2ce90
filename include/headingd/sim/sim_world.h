/* sim_world: the physical world the simulated LSM303 lives in, as a pure function of
 * time and seed. It knows the ground truth (heading, pitch, roll) that tests compare
 * against. Conventions: include/headingd/base/frames.h.
 *
 * Physics (R = body FRD -> NED from sim_motion, F = diag(1, -1, -1) FRD -> FLU):
 *   accel_clean = F R^T (0, 0, -g)                    specific force at rest, FLU
 *   accel       = accel_clean + linear + vibration + noise
 *   mag_clean   = F R^T earth_field_ned_ut            the truth, accel (FLU) frame
 *   mag         = S R_mis mag_clean + hard_iron (+ hard_iron_step from its time) + disruptor
 *                 (when on) + noise
 * with R_mis = Rz(yaw) Ry(pitch) Rx(roll) of misalignment_deg (maps accel-frame
 * components to mag-frame components) and S = soft_iron.
 *
 * North: the world frame's N axis is GEOGRAPHIC north. The Earth field may have an
 * east component: declination D = atan2(field_E, field_N). The truth heading_deg is
 * from MAGNETIC north (what a compass measures, = geographic heading - D); the
 * geographic heading is in geo_heading_deg. The default field has no east component,
 * so the two coincide.
 *
 * Noise: gaussian, from sim_noise keyed by (seed, t in whole microseconds, channel),
 * so a sample's noise depends only on seed and t. Default levels (datasheet-like):
 *   mag 0.3 uT/axis: LSM303AGR DocID027765 Table 3 "RMS noise, high-resolution" 3 mgauss;
 *     the DLHC datasheet gives no figure, 0.3 uT is ~3 LSB at its +-1.3 gauss gain.
 *   accel 0.02 m/s^2/axis: noise density 220 ug/sqrt(Hz) (LSM303DLHC DocID018771
 *     Table 3 "An", normal mode) over ~100 Hz: 220e-6 * 10 * 9.81 = 0.0216 m/s^2. */
#ifndef HEADINGD_SIM_WORLD_H
#define HEADINGD_SIM_WORLD_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/sim/sim_motion.h"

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
	double tumble_rate_dps;  /* TUMBLE: rate of the fast roll (whole sphere in ~60 s at 90) */
	double drive_tilt_deg;   /* DRIVE: max tilt */
	double drive_time_scale; /* DRIVE: the path run this much faster (1 = turns up to ~30 deg/s) */

	/* Magnetic disturbances of the host, in the sensor frame: m_raw = S * R_mis * m_true + h. */
	double hard_iron_ut[3];
	double soft_iron[3][3];         /* S, identity when clean */
	double misalignment_deg[3];     /* roll, pitch, yaw of the mag frame relative to the accel frame */
	/* A hard-iron change at a known time (a payload added while driving): from
	 * hard_iron_step_at_s on, hard_iron_step_ut is added to hard_iron_ut. A zero step is none. */
	double hard_iron_step_ut[3];
	double hard_iron_step_at_s;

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

	/* Ambient temperature (the temperature outputs report it). */
	double temperature_c;

	/* LSM303AGR only: the magnetometer's own zero-gauss offset (DocID027765 Table 3,
	 * "M_TyOff", typ. +-60 mgauss), added to its output unless OFF_CANC (CFG_REG_B_M
	 * bit 1) is set; and the drift of its output per degree away from 25 C while
	 * COMP_TEMP_EN (CFG_REG_A_M bit 7) is clear. Both default to 0 (so the default
	 * simulated AGR reads the world's mag_ut whatever the driver configures). */
	double agr_zero_offset_ut[3];
	double agr_uncomp_tempco_ut_per_c;

	/* Scheduled bus fault: from fault_start_s for fault_duration_s (0 = none); with
	 * fault_period_s > 0 the window opens again every fault_period_s from fault_start_s on
	 * (a device that keeps disappearing and returning; a RESET browns out once per window).
	 * fault_after_transfers > 0 (sim_lsm303 only) measures fault_start_s from the N-th bus
	 * transfer (1-based: that transfer is the first one faulted when fault_start_s = 0)
	 * instead of from the start, so a fault can hit the middle of the driver's
	 * initialisation whatever the timing. */
	enum sim_fault fault;
	double fault_start_s;
	double fault_duration_s;
	double fault_period_s;
	int fault_after_transfers;      /* 0 = off */
};

/* What the world is at time t: ground truth plus the physical vectors the sensor sees
 * (before quantisation, in the sensor frame). */
struct sim_world_state {
	double t_s;
	double heading_deg;      /* true heading of the body x axis, clockwise from magnetic north, [0, 360) */
	double pitch_deg;        /* nose up +, [-90, 90] */
	double roll_deg;         /* right side down +, (-180, 180] */
	double geo_heading_deg;  /* heading from geographic north, [0, 360) */
	double declination_deg;  /* of the configured Earth field, east +: geo = heading + declination */
	double accel_clean_mps2[3]; /* gravity only (the truth for pitch/roll) */
	double accel_mps2[3];    /* specific force incl. linear accel, vibration, noise */
	double mag_ut[3];        /* field incl. hard/soft iron, misalignment, disruptor, noise */
	double mag_clean_ut[3];  /* Earth field only, rotated into the accel frame (the truth) */
	bool disruptor_on;
	double temperature_c;
};

/* Defaults: DLHC, static at heading 0, level, Earth field (20, 0, 45) uT NED,
 * no iron, datasheet-like noise (above), seed 1, 25 C, spin 30 deg/s, tumble 90 deg/s,
 * drive tilt 5 deg at time scale 1, no linear accel/vibration/disruptor/fault. */
void sim_params_defaults(struct sim_params *p);

/* Evaluate the world at t_s. Deterministic: the same params and t give the same state
 * (noise is derived from seed and t, not from call order). */
void sim_world_at(const struct sim_params *p, double t_s, struct sim_world_state *out);

/* The quantities of one chip, for sim_world_parts_at. */
enum sim_world_part {
	SIM_WORLD_ACCEL = 1u,       /* accel_clean_mps2, accel_mps2 */
	SIM_WORLD_MAG = 2u,         /* mag_clean_ut, mag_ut, disruptor_on */
	SIM_WORLD_POSE = 4u,        /* heading_deg, pitch_deg, roll_deg, geo_heading_deg, declination_deg */
	SIM_WORLD_TEMPERATURE = 8u, /* temperature_c */
	SIM_WORLD_ALL = 15u,
};

/* sim_world_at for some parts only: t_s always, the members of the parts not asked for left
 * zero. What it computes is bit for bit what sim_world_at gives (sim_world_at is this with
 * SIM_WORLD_ALL): the simulator latches each chip with its own part, as the chips sample at
 * their own instants, which halves the noise draws and leaves out the other chip's
 * trigonometry; the accelerometer alone (no MAG, no POSE) needs no heading, only the
 * rotation's third row (sim_motion_down_row_at), and a chip's truth angles and temperature
 * are worked out when something asks for them (sim_world_model_complete). */
void sim_world_parts_at(const struct sim_params *p, double t_s, unsigned parts, struct sim_world_state *out);

/* The params with what does not change over time worked out once: the trajectory, the
 * declination of the Earth field and the mag-to-accel misalignment rotation. A simulator
 * that evaluates the world at every conversion keeps one (sim_lsm303 does) instead of
 * repeating that trigonometry per sample; the states are bit for bit those of
 * sim_world_parts_at. p must outlive the model; after p changes, init it again. */
struct sim_world_model {
	const struct sim_params *p;
	struct sim_trajectory trajectory;
	double declination_deg;
	double misalignment[3][3];
};

void sim_world_model_init(struct sim_world_model *m, const struct sim_params *p);
void sim_world_model_parts_at(const struct sim_world_model *m, double t_s, unsigned parts,
			      struct sim_world_state *out);

/* Fill in the POSE and TEMPERATURE members of st that have_parts (the parts st was evaluated
 * with at st->t_s) left out: bit for bit what evaluating them with it would have given. */
void sim_world_model_complete(const struct sim_world_model *m, unsigned have_parts, struct sim_world_state *st);

/* Active bus fault at t (SIM_FAULT_NONE when outside the scheduled window). Times are
 * those of the schedule: fault_after_transfers is sim_lsm303's business and ignored here. */
enum sim_fault sim_world_fault_at(const struct sim_params *p, double t_s);

/* Index of the fault window that has opened last by t: -1 before the first (or with no
 * fault scheduled), 0 for the first, k for the (k+1)-th when fault_period_s > 0. */
long sim_world_fault_window_at(const struct sim_params *p, double t_s);

/* Names for config files and messages ("static", "spin", "tumble", "drive";
 * "lsm303dlhc", "lsm303agr", "foreign"; "none", "nack", "absent", "stuck", "eio",
 * "reset"). _parse is case-insensitive, also takes "dlhc"/"agr", and returns 0 or -EINVAL. */
/* The trajectory part of p, for sim_motion. */
void sim_world_trajectory(const struct sim_params *p, struct sim_trajectory *out);

const char *sim_motion_name(enum sim_motion m);
int sim_motion_parse(const char *name, enum sim_motion *out);
const char *sim_part_name(enum sim_part p);
int sim_part_parse(const char *name, enum sim_part *out);
const char *sim_fault_name(enum sim_fault f);
int sim_fault_parse(const char *name, enum sim_fault *out);

#endif
