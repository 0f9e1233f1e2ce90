/* test_disruptor_model: the learnt disruptor field (disruptor_model.h) against the field put
 * in, alone on synthetic attitudes and in the engine on the simulated drive (issue 15 items
 * 4c and 4d: disruptor_drive.h, the bench's scenario; bench_disruptors prints the grid). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "disruptor_drive.h"
#include "headingd/base/vec3.h"
#include "headingd/engine/disruptor_model.h"
#include "headingd/sim/sim_noise.h"

static const double true_d_ut[3] = { 4.6, -5.3, 3.8 };

/* One active sample of a robot at heading h (deg) tilted by (pitch, roll) at a site of field
 * F and inclination I: the body field R^T B + d + noise, and the body vertical. */
static void synth(double t_s, double heading_deg, double pitch_deg, double roll_deg, double field_ut, double inc_deg,
		  const double d_ut[3], double noise_ut, uint64_t k, struct disruptor_observation *obs)
{
	double r[3][3], b_ned[3], up_ned[3] = { 0.0, 0.0, -1.0 }, frd[3];

	mat3_from_euler_zyx(roll_deg * RAD_PER_DEG, pitch_deg * RAD_PER_DEG, heading_deg * RAD_PER_DEG, r);
	b_ned[0] = field_ut * cos(inc_deg * RAD_PER_DEG);
	b_ned[1] = 0.0;
	b_ned[2] = field_ut * sin(inc_deg * RAD_PER_DEG);
	mat3_mul_vec_transposed(r, b_ned, frd);
	/* FRD -> FLU, as the engine's body frame */
	obs->mag_body_ut[0] = frd[0] + d_ut[0] + noise_ut * sim_noise_gaussian(3, k, 0);
	obs->mag_body_ut[1] = -frd[1] + d_ut[1] + noise_ut * sim_noise_gaussian(3, k, 1);
	obs->mag_body_ut[2] = -frd[2] + d_ut[2] + noise_ut * sim_noise_gaussian(3, k, 2);
	mat3_mul_vec_transposed(r, up_ned, frd);
	obs->up[0] = frd[0];
	obs->up[1] = -frd[1];
	obs->up[2] = -frd[2];
	obs->t_s = t_s;
	obs->field_ut = field_ut;
	obs->dip_deg = inc_deg;
}

/* Turning through 360 deg in 20 s of active data at 100 Hz: learnt, within 4 sigma. */
static void test_learns_when_turning(void)
{
	struct disruptor_model_config cfg;
	struct disruptor_model m;
	double err[3];

	disruptor_model_config_defaults(&cfg);
	disruptor_model_reset(&m);
	for (long k = 0; k < 2000; k++) {
		struct disruptor_observation obs;
		double t = k * 0.01;

		synth(t, 18.0 * t, 2.0 * sin(t), 1.5 * cos(0.7 * t), 51.0, 66.0, true_d_ut, 0.3, (uint64_t)k, &obs);
		disruptor_model_learn(&m, &cfg, &obs);
	}
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_LEARNT);
	vec3_sub(m.field_ut, true_d_ut, err);
	CHECK_MSG(vec3_norm(err) <= 4.0 * m.worst_sigma_ut + 0.02, "d off by %.3f uT, sigma %.3f", vec3_norm(err),
		  m.worst_sigma_ut);
	/* the residual RMS is the noise put in (0.3 uT per axis), to 20 % */
	CHECK_NEAR(m.sigma_ut, 0.3, 0.06);
	CHECK(m.worst_sigma_ut < 0.1);
	CHECK_INT_EQ(m.samples, 2000);
}

/* At one heading the horizontal part across the field is not seen: not learnt, and the
 * covariance says why (its worst direction is wide). */
static void test_one_heading_is_not_enough(void)
{
	struct disruptor_model_config cfg;
	struct disruptor_model m;

	disruptor_model_config_defaults(&cfg);
	disruptor_model_reset(&m);
	for (long k = 0; k < 3000; k++) {
		struct disruptor_observation obs;

		synth(k * 0.01, 40.0, 2.0 * sin(k * 0.01), 1.0, 51.0, 66.0, true_d_ut, 0.3, (uint64_t)k, &obs);
		disruptor_model_learn(&m, &cfg, &obs);
	}
	CHECK(m.state == DISRUPTOR_MODEL_LEARNING);
	CHECK(m.worst_sigma_ut > 0.5);
}

/* Learning off learns nothing. */
static void test_learning_off(void)
{
	struct disruptor_model_config cfg;
	struct disruptor_model m;
	struct disruptor_observation obs;

	disruptor_model_config_defaults(&cfg);
	cfg.learn = false;
	disruptor_model_reset(&m);
	synth(0.0, 10.0, 0.0, 0.0, 51.0, 66.0, true_d_ut, 0.3, 1, &obs);
	disruptor_model_learn(&m, &cfg, &obs);
	CHECK_INT_EQ(m.samples, 0);
}

static void learnt_model(struct disruptor_model *m, const struct disruptor_model_config *cfg, double *t_end)
{
	disruptor_model_reset(m);
	for (long k = 0; k < 2000; k++) {
		struct disruptor_observation obs;
		double t = k * 0.01;

		synth(t, 18.0 * t, 0.0, 0.0, 51.0, 66.0, true_d_ut, 0.3, (uint64_t)k, &obs);
		disruptor_model_learn(m, cfg, &obs);
	}
	*t_end = 20.0;
}

/* The right field keeps fitting for a minute; a second motor (6 uT more) is dropped after
 * drop_after_s and within 1 s. */
static void test_misfit_drops(void)
{
	static const double second_ut[3] = { -3.0, -2.2, 4.7 };
	struct disruptor_model_config cfg;
	struct disruptor_model m;
	double t0, d2[3], dropped_at = NAN;
	long false_drops = 0;

	disruptor_model_config_defaults(&cfg);
	learnt_model(&m, &cfg, &t0);
	for (long k = 0; k < 6000; k++) {
		struct disruptor_observation obs;
		double t = t0 + k * 0.01;

		synth(t, 18.0 * t, 0.0, 0.0, 51.0, 66.0, true_d_ut, 0.3, 100000u + (uint64_t)k, &obs);
		false_drops += disruptor_model_check(&m, &cfg, &obs);
	}
	CHECK_INT_EQ(false_drops, 0);
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_LEARNT);
	vec3_add(true_d_ut, second_ut, d2);
	t0 += 60.0;
	for (long k = 0; k < 200 && isnan(dropped_at); k++) {
		struct disruptor_observation obs;
		double t = t0 + k * 0.01;

		synth(t, 18.0 * t, 0.0, 0.0, 51.0, 66.0, d2, 0.3, 200000u + (uint64_t)k, &obs);
		if (disruptor_model_check(&m, &cfg, &obs))
			dropped_at = t - t0;
	}
	CHECK_MSG(dropped_at >= cfg.drop_after_s && dropped_at <= 1.0, "dropped after %.2f s", dropped_at);
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_DROPPED);
	CHECK_INT_EQ(m.drops, 1);
	CHECK_INT_EQ(m.samples, 0);
}

/* A switching's jump: d itself (with a reading's noise) is accepted; d + 5 uT drops the model
 * at once (the allowance at 0.3 uT of noise and 10 ms: 1 + 5 sqrt(2) 0.3 + 0.5 = 3.6 uT). */
static void test_edge(void)
{
	struct disruptor_model_config cfg;
	struct disruptor_model m;
	double t0, jump[3];

	disruptor_model_config_defaults(&cfg);
	learnt_model(&m, &cfg, &t0);
	memcpy(jump, true_d_ut, sizeof(jump));
	jump[0] += 0.4;
	jump[1] -= 0.3;
	CHECK(!disruptor_model_check_edge(&m, &cfg, t0, jump, 0.01, 51.0));
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_LEARNT);
	/* too far apart to say anything */
	jump[2] += 5.0;
	CHECK(!disruptor_model_check_edge(&m, &cfg, t0, jump, 0.2, 51.0));
	CHECK(disruptor_model_check_edge(&m, &cfg, t0, jump, 0.01, 51.0));
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_DROPPED);
}

/* The normal equations are the model's whole memory: refitting them gives the same fit. */
static void test_refit(void)
{
	struct disruptor_model_config cfg;
	struct disruptor_model m, copy;
	double t0;

	disruptor_model_config_defaults(&cfg);
	learnt_model(&m, &cfg, &t0);
	copy = m;
	memset(copy.field_ut, 0, sizeof(copy.field_ut));
	copy.have_fit = false;
	CHECK_INT_EQ(disruptor_model_refit(&copy), 0);
	for (int i = 0; i < 3; i++)
		CHECK_NEAR(copy.field_ut[i], m.field_ut[i], 1e-9);
	CHECK_NEAR(copy.worst_sigma_ut, m.worst_sigma_ut, 1e-9);
	disruptor_model_reset(&copy);
	CHECK_INT_EQ(disruptor_model_refit(&copy), -1);
}

/* Issue 15 item 4c on the drive: 8 uT while on 30 % of the time. Before: held (about 60 %
 * valid with the hold-offs); learnt within 60 s; then >= 99 % valid, the RMS error with the
 * motor on within 1 deg of (here: 0.3 deg of) the motor-off one. */
static void test_drive_learns(const struct disruptor_drive_cell *c)
{
	struct disruptor_drive_plan plan = { false, 120.0, 60.0, -1.0, { 0, 0, 0 }, 5 };
	struct disruptor_drive_result before, after;

	CHECK_INT_EQ(disruptor_drive_run(c, &plan, &before), 0);
	CHECK_NEAR(100.0 * (double)before.valid / (double)before.counted, 60.0, 2.0);
	CHECK(isnan(before.learnt_at_s));
	plan.learn = true;
	CHECK_INT_EQ(disruptor_drive_run(c, &plan, &after), 0);
	CHECK_MSG(after.learnt_at_s <= 60.0, "%.0f uT %s %.0fx %.0f Hz: learnt at %.1f s", c->field_ut,
		  c->part == SIM_PART_LSM303AGR ? "AGR" : "DLHC", c->noise_scale, c->rate_hz, after.learnt_at_s);
	CHECK_MSG(after.valid >= 0.99 * (double)after.counted, "valid %ld of %ld", after.valid, after.counted);
	CHECK_MSG(after.on_valid >= 0.98 * (double)after.on_counted, "on: valid %ld of %ld", after.on_valid,
		  after.on_counted);
	CHECK_NEAR(after.rms_on_deg, after.rms_off_deg, 0.3);
}

/* Issue 15 item 4d: a second motor on the same line from 100 s, starting with a switch-on or
 * in the middle of an on period: dropped, and the gate holds, within 1 s; nothing published
 * more than 2 deg off meanwhile. */
static void test_drive_second_motor(const struct disruptor_drive_cell *c, double change_at_s)
{
	struct disruptor_drive_plan plan = { true, 110.0, 60.0, change_at_s, { -3.0, -2.2, 4.7 }, 5 };
	struct disruptor_drive_result r;

	CHECK_INT_EQ(disruptor_drive_run(c, &plan, &r), 0);
	CHECK_MSG(r.dropped_at_s - change_at_s <= 1.0, "dropped %.2f s after the change", r.dropped_at_s - change_at_s);
	CHECK_MSG(r.held_at_s - change_at_s <= 1.0, "held %.2f s after the change", r.held_at_s - change_at_s);
	CHECK_INT_EQ(r.changed_valid_wrong, 0);
}

int main(void)
{
	static const struct disruptor_drive_cell cells[] = {
		{ 51.0, 66.0, SIM_PART_LSM303DLHC, 1.0, 100.0, false },
		{ 25.0, -65.0, SIM_PART_LSM303AGR, 2.0, 50.0, false },   /* the slowest to learn (41 s) */
		{ 42.0, -13.0, SIM_PART_LSM303AGR, 1.0, 400.0, false },
		{ 51.0, 66.0, SIM_PART_LSM303AGR, 1.0, 100.0, true },   /* through a soft-iron calibration */
	};

	test_learns_when_turning();
	test_one_heading_is_not_enough();
	test_learning_off();
	test_misfit_drops();
	test_edge();
	test_refit();
	for (size_t i = 0; i < sizeof(cells) / sizeof(cells[0]); i++) {
		test_drive_learns(&cells[i]);
		test_drive_second_motor(&cells[i], 100.0);
		test_drive_second_motor(&cells[i], 100.75);
	}
	return check_exit();
}
