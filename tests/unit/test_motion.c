/* test_motion: the robot's odometry taken out of the accelerometer (motion.h) and, inside
 * the heading engine, against ground truth: a level robot driving with a changing speed and
 * turning, noise-free, so that every heading error is the acceleration's. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/motion.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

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
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.0, 2.0, 30.0, NAN }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 1.05, 0.25, a) == 0);
	CHECK_NEAR(a[0], 0.0, 1e-12);
	/* a left turn (counterclockwise) at 2 m/s and 30 deg/s: 1.047 m/s^2 toward +y (left) */
	CHECK_NEAR(a[1], 2.0 * 30.0 * M_PI / 180.0, 1e-12);
	CHECK_NEAR(a[2], 0.0, 1e-12);

	/* 2.0 -> 2.5 m/s in 0.1 s: 5 m/s^2 forward; a right turn accelerates toward -y */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.1, 2.5, -10.0, NAN }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 1.1, 0.25, a) == 0);
	CHECK_NEAR(a[0], 5.0, 1e-9);
	CHECK_NEAR(a[1], -2.5 * 10.0 * M_PI / 180.0, 1e-12);

	/* stale, or from the future: nothing */
	CHECK(motion_state_body_accel(&m, 1.1 + 0.26, 0.25, a) == -1);
	CHECK(a[0] == 0.0 && a[1] == 0.0);
	CHECK(motion_state_body_accel(&m, 1.0, 0.25, a) == -1);

	/* refused: time backwards, non-finite speed; the state stays */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.05, 3.0, 0.0, NAN }, 0.0) == -1);
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, NAN, 0.0, NAN }, 0.0) == -1);
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, 1.0, INFINITY, NAN }, 0.0) == -1);
	CHECK_INT_EQ(m.refused, 3);
	CHECK_INT_EQ(m.reports, 2);
	CHECK(motion_state_body_accel(&m, 1.15, 0.25, a) == 0);
	CHECK_NEAR(a[0], 5.0, 1e-9);

	/* unknown yaw rate: forward acceleration only */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.2, 2.6, NAN, NAN }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 1.2, 0.25, a) == 0);
	CHECK_NEAR(a[0], 1.0, 1e-9);
	CHECK_NEAR(a[1], 0.0, 1e-12);

	/* a report 1 ms after the last is not differenced with it alone (that would divide noise
	 * by 0.001): the fit keeps the one before, so the three span 0.101 s; least squares
	 * over (1.1, 2.5), (1.2, 2.6), (1.201, 2.7) */
	CHECK(motion_state_update(&m, &(struct motion_input){ 1.201, 2.7, NAN, NAN }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 1.201, 0.25, a) == 0);
	{
		const double t[3] = { 1.1, 1.2, 1.201 }, v[3] = { 2.5, 2.6, 2.7 };
		double mt = (t[0] + t[1] + t[2]) / 3.0, mv = (v[0] + v[1] + v[2]) / 3.0, stt = 0.0, stv = 0.0;

		for (int i = 0; i < 3; i++) {
			stt += (t[i] - mt) * (t[i] - mt);
			stv += (t[i] - mt) * (v[i] - mv);
		}
		CHECK_NEAR(a[0], stv / stt, 1e-9);
	}
	/* ...and a gap of over 0.5 s is not either: the robot may have done anything */
	CHECK(motion_state_update(&m, &(struct motion_input){ 2.0, 0.0, NAN, NAN }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 2.0, 0.25, a) == 0);
	CHECK_NEAR(a[0], 0.0, 1e-12);
}

/* Delivery jitter: the robot measured every 20 ms, the reports arrived 5-35 ms apart. With
 * its timestamps dv/dt is exact; by arrival times alone it would be off by up to 4x. The
 * age still runs from the arrival. */
static void test_sender_clock(void)
{
	static const double arrive[] = { 0.000, 0.035, 0.040, 0.075, 0.080 };
	struct motion_state m;
	double a[3];

	motion_state_reset(&m);
	for (int i = 0; i < 5; i++) {
		/* 1 m/s^2: speed 0.02 m/s higher each 20 ms; sender clock 1000 s ahead of ours */
		CHECK(motion_state_update(&m, &(struct motion_input){ arrive[i], 1.0 + 0.02 * i, NAN,
								       1000.0 + 0.02 * i }, 0.0) == 0);
		if (i > 0) {
			CHECK(motion_state_body_accel(&m, arrive[i], 0.25, a) == 0);
			CHECK_NEAR(a[0], 1.0, 1e-9);
		}
	}
	CHECK(motion_state_body_accel(&m, 0.080 + 0.25, 0.25, a) == 0);
	CHECK(motion_state_body_accel(&m, 0.080 + 0.26, 0.25, a) == -1);
	/* a report whose sender time repeats (a duplicate) is not differenced by 0 */
	CHECK(motion_state_update(&m, &(struct motion_input){ 0.1, 5.0, NAN, 1000.08 }, 0.0) == 0);
	CHECK(motion_state_body_accel(&m, 0.1, 0.25, a) == 0);
	CHECK_NEAR(a[0], 1.0, 1e-9);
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
	double raw_rms_deg, raw_max_deg; /* every sample's own heading, ungated, uncorrected */
	long valid, total;
	unsigned long corrected;
};

/* Encoder quantisation as uniform noise of this standard deviation on every reported speed
 * (deterministic: xorshift). */
static double speed_noise(double sigma_mps)
{
	static unsigned long long state = 88172645463325252ull;

	state ^= state << 13;
	state ^= state >> 7;
	state ^= state << 17;
	return sigma_mps * sqrt(12.0) * ((double)(state >> 11) / 9007199254740992.0 - 0.5);
}

/* report_hz 0: no odometry. Errors scored from 2 s on (the low-pass settles). */
static void drive_run_noisy(double report_hz, double window_s, double noise_mps, struct drive_result *r)
{
	struct heading_engine_config cfg;
	struct heading_engine e;
	struct heading_output o;
	struct sample s;
	double sum2 = 0.0, raw2 = 0.0, next_report_s = 0.0;
	struct heading_filter_lowpass raw_lowpass;

	memset(r, 0, sizeof(*r));
	heading_filter_lowpass_reset(&raw_lowpass);
	heading_engine_config_defaults(&cfg);
	cfg.motion_accel_window_s = window_s;
	/* the correction's error, not what the yaw gate holds of it (it gates the worst of a
	 * plain difference of noisy speeds: test_gate_odometry) */
	cfg.yaw_gate.enabled = false;
	heading_engine_init(&e, &cfg, NULL, NULL);
	for (int i = 0; i < 20 * (int)RATE_HZ; i++) {
		double t = i * DT_S, truth = drive_sample(t, &s), err;

		if (report_hz > 0.0 && t + 1e-9 >= next_report_s) {
			CHECK(heading_engine_set_motion(&e, &(struct motion_input){ t, drive_speed_mps(t) + speed_noise(noise_mps),
										    DRIVE_YAW_RATE_DPS, t }) == 0);
			next_report_s += 1.0 / report_hz;
		}
		heading_engine_step(&e, &s, false, &o);
		{
			/* what the acceleration does to the heading: the engine's low-pass of the raw
			 * accel, tilt-compensated, no odometry, no gate */
			double a[3];
			struct tilt_solution raw;

			heading_filter_lowpass_step(&raw_lowpass, cfg.accel_lowpass_hz, 1.0, t, s.accel_mps2, a);
			if (t >= 2.0 && tilt_compensate(s.mag_ut, a, &raw) == 0) {
				err = fabs(angle_diff_deg(raw.heading_deg, truth));
				raw2 += err * err;
				r->raw_max_deg = fmax(r->raw_max_deg, err);
			}
		}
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
	r->raw_rms_deg = r->total ? sqrt(raw2 / (double)r->total) : NAN;
	r->corrected = e.counters.motion_corrected;
}

static void drive_run(double report_hz, struct drive_result *r)
{
	drive_run_noisy(report_hz, 0.0, 0.0, r);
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
	/* without it the acceleration moves the heading by up to 7 deg, and the gates hold most
	 * samples (the centripetal part tilts the vertical toward the north now and then; the
	 * shift detector sees the dip it turns, gate_shift.h); what they pass is off by up to 5 deg */
	printf("without odometry, every sample's own heading: RMS %.2f max %.2f deg\n", none.raw_rms_deg,
	       none.raw_max_deg);
	CHECK(none.raw_max_deg > 5.0);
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
	CHECK(heading_engine_set_motion(&e, &(struct motion_input){ 0.0, 1.0, 0.0, NAN }) == 0);
	for (int i = 0; i <= 100; i++) {
		drive_sample(i * DT_S, &s);
		heading_engine_step(&e, &s, false, &o);
	}
	CHECK_INT_EQ(e.counters.motion_corrected, 26); /* t = 0.00 .. 0.25 */
}

/* Encoder noise on 50 Hz reports (3 mm/s: a 0.2 mm count read every 20 ms; 10 mm/s: a
 * coarse one), for windows 0-0.2 s; the table is printed. A plain difference (window 0)
 * turns 10 mm/s of noise into more heading error than no odometry at all; the default
 * window keeps every case well under it. */
static void test_window_noise(void)
{
	static const double windows[] = { 0.0, 0.05, 0.1, 0.2 }, noises[] = { 0.0, 0.003, 0.01 };
	struct heading_engine_config defaults;
	struct drive_result r, none;

	heading_engine_config_defaults(&defaults);
	CHECK_NEAR(defaults.motion_accel_window_s, 0.05, 1e-12);
	drive_run(0.0, &none);
	for (unsigned w = 0; w < 4; w++)
		for (unsigned k = 0; k < 3; k++) {
			drive_run_noisy(50.0, windows[w], noises[k], &r);
			printf("window %.2f s, speed noise %.3f m/s: heading error RMS %.3f max %.3f deg\n", windows[w],
			       noises[k], r.rms_deg, r.max_deg);
			if (windows[w] == 0.05 && noises[k] <= 0.003)
				CHECK(r.valid == r.total);
			if (windows[w] == 0.0 && noises[k] == 0.01)
				CHECK(r.max_deg > none.max_deg);
			/* against what the acceleration does without odometry (the gates' verdicts
			 * aside: without it they publish 7 % of these samples) */
			if (windows[w] == 0.05) {
				CHECK(r.rms_deg < none.raw_rms_deg / 3.0);
				CHECK(r.max_deg < 0.7 * none.raw_max_deg);
			}
			if (windows[w] == 0.05 && noises[k] == 0.003)
				CHECK(r.rms_deg < 0.5 && r.max_deg < 2.0);
		}
}

int main(void)
{
	test_state();
	test_sender_clock();
	test_engine_drive();
	test_window_noise();
	test_engine_stale();
	return check_exit();
}
