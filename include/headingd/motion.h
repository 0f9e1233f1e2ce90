/* motion: the robot's own linear acceleration, from its odometry, for the heading engine to
 * take out of the accelerometer before the tilt compensation.
 *
 * A ground robot accelerates along its forward axis (dv/dt) and, turning, toward the inside
 * of the turn (v times the yaw rate). Both tilt the apparent vertical by atan(a / g) (0.5
 * m/s^2: 2.9 deg) without changing |a| noticeably, and facing east or west that is up to
 * tan(inclination) times as much heading error; at one instant the accelerometer and the
 * magnetometer cannot tell it from a real tilt (bench_gates). The robot's wheels can.
 *
 * Body frame FLU (frames.h): acceleration = (dv/dt, v * yaw_rate, 0), yaw rate
 * counterclockwise seen from above positive, so a left turn accelerates toward +y (left).
 * dv/dt is the difference of consecutive speeds over their arrival times. Pure: the state
 * lives in the caller's struct; times are the caller's monotonic seconds. */
#ifndef HEADINGD_MOTION_H
#define HEADINGD_MOTION_H

#include <stdbool.h>

/* One odometry report. yaw_rate_dps NaN: unknown (no centripetal correction). */
struct motion_input {
	double t_s;
	double speed_mps;
	double yaw_rate_dps;
};

struct motion_state {
	bool have;                 /* at least one report */
	struct motion_input last;
	bool have_accel;           /* two reports close enough to difference */
	double forward_accel_mps2; /* dv/dt between the last two reports */
	unsigned long reports;     /* accepted reports */
	unsigned long refused;     /* non-finite speed or time going backwards */
};

/* Two reports further apart than this are not differenced (the robot may have done anything
 * in between); closer than the minimum, the later one replaces the earlier one's speed only
 * after the minimum has passed, so that a burst does not divide noise by a tiny dt. */
#define MOTION_DIFF_MAX_GAP_S 0.5
#define MOTION_DIFF_MIN_GAP_S 0.005

void motion_state_reset(struct motion_state *m);

/* Take one report. Returns 0, or -1 (counted in refused, state unchanged) for a non-finite
 * speed or time, or a time before the last report's. */
int motion_state_update(struct motion_state *m, const struct motion_input *in);

/* The body-frame (FLU) linear acceleration at t_s, m/s^2, from the last report if it is no
 * older than max_age_s (and not from the future). Returns 0, or -1 with accel zeroed when
 * there is no fresh report: the caller then corrects nothing. */
int motion_state_body_accel(const struct motion_state *m, double t_s, double max_age_s, double accel_mps2[3]);

#endif
