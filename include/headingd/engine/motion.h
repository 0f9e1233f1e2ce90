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
 * dv/dt is the least-squares slope of the speeds reported over the last window_s (on
 * the robot's clock when it stamps them): wheel encoders quantise speed, and a plain
 * difference of two reports 20 ms apart turns 3 mm/s of that noise into ~0.2 m/s^2, more
 * tilt error than it removes (test_motion). The window trades that noise for lag (half the
 * window). Pure: the state lives in the caller's struct; times are the caller's monotonic
 * seconds. */
#ifndef HEADINGD_MOTION_H
#define HEADINGD_MOTION_H

#include <stdbool.h>

#include "headingd/engine/motion_input.h"

#define MOTION_HISTORY 64

struct motion_state {
	bool have;                 /* at least one report */
	struct motion_input last;  /* the newest accepted report */
	double last_arrival_s;     /* of the newest accepted report: the age runs from it */
	bool have_accel;           /* a slope exists */
	double forward_accel_mps2; /* dv/dt over the window */
	/* the reports in the window: (time on the robot's clock, or arrival, speed) */
	unsigned history_count;
	double history_t_s[MOTION_HISTORY];
	double history_speed_mps[MOTION_HISTORY];
	bool history_sender_clock; /* the times above are sent_s */
	unsigned long reports;     /* accepted reports */
	unsigned long refused;     /* non-finite speed or time going backwards */
};

/* Two reports further apart than this are not differenced (the robot may have done anything
 * in between): the window starts again. A slope needs its reports to span at least the
 * minimum, so that a burst does not divide encoder noise by a tiny dt. */
#define MOTION_DIFF_MAX_GAP_S 0.5
#define MOTION_DIFF_MIN_GAP_S 0.005

void motion_state_reset(struct motion_state *m);

/* Take one report; window_s: of the dv/dt fit (0 = the two newest reports at least
 * MOTION_DIFF_MIN_GAP_S apart). Returns 0, or -1 (counted in refused, state unchanged) for a
 * non-finite speed or time, or an arrival before the last report's. */
int motion_state_update(struct motion_state *m, const struct motion_input *in, double window_s);

/* The body-frame (FLU) linear acceleration at t_s, m/s^2, from the last report if it is no
 * older than max_age_s (and not from the future). Returns 0, or -1 with accel zeroed when
 * there is no fresh report: the caller then corrects nothing. */
int motion_state_body_accel(const struct motion_state *m, double t_s, double max_age_s, double accel_mps2[3]);

/* The last report's yaw rate (counterclockwise, deg/s) at t_s if it is fresh as above; NaN
 * otherwise, or when the report had none. */
double motion_state_yaw_rate_dps(const struct motion_state *m, double t_s, double max_age_s);

#endif
