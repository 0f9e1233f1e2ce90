/* motion_input: one odometry report as the robot sends it, the input of the engine's motion
 * correction (motion.h). Part of the engine's public face: the LCM receiver (publish/lcm)
 * builds these without knowing the engine. Data only. */
#ifndef HEADINGD_MOTION_INPUT_H
#define HEADINGD_MOTION_INPUT_H

/* One odometry report. t_s: when it arrived, on the samples' clock (its age is judged by
 * it). sent_s: when the robot measured it, on the robot's own clock (any epoch), for the
 * differences between reports, so that delivery jitter does not enter dv/dt; NaN when
 * unknown (the arrival times are differenced instead). yaw_rate_dps NaN: unknown (no
 * centripetal correction). */
struct motion_input {
	double t_s;
	double speed_mps;
	double yaw_rate_dps;
	double sent_s;
};

#endif
