/* test_heading_engine: the whole per-sample pipeline against ground truth (frames.h):
 * calibration and mount applied, heading at all headings and tilts to 60 deg, true/grid
 * north, filters, missing samples, flags, counters, and simulator-driven static poses. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"
#include "headingd_heading_t.h"

static const double field_ned_ut[3] = {20.0, 0.0, 45.0};
static const double gravity_ned_mps2[3] = {0.0, 0.0, -STANDARD_GRAVITY_MPS2};

static void ned_to_body_flu(const double ned[3], double h_deg, double p_deg, double r_deg, double flu[3])
{
	double r[3][3];

	mat3_from_euler_zyx(r_deg * RAD_PER_DEG, p_deg * RAD_PER_DEG, h_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, ned, flu);
	flu[1] = -flu[1];
	flu[2] = -flu[2];
}

static void pose_sample(struct sample *s, double t, double h, double p, double r)
{
	memset(s, 0, sizeof(*s));
	s->t_s = t;
	s->has_accel = s->has_mag = true;
	ned_to_body_flu(field_ned_ut, h, p, r, s->mag_ut);
	ned_to_body_flu(gravity_ned_mps2, h, p, r, s->accel_mps2);
}

static void test_reject_bits_match_lcm(void)
{
	CHECK_INT_EQ(HEADING_REJECT_FIELD, HEADINGD_HEADING_T_REJECT_FIELD);
	CHECK_INT_EQ(HEADING_REJECT_DIP, HEADINGD_HEADING_T_REJECT_DIP);
	CHECK_INT_EQ(HEADING_REJECT_GRAVITY, HEADINGD_HEADING_T_REJECT_GRAVITY);
	CHECK_INT_EQ(HEADING_REJECT_RATE, HEADINGD_HEADING_T_REJECT_RATE);
	CHECK_INT_EQ(HEADING_REJECT_DISRUPTOR, HEADINGD_HEADING_T_REJECT_DISRUPTOR);
	CHECK_INT_EQ(HEADING_REJECT_SATURATED, HEADINGD_HEADING_T_REJECT_SATURATED);
	CHECK_INT_EQ(HEADING_REJECT_HOLDOFF, HEADINGD_HEADING_T_REJECT_HOLDOFF);
	CHECK_INT_EQ(HEADING_REJECT_SENSOR, HEADINGD_HEADING_T_REJECT_SENSOR);
	CHECK_INT_EQ(HEADING_REJECT_UNCALIBRATED, HEADINGD_HEADING_T_REJECT_UNCALIBRATED);
	CHECK_INT_EQ(HEADING_REJECT_TILT, HEADINGD_HEADING_T_REJECT_TILT);
	CHECK_INT_EQ(HEADING_REJECT_CALIBRATION, HEADINGD_HEADING_T_REJECT_CALIBRATION);
	CHECK_INT_EQ(HEADING_REJECT_YAW, HEADINGD_HEADING_T_REJECT_YAW);
	CHECK(strcmp(heading_reject_name(0), "field") == 0);
	CHECK(strcmp(heading_reject_name(1), "dip") == 0);
	CHECK(strcmp(heading_reject_name(2), "gravity") == 0);
	CHECK(strcmp(heading_reject_name(3), "rate") == 0);
	CHECK(strcmp(heading_reject_name(4), "disruptor") == 0);
	CHECK(strcmp(heading_reject_name(5), "saturated") == 0);
	CHECK(strcmp(heading_reject_name(6), "holdoff") == 0);
	CHECK(strcmp(heading_reject_name(7), "sensor") == 0);
	CHECK(strcmp(heading_reject_name(8), "uncalibrated") == 0);
	CHECK(strcmp(heading_reject_name(9), "tilt") == 0);
	CHECK(strcmp(heading_reject_name(10), "calibration") == 0);
	CHECK(strcmp(heading_reject_name(11), "yaw") == 0);
	CHECK(strcmp(heading_reject_name(12), "unknown") == 0);
}

/* A calibration with hard/soft iron, accel bias/scale and a mag->accel rotation; the raw
 * readings are generated through its inverse, and a sensor mounted with a remap and a
 * boresight. The engine must give back the body's pose. */
static void test_pipeline_ground_truth(void)
{
	static const double tilts[] = {-60.0, -30.0, 0.0, 30.0, 60.0};
	struct heading_engine_config cfg;
	struct calibration cal;
	struct heading_engine e;
	double w_inv[3][3], wa_inv[3][3], mount_m[3][3];
	double worst_h = 0.0, worst_pr = 0.0, worst_field = 0.0;
	int not_valid = 0;

	calibration_identity(&cal);
	cal.has_mag = true;
	cal.mag.offset[0] = 35.0;
	cal.mag.offset[1] = -60.0;
	cal.mag.offset[2] = 12.0;
	{
		double w[3][3] = {{1.12, 0.05, -0.03}, {0.05, 0.91, 0.04}, {-0.03, 0.04, 1.03}};

		memcpy(cal.mag.matrix, w, sizeof(w));
	}
	mat3_from_euler_zyx(0.3 * RAD_PER_DEG, -0.2 * RAD_PER_DEG, 0.4 * RAD_PER_DEG, cal.mag_alignment);
	cal.field_reference_ut = vec3_norm(field_ned_ut);
	cal.has_accel = true;
	cal.accel.offset[0] = 0.2;
	cal.accel.offset[1] = -0.1;
	cal.accel.offset[2] = 0.3;
	{
		double wa[3][3] = {{1.01, 0.0, 0.0}, {0.0, 0.98, 0.0}, {0.0, 0.0, 1.02}};

		memcpy(cal.accel.matrix, wa, sizeof(wa));
	}
	CHECK_INT_EQ(mat3_invert(cal.mag.matrix, w_inv), 0);
	CHECK_INT_EQ(mat3_invert(cal.accel.matrix, wa_inv), 0);

	heading_engine_config_defaults(&cfg);
	CHECK_INT_EQ(mount_config_parse_remap("-y, x, z", &cfg.mount), 0);
	mount_config_set_boresight_euler_deg(&cfg.mount, 1.0, -2.0, 3.0);
	for (int c = 0; c < 3; c++) {
		double unit[3] = {0.0, 0.0, 0.0}, col[3];

		unit[c] = 1.0;
		mount_apply(&cfg.mount, unit, col);
		for (int r = 0; r < 3; r++)
			mount_m[r][c] = col[r];
	}

	for (int h = 0; h < 360; h += 5)
		for (unsigned ip = 0; ip < 5; ip++)
			for (unsigned ir = 0; ir < 5; ir++) {
				struct sample s;
				struct heading_output o;
				double sensor_m[3], sensor_a[3], tmp[3];

				pose_sample(&s, 0.0, h, tilts[ip], tilts[ir]);
				/* body -> sensor (mount^T) -> raw (A^T, W^-1, + b) */
				mat3_mul_vec_transposed(mount_m, s.mag_ut, sensor_m);
				mat3_mul_vec_transposed(mount_m, s.accel_mps2, sensor_a);
				mat3_mul_vec_transposed(cal.mag_alignment, sensor_m, tmp);
				mat3_mul_vec(w_inv, tmp, tmp);
				vec3_add(tmp, cal.mag.offset, s.mag_ut);
				mat3_mul_vec(wa_inv, sensor_a, tmp);
				vec3_add(tmp, cal.accel.offset, s.accel_mps2);

				heading_engine_init(&e, &cfg, &cal, NULL);
				heading_engine_step(&e, &s, false, &o);
				not_valid += !o.valid || o.reject != 0 || o.age_s != 0.0;
				worst_h = fmax(worst_h, fabs(angle_diff_deg(o.heading_mag_deg, h)));
				worst_pr = fmax(worst_pr, fabs(o.pitch_deg - tilts[ip]));
				worst_pr = fmax(worst_pr, fabs(angle_diff_deg(o.roll_deg, tilts[ir])));
				worst_field = fmax(worst_field, fabs(o.field_ut - vec3_norm(field_ned_ut)));
				CHECK(isnan(o.heading_true_deg) && isnan(o.heading_grid_deg) && isnan(o.declination_deg));
			}
	CHECK_INT_EQ(not_valid, 0);
	CHECK_NEAR(worst_h, 0.0, 1e-6);
	CHECK_NEAR(worst_pr, 0.0, 1e-6);
	CHECK_NEAR(worst_field, 0.0, 1e-9);
}

static void test_true_and_grid(void)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	struct sample s;

	heading_engine_config_defaults(&cfg);
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.declination_deg = -13.9;   /* Nashua, NH in 2026 (issue 3) */
	ref.convergence_deg = 1.2;
	ref.inclination_deg = atan2(45.0, 20.0) * DEG_PER_RAD;
	ref.total_field_ut = vec3_norm(field_ned_ut);
	heading_engine_init(&e, &cfg, NULL, &ref);
	pose_sample(&s, 0.0, 35.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	CHECK_NEAR(o.heading_mag_deg, 35.0, 1e-9);
	CHECK_NEAR(o.heading_true_deg, 21.1, 1e-9);
	CHECK_NEAR(o.heading_grid_deg, 19.9, 1e-9);
	CHECK_NEAR(o.declination_deg, -13.9, 0.0);
	CHECK_NEAR(o.convergence_deg, 1.2, 0.0);
	CHECK(!o.declination_flagged);
	CHECK_NEAR(o.dip_deg, ref.inclination_deg, 1e-9);

	/* wraps below 0 and above 360 (fresh engines: these jumps would trip the rate gate) */
	heading_engine_init(&e, &cfg, NULL, &ref);
	pose_sample(&s, 0.01, 5.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK_NEAR(o.heading_true_deg, 351.1, 1e-9);
	CHECK_NEAR(o.heading_grid_deg, 349.9, 1e-9);
	ref.declination_deg = 20.0;
	ref.convergence_deg = -2.0;
	ref.outside_model_validity = true;
	heading_engine_init(&e, &cfg, NULL, NULL);
	heading_engine_set_reference(&e, &ref);
	pose_sample(&s, 0.02, 350.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK_NEAR(o.heading_true_deg, 10.0, 1e-9);
	CHECK_NEAR(o.heading_grid_deg, 12.0, 1e-9);
	CHECK(o.declination_flagged);

	/* without a location: NaN, never flagged */
	heading_engine_set_reference(&e, NULL);
	pose_sample(&s, 0.03, 350.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	CHECK(isnan(o.heading_true_deg) && isnan(o.heading_grid_deg));
	CHECK(isnan(o.declination_deg) && isnan(o.convergence_deg));
	CHECK(!o.declination_flagged);
}

static void test_filters(void)
{
	struct heading_filter_lowpass f;
	struct heading_filter_smoother sm;
	double in[3] = {1.0, -2.0, 10.0}, zero[3] = {0.0, 0.0, 0.0}, out[3], one_step[3];
	double tau = 1.0 / (2.0 * M_PI * 5.0);

	CHECK_NEAR(heading_filter_lowpass_alpha(5.0, 0.01), 1.0 - exp(-2.0 * M_PI * 0.05), 1e-15);
	CHECK_NEAR(heading_filter_lowpass_alpha(0.0, 0.01), 1.0, 0.0);
	CHECK_NEAR(heading_filter_lowpass_alpha(5.0, 0.0), 0.0, 0.0);

	/* step response of a first-order lag: 1 - 1/e after one time constant */
	heading_filter_lowpass_reset(&f);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.0, zero, out);
	for (int i = 1; i <= 1000; i++)
		heading_filter_lowpass_step(&f, 5.0, 1.0, i * tau / 1000.0, in, out);
	CHECK_NEAR(out[2], 10.0 * (1.0 - exp(-1.0)), 1e-9);
	/* time-step aware: two half steps are one full step */
	heading_filter_lowpass_reset(&f);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.0, zero, out);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.01, in, one_step);
	heading_filter_lowpass_reset(&f);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.0, zero, out);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.005, in, out);
	heading_filter_lowpass_step(&f, 5.0, 1.0, 0.01, in, out);
	for (int i = 0; i < 3; i++)
		CHECK_NEAR(out[i], one_step[i], 1e-12);
	/* a long gap restarts at the new sample */
	heading_filter_lowpass_step(&f, 5.0, 1.0, 5.0, zero, out);
	CHECK_NEAR(out[2], 0.0, 0.0);

	/* smoother across 0/360: 359 and 1 average to 0, not 180 */
	heading_filter_smoother_reset(&sm);
	{
		double h = 0.0, worst = 0.0;

		for (int i = 0; i < 500; i++) {
			h = heading_filter_smoother_step(&sm, 0.5, i * 0.01, i % 2 ? 1.0 : 359.0);
			/* after 6 tau the start-up transient is e^-6 ~ 0.0025 deg; the ripple of
			 * the +-1 deg dither is alpha / (2 - alpha) ~ 0.01 deg */
			if (i > 300)
				worst = fmax(worst, fabs(angle_diff_deg(h, 0.0)));
		}
		CHECK_NEAR(worst, 0.0, 0.02);
		CHECK(h >= 0.0 && h < 360.0);
	}
	/* time constant: 10 -> 20 step reaches 10 + 10 (1 - 1/e) after tau (small angles) */
	heading_filter_smoother_reset(&sm);
	heading_filter_smoother_step(&sm, 0.5, 0.0, 10.0);
	{
		double h = 0.0;

		for (int i = 1; i <= 50; i++)
			h = heading_filter_smoother_step(&sm, 0.5, i * 0.01, 20.0);
		CHECK_NEAR(h, 10.0 + 10.0 * (1.0 - exp(-1.0)), 0.1);
	}
	/* off: passes through */
	CHECK_NEAR(heading_filter_smoother_step(&sm, 0.0, 1.0, 123.0), 123.0, 1e-9);
}

/* The engine's smoother on a heading dithering across north. */
static void test_engine_smoothing_across_north(void)
{
	struct heading_engine_config cfg;
	struct heading_engine e;
	struct heading_output o;
	double worst = 0.0;

	heading_engine_config_defaults(&cfg);
	cfg.heading_smoothing_s = 0.3;
	heading_engine_init(&e, &cfg, NULL, NULL);
	for (int i = 0; i < 300; i++) {
		struct sample s;

		pose_sample(&s, i * 0.01, i % 2 ? 1.0 : 359.0, 0.0, 0.0);
		heading_engine_step(&e, &s, false, &o);
		CHECK(o.valid);
		if (i > 100)
			worst = fmax(worst, fabs(angle_diff_deg(o.heading_mag_deg, 0.0)));
	}
	CHECK_NEAR(worst, 0.0, 0.1);
}

static void test_missing_and_flags(void)
{
	struct heading_engine_config cfg;
	struct heading_engine e;
	struct heading_output o;
	struct sample s;
	struct calibration cal;

	heading_engine_config_defaults(&cfg);
	heading_engine_init(&e, &cfg, NULL, NULL);
	/* before any good heading: NaN, age -1 */
	heading_engine_step_missing(&e, 0.0, &o);
	CHECK(!o.valid);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_SENSOR);
	CHECK(isnan(o.heading_mag_deg));
	CHECK_NEAR(o.age_s, -1.0, 0.0);

	pose_sample(&s, 1.0, 77.0, 10.0, 5.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	heading_engine_step_missing(&e, 1.25, &o);
	CHECK(!o.valid);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_SENSOR);
	CHECK_NEAR(o.heading_mag_deg, 77.0, 1e-9);
	CHECK_NEAR(o.age_s, 0.25, 1e-12);
	CHECK_NEAR(o.t_s, 1.25, 0.0);
	CHECK(isnan(o.pitch_deg) && isnan(o.field_ut));

	/* a sample without its magnetometer half is missing too */
	pose_sample(&s, 1.5, 10.0, 0.0, 0.0);
	s.has_mag = false;
	heading_engine_step(&e, &s, false, &o);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_SENSOR);
	CHECK_NEAR(o.heading_mag_deg, 77.0, 1e-9);
	CHECK_NEAR(o.age_s, 0.5, 1e-12);

	/* a new calibration keeps the last good heading */
	calibration_identity(&cal);
	heading_engine_set_calibration(&e, &cal);
	heading_engine_step_missing(&e, 2.0, &o);
	CHECK_NEAR(o.heading_mag_deg, 77.0, 1e-9);
	/* missing samples start no hold-off: the next real one is trusted */
	pose_sample(&s, 2.01, 78.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	CHECK_NEAR(o.heading_mag_deg, 78.0, 1e-9);

	CHECK_INT_EQ(e.counters.samples, 6);
	CHECK_INT_EQ(e.counters.valid, 2);
	CHECK_INT_EQ(e.counters.rejected[7], 4);

	/* no heading exists with the nose straight up: held, SENSOR (after a gap, so the
	 * accel low-pass restarts at the vertical pose) */
	pose_sample(&s, 4.0, 78.0, 90.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(!o.valid);
	CHECK(o.reject & HEADING_REJECT_SENSOR);
	CHECK_NEAR(o.heading_mag_deg, 78.0, 1e-9);

	/* require_calibration without one: heading computed but flagged */
	cfg.require_calibration = true;
	heading_engine_init(&e, &cfg, NULL, NULL);
	pose_sample(&s, 0.0, 200.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(!o.valid);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_UNCALIBRATED);
	CHECK_NEAR(o.heading_mag_deg, 200.0, 1e-9);
	cal.has_mag = true;
	heading_engine_set_calibration(&e, &cal);
	pose_sample(&s, 0.01, 200.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	CHECK_INT_EQ(o.reject, 0);

	/* a refused stored calibration flags every heading, require or not, until cleared */
	cfg.require_calibration = false;
	heading_engine_init(&e, &cfg, NULL, NULL);
	heading_engine_set_calibration_refused(&e, true);
	pose_sample(&s, 0.0, 200.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(!o.valid);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_CALIBRATION);
	CHECK_NEAR(o.heading_mag_deg, 200.0, 1e-9);
	CHECK_INT_EQ(e.counters.rejected[10], 1);
	heading_engine_set_calibration_refused(&e, false);
	pose_sample(&s, 0.01, 200.0, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK(o.valid);
	CHECK_INT_EQ(o.reject, 0);
}

/* Static poses from the simulator (36 headings x tilts to 30 deg, noise on, clean
 * calibration): the 1-s mean heading must sit on the truth within what the noise allows. */
static void test_sim_static_poses(void)
{
	static const double tilts[][2] = {{0, 0}, {30, 0}, {0, 30}, {-30, 0}, {0, -30}, {20, -20}, {-15, 25}};
	const int n = 100;   /* 1 s at 100 Hz */
	struct sim_params p;
	double sum_sq = 0.0, worst = 0.0, tol, sigma_sample, sigma_mean;
	int poses = 0, invalid = 0;
	struct heading_reference ref;

	sim_params_defaults(&p);
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = vec3_norm(p.earth_field_ned_ut);
	ref.inclination_deg = atan2(p.earth_field_ned_ut[2], hypot(p.earth_field_ned_ut[0], p.earth_field_ned_ut[1])) *
			      DEG_PER_RAD;
	/* Per-sample heading noise: isotropic field noise stays isotropic under any tilt, so
	 * its horizontal part across the horizontal field gives sigma_m / H; the accel noise
	 * is a tilt error that reaches heading times tan(inclination). The low-pass has DC
	 * gain 1, so the 1-s mean still averages n samples of each. */
	{
		double h_ut = hypot(p.earth_field_ned_ut[0], p.earth_field_ned_ut[1]);
		double mag_part = p.mag_noise_ut / h_ut;
		double acc_part = p.accel_noise_mps2 / STANDARD_GRAVITY_MPS2 * tan(ref.inclination_deg * RAD_PER_DEG);

		sigma_sample = hypot(mag_part, acc_part) * DEG_PER_RAD;
	}
	sigma_mean = sigma_sample / sqrt((double)n);
	/* 252 poses: 4.5 sigma leaves a ~2e-3 chance of a false failure in total */
	tol = 4.5 * sigma_mean;

	for (int hi = 0; hi < 36; hi++)
		for (unsigned ti = 0; ti < sizeof(tilts) / sizeof(tilts[0]); ti++) {
			struct heading_engine_config cfg;
			struct heading_engine e;
			double se = 0.0, ce = 0.0, mean_err, truth = 0.0;

			p.motion = SIM_MOTION_STATIC;
			p.heading_deg = hi * 10.0 + 3.0;
			p.pitch_deg = tilts[ti][0];
			p.roll_deg = tilts[ti][1];
			p.seed = (uint64_t)(hi * 100 + ti + 1);
			heading_engine_config_defaults(&cfg);
			heading_engine_init(&e, &cfg, NULL, &ref);
			for (int i = 0; i < n; i++) {
				struct sim_world_state w;
				struct sample s;
				struct heading_output o;

				sim_world_at(&p, i * 0.01, &w);
				memset(&s, 0, sizeof(s));
				s.t_s = w.t_s;
				s.has_accel = s.has_mag = true;
				memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
				memcpy(s.mag_ut, w.mag_ut, sizeof(s.mag_ut));
				heading_engine_step(&e, &s, w.disruptor_on, &o);
				truth = w.heading_deg;
				if (!o.valid) {
					invalid++;
					continue;
				}
				se += sin((o.heading_mag_deg - w.heading_deg) * RAD_PER_DEG);
				ce += cos((o.heading_mag_deg - w.heading_deg) * RAD_PER_DEG);
			}
			mean_err = atan2(se, ce) * DEG_PER_RAD;
			CHECK_MSG(fabs(mean_err) <= tol, "pose h %.0f p %.0f r %.0f (truth %.2f): mean error %.3f > %.3f",
				  p.heading_deg, p.pitch_deg, p.roll_deg, truth, mean_err, tol);
			sum_sq += mean_err * mean_err;
			worst = fmax(worst, fabs(mean_err));
			poses++;
		}
	printf("sim static poses: %d, mean-error RMS %.3f deg (noise predicts %.3f), max %.3f deg "
	       "(tolerance %.3f = 4.5 sigma), %d invalid samples\n",
	       poses, sqrt(sum_sq / poses), sigma_mean, worst, tol, invalid);
	/* The RMS over 252 poses must match the noise prediction (to ~10 %): larger means a
	 * systematic error, much smaller means the noise never reached the engine. */
	CHECK_NEAR(sqrt(sum_sq / poses), sigma_mean, 0.25 * sigma_mean);
	CHECK(invalid <= poses * n / 100);
}

int main(void)
{
	test_reject_bits_match_lcm();
	test_pipeline_ground_truth();
	test_true_and_grid();
	test_filters();
	test_engine_smoothing_across_north();
	test_missing_and_flags();
	test_sim_static_poses();
	return check_exit();
}
