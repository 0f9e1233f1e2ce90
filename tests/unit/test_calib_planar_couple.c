/* test_calib_planar_couple: the horizontal field's coupling into the vertical, fitted from a
 * level turn, against the simulator's true soft-iron matrix.
 *
 * The board is bench_availability's: 47 uT of hard iron, a full symmetric soft iron whose z
 * row takes 0.03 of x and 0.05 of y, a small mag-to-accel misalignment; 0.3 uT noise. It
 * turns level on the spot (20 deg/s, two circles, 50 Hz) and `calibrate --method planar`'s
 * pipeline runs with the site's field and inclination. Ground truth: with T = S R_mis (raw =
 * T B + h, B in the accelerometer frame) the calibrated horizontal field is U B_h, U the
 * rotation of T's horizontal block (its polar factor: the planar fit's W is symmetric), so the
 * vertical reads T_zh U' c_h more than it should: that is the coupling to find.
 *   - the coupling within 0.003 of T_zh U' at 42 uT/-13, 51 uT/+66 and 25 uT/-65 (its 1-sigma
 *     is ~0.0005 at 0.3 uT on ~2000 samples; the rest is the fit's in-plane scale);
 *   - the calibrated vertical's spread over the turn: before, within 10 % of what the
 *     coupling's swing and the noise predict (1.5 uT at 42 uT); after, <= 1.5x the noise;
 *   - the sensor mounted 5 deg nose-up on the robot: the tilt is the accelerometer's to see,
 *     not coupling (a regression on the sensor's z alone would take tan 5 deg = 0.087): the
 *     same coupling within 0.006;
 *   - a 4 uT motor switching on and off while it turns: the fit is rejected on its residual;
 *   - the magnetometer pitched 20 deg against the accelerometer (a wrong axis mapping, ~0.36):
 *     refused, and the reason says to check the mapping;
 *   - then a level drive (the simulator's drive, 60 s, tilts up to 0.5 deg) through the
 *     default engine with the site's reference: >= 99 % of the samples after 2 s valid and the
 *     valid samples' heading error p95 <= 2 deg at 42 and 51 uT (<= 2 deg for the 1-s means at
 *     25 uT, where one sample's noise alone is 1.6 deg). Without the coupling the 42 uT drive
 *     held 36-66 % (bench_availability before). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/sim/sim_world.h"

#define RATE_HZ 50.0
#define TURN_S 36.0
#define DRIVE_S 60.0
#define COUPLING_TOL 0.003

static const double soft[3][3] = { { 1.06, -0.04, 0.03 }, { -0.04, 0.95, 0.05 }, { 0.03, 0.05, 1.02 } };
static const double hard_ut[3] = { -32.0, 27.0, 21.0 }, misalign_deg[3] = { -0.2, 0.35, 0.25 };

/* extra pitch of the magnetometer against the accelerometer (a wrong axis mapping) */
static double mis_pitch_extra_deg;

static void board(double field_ut, double incl_deg, struct sim_params *p)
{
	double inc = incl_deg * RAD_PER_DEG;

	sim_params_defaults(p);
	p->seed = 23;
	p->mag_noise_ut = 0.3;
	memcpy(p->hard_iron_ut, hard_ut, sizeof(hard_ut));
	memcpy(p->soft_iron, soft, sizeof(soft));
	memcpy(p->misalignment_deg, misalign_deg, sizeof(misalign_deg));
	p->misalignment_deg[1] += mis_pitch_extra_deg;
	p->earth_field_ned_ut[0] = field_ut * cos(inc);
	p->earth_field_ned_ut[1] = 0.0;
	p->earth_field_ned_ut[2] = field_ut * sin(inc);
}

/* T_zh U': the true coupling, from the board's matrices. */
static void true_coupling(double out[2])
{
	double mis[3][3], t[3][3], th;

	mat3_from_euler_zyx(misalign_deg[0] * RAD_PER_DEG, misalign_deg[1] * RAD_PER_DEG,
			    misalign_deg[2] * RAD_PER_DEG, mis);
	mat3_mul(soft, mis, t);
	/* the rotation nearest the horizontal block */
	th = atan2(t[1][0] - t[0][1], t[0][0] + t[1][1]);
	out[0] = t[2][0] * cos(th) - t[2][1] * sin(th);
	out[1] = t[2][0] * sin(th) + t[2][1] * cos(th);
}

static void to_sample(const struct sim_world_state *w, struct sample *s)
{
	memset(s, 0, sizeof(*s));
	s->t_s = w->t_s;
	s->has_mag = s->has_accel = true;
	memcpy(s->mag_ut, w->mag_ut, sizeof(s->mag_ut));
	memcpy(s->accel_mps2, w->accel_mps2, sizeof(s->accel_mps2));
}

static int calibrate_board(double field_ut, double incl_deg, double mount_pitch_deg, double motor_ut,
			   struct calib_pipeline_result *res)
{
	enum { N = (int)(TURN_S * RATE_HZ) };
	static struct sample turn[N];
	struct calib_pipeline_options opt;
	struct sim_params p;
	struct error_info err;

	board(field_ut, incl_deg, &p);
	p.motion = SIM_MOTION_SPIN;
	p.spin_rate_dps = 20.0;
	p.pitch_deg = mount_pitch_deg;
	/* a motor running half of each second: a disturbance the residual must refuse */
	p.disruptor_ut[0] = p.disruptor_ut[1] = motor_ut;
	p.disruptor_period_s = motor_ut > 0.0 ? 1.0 : 0.0;
	p.disruptor_duty = 0.5;
	for (int i = 0; i < N; i++) {
		struct sim_world_state w;

		sim_world_at(&p, (i + 1) / RATE_HZ, &w);
		to_sample(&w, &turn[i]);
	}
	calib_pipeline_options_defaults(&opt);
	opt.method = CALIB_METHOD_PLANAR;
	opt.max_residual_pct = 3.0;
	opt.expected_field_ut = field_ut;
	opt.inclination_deg = incl_deg;
	if (calib_pipeline_run(turn, N, &opt, res, &err) != 0) {
		CHECK_MSG(0, "%s", err.text);
		return -1;
	}
	return res->quality.accepted ? 0 : 1;
}

static int calibrate(double field_ut, double incl_deg, double mount_pitch_deg, struct calib_pipeline_result *res)
{
	int rc = calibrate_board(field_ut, incl_deg, mount_pitch_deg, 0.0, res);

	CHECK_MSG(rc == 0, "%s", res->quality.reasons);
	return rc;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static void drive(double field_ut, double incl_deg, const struct calibration *cal)
{
	enum { N = (int)(DRIVE_S * RATE_HZ) };
	static double err_deg[N], win_deg[N];
	struct heading_engine_config cfg;
	struct heading_reference ref = { .has_location = true, .total_field_ut = field_ut,
					 .inclination_deg = incl_deg };
	struct heading_engine *engine = malloc(sizeof(*engine));
	struct sim_params p;
	size_t counted = 0, valid = 0, n_win = 0, in_win = 0;
	double win_sum = 0.0, p95, p95_win;

	if (!engine)
		return;
	board(field_ut, incl_deg, &p);
	p.motion = SIM_MOTION_DRIVE;
	p.drive_tilt_deg = 0.5;
	heading_engine_config_defaults(&cfg);
	heading_engine_init(engine, &cfg, cal, &ref);
	for (int i = 0; i < N; i++) {
		struct sim_world_state w;
		struct heading_output out;
		struct sample s;
		double e;

		sim_world_at(&p, (i + 1) / RATE_HZ, &w);
		to_sample(&w, &s);
		heading_engine_step(engine, &s, false, &out);
		if (w.t_s < 2.0)
			continue;
		counted++;
		if (!out.valid)
			continue;
		e = angle_diff_deg(out.heading_mag_deg, w.heading_deg);
		err_deg[valid++] = fabs(e);
		win_sum += e;
		if (++in_win == (size_t)RATE_HZ) {
			win_deg[n_win++] = fabs(win_sum / RATE_HZ);
			win_sum = 0.0;
			in_win = 0;
		}
	}
	qsort(err_deg, valid, sizeof(double), cmp_double);
	qsort(win_deg, n_win, sizeof(double), cmp_double);
	p95 = valid ? err_deg[(size_t)(0.95 * (double)(valid - 1))] : NAN;
	p95_win = n_win ? win_deg[(size_t)(0.95 * (double)(n_win - 1))] : NAN;
	printf("  drive: %.2f %% valid, error p95 %.2f deg per sample, %.2f deg of the 1-s means\n",
	       100.0 * (double)valid / (double)counted, p95, p95_win);
	CHECK_MSG(valid * 100 >= counted * 99, "%.0f uT: %zu of %zu valid", field_ut, valid, counted);
	if (field_ut > 40.0)
		CHECK_MSG(p95 <= 2.0, "%.0f uT: per-sample error p95 %.2f deg", field_ut, p95);
	CHECK_MSG(p95_win <= 2.0, "%.0f uT: 1-s mean error p95 %.2f deg", field_ut, p95_win);
	free(engine);
}

static void site(double field_ut, double incl_deg)
{
	struct calib_pipeline_result *res = calloc(1, sizeof(*res));
	const struct calib_planar_coupling *pc;
	double want[2];

	if (!res)
		return;
	true_coupling(want);
	printf("site %.0f uT / %+.0f deg: true coupling (%.4f, %.4f)\n", field_ut, incl_deg, want[0], want[1]);
	if (calibrate(field_ut, incl_deg, 0.0, res) == 0) {
		pc = &res->planar_coupling;
		printf("  level: %s\n", pc->verdict);
		CHECK(pc->applied);
		CHECK_NEAR(pc->coupling[0], want[0], COUPLING_TOL);
		CHECK_NEAR(pc->coupling[1], want[1], COUPLING_TOL);
		CHECK(pc->sigma[0] > 0.0 && pc->sigma[0] < COUPLING_TOL / 3.0);
		{
			/* before: the coupling's swing over a turn (|k| B_h / sqrt 2) beside the noise */
			double bh = field_ut * cos(incl_deg * RAD_PER_DEG), swing = hypot(want[0], want[1]) * bh / sqrt(2.0);

			CHECK_NEAR(pc->vertical_std_before_ut, hypot(0.3, swing), 0.1 * hypot(0.3, swing));
		}
		CHECK_MSG(pc->vertical_std_after_ut <= 1.5 * 0.3, "vertical sd after %.3f uT", pc->vertical_std_after_ut);
		CHECK(strstr(res->meta.method_reason, "the vertical picks up") != NULL);
		CHECK(res->planar_reference && !strcmp(res->planar_reference, "wmm"));
		drive(field_ut, incl_deg, &res->calibration);
	}
	if (calibrate(field_ut, incl_deg, 5.0, res) == 0) {
		pc = &res->planar_coupling;
		printf("  mounted 5 deg nose-up: %s\n", pc->verdict);
		CHECK(pc->applied);
		CHECK_NEAR(pc->coupling[0], want[0], 2.0 * COUPLING_TOL);
		CHECK_NEAR(pc->coupling[1], want[1], 2.0 * COUPLING_TOL);
	}
	/* The residual is judged against the total field now (0.6 uT of noise at 25 uT passes as
	 * in a tumble); a 4 uT motor switching on and off while turning still fails it. */
	CHECK_INT_EQ(calibrate_board(field_ut, incl_deg, 0.0, 4.0, res), 1);
	printf("  with a 4 uT motor: %s\n", res->quality.reasons);
	CHECK(res->quality.reject & CALIB_REJECT_RESIDUAL);
	free(res);
}

/* The magnetometer pitched 20 deg against the accelerometer: a coupling of ~0.36, no soft
 * iron; refused (not applied, the reason says why), the calibration otherwise made. */
static void wrong_mapping(void)
{
	struct calib_pipeline_result *res = calloc(1, sizeof(*res));

	if (!res)
		return;
	mis_pitch_extra_deg = 20.0;
	CHECK(calibrate_board(42.0, -13.0, 0.0, 0.0, res) >= 0);
	printf("magnetometer pitched 20 deg: %s\n", res->planar_coupling.verdict);
	CHECK(!res->planar_coupling.applied);
	CHECK(res->planar_coupling.magnitude > 0.3);
	CHECK(strstr(res->meta.method_reason, "check the axis mapping") != NULL);
	mis_pitch_extra_deg = 0.0;
	free(res);
}

int main(void)
{
	wrong_mapping();
	site(42.0, -13.0);
	site(51.0, 66.0);
	site(25.0, -65.0);
	return check_exit();
}
