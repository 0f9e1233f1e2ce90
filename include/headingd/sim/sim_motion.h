/* sim_motion: body orientation trajectories of the simulated sensor, as pure functions
 * of time (conventions: frames.h; the rotation is body FRD -> NED).
 *
 * STATIC  heading/pitch/roll fixed at the configured pose.
 * SPIN    heading = heading_deg + spin_rate_dps * t; pitch and roll fixed.
 * TUMBLE  R = Rz(heading_deg + k_h w t) * Ry(k_c w t) * Rz(w t), w = tumble_rate_dps:
 *         a fast roll about the body z axis, a slow roll of that axis about y and a
 *         slow yaw, at incommensurate rates (k_c, k_h irrational). The direction of
 *         gravity in the body frame spirals pole to pole, covering the whole sphere in
 *         sim_motion_tumble_period_s (60 s at the default 90 deg/s), while heading
 *         sweeps all of [0, 360). It never exactly repeats.
 * DRIVE   a ground robot: heading wanders (a sum of slow incommensurate turns, up to
 *         ~30 deg/s), pitch and roll are sums of sinusoids bounded by drive_tilt_deg
 *         (the configured pitch_deg/roll_deg are ignored); drive_time_scale k runs the
 *         same path k times faster (turns up to ~30 k deg/s: a test that must see a turn
 *         of headings in less wall time). */
#ifndef HEADINGD_SIM_MOTION_H
#define HEADINGD_SIM_MOTION_H

enum sim_motion {
	SIM_MOTION_STATIC,  /* fixed heading/pitch/roll */
	SIM_MOTION_SPIN,    /* yaw at spin_rate_dps about the vertical, fixed pitch/roll */
	SIM_MOTION_TUMBLE,  /* slow rotation covering the whole sphere of orientations */
	SIM_MOTION_DRIVE,   /* ground robot: wandering heading, small tilts (<= drive_tilt_deg) */
};

/* DRIVE's heading rate is a sum of this many slow turns. */
#define SIM_MOTION_DRIVE_TURNS 3

/* What a trajectory needs of the world's parameters (sim_world_trajectory fills it). */
struct sim_trajectory {
	enum sim_motion motion;
	double heading_deg, pitch_deg, roll_deg; /* static pose / starting pose */
	double spin_rate_dps;                    /* SPIN: yaw rate */
	double tumble_rate_dps;                  /* TUMBLE: rate of the fast roll */
	double drive_tilt_deg;                   /* DRIVE: max tilt */
	double drive_time_scale;                 /* DRIVE: how much faster than the default path */
	/* Worked out by sim_motion_prepare (sim_world_trajectory calls it), not set by hand:
	 * the cosines of the DRIVE heading harmonics' phases, the same at every t. */
	double drive_turn_cos_phase[SIM_MOTION_DRIVE_TURNS];
};

struct sim_pose {
	double r_ned_from_frd[3][3];
	/* ZYX Euler angles of r_ned_from_frd, radians: heading of the body x axis from the
	 * world's (geographic) north in (-pi, pi], pitch in [-pi/2, pi/2], roll in (-pi, pi]. */
	double heading_rad, pitch_rad, roll_rad;
};

/* Fill in what p's motion computes once (drive_turn_cos_phase) from its other members. */
void sim_motion_prepare(struct sim_trajectory *p);

void sim_motion_pose_at(const struct sim_trajectory *p, double t_s, struct sim_pose *out);

/* sim_motion_pose_at's matrix alone, without the angles (an asin and two atan2). */
void sim_motion_rotation_at(const struct sim_trajectory *p, double t_s, double r_ned_from_frd[3][3]);

/* The matrix's third row alone (the body axes' down components: what gravity in the body
 * needs), bit for bit the matrix's, without the heading's trigonometry; 0, or -1 for TUMBLE,
 * whose row needs the whole product (call sim_motion_rotation_at). */
int sim_motion_down_row_at(const struct sim_trajectory *p, double t_s, double row[3]);

/* Time in which TUMBLE visits the whole sphere of gravity directions (infinity when the
 * rate is 0). */
double sim_motion_tumble_period_s(const struct sim_trajectory *p);

#endif
