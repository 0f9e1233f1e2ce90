/* test_motion: the robot's odometry taken out of the accelerometer (motion.h) and, inside
 * the heading engine, against ground truth: a level robot driving with a changing speed and
 * turning, noise-free, so that every heading error is the acceleration's. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/heading_engine.h"
#include "headingd/motion.h"
#include "headingd/vec3.h"

#define RATE_HZ 100.0
#define DT_S (1.0 / RATE_HZ)

static void test_state(void)
{
	struct motion_state m;
	double a[3];

	motion_state_reset(&m);
	CHECK(motion_state_body_accel(&m, 0.0, 1.0, a) == -1);
	CHECK(a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0);

	/* one report: no forward acceleration yet, the centripetal one already */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.0, 2.0, 30.0 }) == 0);
	CHECK(motion_state_body_accel(&m, 1.05, 0.25, a) == 0);
	CHECK_NEAR(a[0], 0.0, 1e-12);
	/* a left turn (counterclockwise) at 2 m/s and 30 deg/s: 1.047 m/s^2 toward +y (left) */
	CHECK_NEAR(a[1], 2.0 * 30.0 * M_PI / 180.0, 1e-12);
	CHECK_NEAR(a[2], 0.0, 1e-12);

	/* 2.0 -> 2.5 m/s in 0.1 s: 5 m/s^2 forward; a right turn accelerates toward -y */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.1, 2.5, -10.0 }) == 0);
	CHECK(motion_state_body_accel(&m, 1.1, 0.25, a) == 0);
	CHECK_NEAR(a[0], 5.0, 1e-9);
	CHECK_NEAR(a[1], -2.5 * 10.0 * M_PI / 180.0, 1e-12);

	/* stale, or from the future: nothing */
	CHECK(motion_state_body_accel(&m, 1.1 + 0.26, 0.25, a) == -1);
	CHECK(a[0] == 0.0 && a[1] == 0.0);
	CHECK(motion_state_body_accel(&m, 1.0, 0.25, a) == -1);

	/* refused: time backwards, non-finite speed; the state stays */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.05, 3.0, 0.0 }) == -1);
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, NAN, 0.0 }) == -1);
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, 1.0, INFINITY }) == -1);
	CHECK_INT_EQ(m.refused, 3);
	CHECK_INT_EQ(m.reports, 2);
	CHECK(motion_state_body_accel(&m, 1.15, 0.25, a) == 0);
	CHECK_NEAR(a[0], 5.0, 1e-9);

	/* unknown yaw rate: forward acceleration only */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, 2.6, NAN }) == 0);
	CHECK(motion_state_body_accel(&m, 1.2, 0.25, a) == 0);
	CHECK_NEAR(a[0], 1.0, 1e-9);
	CHECK_NEAR(a[1], 0.0, 1e-12);

	/* a burst 1 ms apart is not differenced (it would divide noise by 0.001)... */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.201, 2.7, NAN }) == 0);
	CHECK(motion_state_body_accel(&m, 1.201, 0.25, a) == 0);
	CHECK_NEAR(a[0], 1.0, 1e-9);
	/* ...and a gap of over 0.5 s is not either: the robot may have done anything */
	CHECK(motion_state_update(&m, &(struct motion_input){ 2.0, 0.0, NAN }) == 0);
	CHECK(motion_state_body_accel(&m, 2.0, 0.25, a) == 0);
	CHECK_NEAR(a[0], 0.0, 1e-12);
}

/* A level robot at Nashua-like inclination (66 deg), speed 1 m/s +- 0.5 m/s^2 at 0.5 Hz,
 * turning left at 15 deg/s: heading (clockwise) falls at 15 deg/s, the body accelerates by
 * (dv/dt, v * yaw rate, 0). Noise-free FLU vectors; the truth is the heading itself. */
static const double field_ned_ut[3] = {20.0, 0.0, 45.0};
#define DRIVE_YAW_RATE_DPS 15.0
#define DRIVE_ACCEL_MPS2 0.5
#define DRIVE_HZ 0.5

static double drive_speed_mps(double t_s)
{
	double w = 2.0 * M_PI * DRIVE_HZ;

	return 1.0 + DRIVE_ACCEL_MPS2 / w * (1.0 - cos(w * t_s));
}

static double drive_sample(double t_s, struct sample *s)
{
	double psi_deg = angle_wrap_360_deg(90.0 - DRIVE_YAW_RATE_DPS * t_s), psi = psi_deg * RAD_PER_DEG;
	double w = 2.0 * M_PI * DRIVE_HZ;
	double a_fwd = DRIVE_ACCEL_MPS2 * sin(w * t_s);
	double a_left = drive_speed_mps(t_s) * DRIVE_YAW_RATE_DPS * RAD_PER_DEG;

	memset(s, 0, sizeof(*s));
	s->t_s = t_s;
	s->has_accel = s->has_mag = true;
	s->accel_mps2[0] = a_fwd;
	s->accel_mps2[1] = a_left;
	s->accel_mps2[2] = STANDARD_GRAVITY_MPS2;
	s->mag_ut[0] = field_ned_ut[0] * cos(psi);
	s->mag_ut[1] = field_ned_ut[0] * sin(psi);
	s->mag_ut[2] = -field_ned_ut[2];
	return psi_deg;
}

struct drive_result {
	double rms_deg, max_deg;
	long valid, total;
	unsigned long corrected;
};

/* report_hz 0: no odometry. Errors scored from 2 s on (the low-pass settles). */
static void drive_run(double report_hz, struct drive_result *r)
{
	struct heading_engine e;
	struct heading_output o;
	struct sample s;
	double sum2 = 0.0, next_report_s = 0.0;

	memset(r, 0, sizeof(*r));
	heading_engine_init(&e, NULL, NULL, NULL);
	for (int i = 0; i < 20 * (int)RATE_HZ; i++) {
		double t = i * DT_S, truth = drive_sample(t, &s), err;

		if (report_hz > 0.0 && t + 1e-9 >= next_report_s) {
			CHECK(heading_engine_set_motion(&e, &(struct motion_input){ t, drive_speed_mps(t),
										    DRIVE_YAW_RATE_DPS }) == 0);
			next_report_s += 1.0 / report_hz;
		}
		heading_engine_step(&e, &s, false, &o);
		if (t < 2.0)
			continue;
		r->total++;
		if (!o.valid)
			continue;
		r->valid++;
		err = fabs(angle_diff_deg(o.heading_mag_deg, truth));
		sum2 += err * err;
		r->max_deg = fmax(r->max_deg, err);
	}
	r->rms_deg = r->valid ? sqrt(sum2 / (double)r->valid) : NAN;
	r->corrected = e.counters.motion_corrected;
}

static void test_engine_drive(void)
{
	struct drive_result none, r20, r50;

	drive_run(0.0, &none);
	drive_run(20.0, &r20);
	drive_run(50.0, &r50);
	printf("driving, 0.5 m/s^2 fore-aft + 0.26 m/s^2 centripetal: heading error without odometry "
	       "RMS %.2f max %.2f deg (%ld/%ld valid); odometry at 20 Hz RMS %.3f max %.3f; at 50 Hz RMS %.3f max %.3f\n",
	       none.rms_deg, none.max_deg, none.valid, none.total, r20.rms_deg, r20.max_deg, r50.rms_deg,
	       r50.max_deg);
	/* without it the local dip gate holds most samples (the centripetal part tilts the
	 * vertical toward the north now and then), and what it passes is off by up to 7 deg */
	CHECK(none.max_deg > 5.0);
	CHECK(none.valid < none.total / 2);
	/* with it every sample is valid, and the error left is the lag of dv/dt: a difference
	 * of two reports, held until the next, is one report interval late; 0.05 s of a
	 * 1.6 m/s^3 jerk is 0.08 m/s^2, 0.46 deg of tilt, ~1 deg of heading here */
	CHECK(r20.valid == r20.total);
	CHECK(r50.valid == r50.total);
	CHECK(r20.rms_deg < 0.5);
	CHECK(r20.max_deg < 1.2);
	CHECK(r50.rms_deg < 0.2);
	CHECK(r50.max_deg < 0.4);
	CHECK_INT_EQ(r20.corrected, 20 * (long)RATE_HZ);
	CHECK(none.corrected == 0);
}

/* Odometry that stops: the correction stops motion_max_age_s later, not at once and not
 * never (stale speeds would tilt the vertical as wrongly as no correction). */
static void test_engine_stale(void)
{
	struct heading_engine e;
	struct heading_output o;
	struct sample s;

	heading_engine_init(&e, NULL, NULL, NULL);
	CHECK_NEAR(e.config.motion_max_age_s, 0.25, 1e-12);
	CHECK(heading_engine_set_motion(&e, &(struct motion_input){ 0.0, 1.0, 0.0 }) == 0);
	for (int i = 0; i <= 100; i++) {
		drive_sample(i * DT_S, &s);
		heading_engine_step(&e, &s, false, &o);
	}
	CHECK_INT_EQ(e.counters.motion_corrected, 26); /* t = 0.00 .. 0.25 */
}

int main(void)
{
	test_state();
	test_engine_drive();
	test_engine_stale();
	return check_exit();
}
