/* test_gates: each gate on its own, the hold-off timing, and each gate inside the engine on
 * its injected disturbance (field +30 %, dip +10 deg, accel 1.5 g, a 90 deg jump in 0.01 s,
 * disruptor, saturation) while staying quiet on clean noisy data. Ground truth per frames.h. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gates.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

#define RATE_HZ 100.0
#define DT_S (1.0 / RATE_HZ)

static const double field_ned_ut[3] = {20.0, 0.0, 45.0};
static const double gravity_ned_mps2[3] = {0.0, 0.0, -STANDARD_GRAVITY_MPS2};

/* deterministic Gaussian noise: xorshift64* + Box-Muller */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static double rng_uniform(void)
{
	rng_state ^= rng_state >> 12;
	rng_state ^= rng_state << 25;
	rng_state ^= rng_state >> 27;
	return ((double)((rng_state * 0x2545F4914F6CDD1Dull) >> 11) + 0.5) / 9007199254740992.0;
}

static double rng_gauss(void)
{
	return sqrt(-2.0 * log(rng_uniform())) * cos(2.0 * M_PI * rng_uniform());
}

static void ned_to_body_flu(const double ned[3], double h_deg, double p_deg, double r_deg, double flu[3])
{
	double r[3][3];

	mat3_from_euler_zyx(r_deg * RAD_PER_DEG, p_deg * RAD_PER_DEG, h_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, ned, flu);
	flu[1] = -flu[1];
	flu[2] = -flu[2];
}

/* A sample at pose (h, p, r) seeing field_ned and specific force accel_ned, with white noise. */
static void make_sample(struct sample *s, double t, double h, double p, double r, const double field_ned[3],
			const double accel_ned[3], double mag_noise_ut, double accel_noise_mps2)
{
	memset(s, 0, sizeof(*s));
	s->t_s = t;
	s->has_accel = s->has_mag = true;
	ned_to_body_flu(field_ned, h, p, r, s->mag_ut);
	ned_to_body_flu(accel_ned, h, p, r, s->accel_mps2);
	for (int i = 0; i < 3; i++) {
		s->mag_ut[i] += mag_noise_ut * rng_gauss();
		s->accel_mps2[i] += accel_noise_mps2 * rng_gauss();
	}
}

static void site_reference(struct heading_reference *ref)
{
	memset(ref, 0, sizeof(*ref));
	ref->has_location = true;
	ref->total_field_ut = vec3_norm(field_ned_ut);
	ref->inclination_deg = atan2(field_ned_ut[2], field_ned_ut[0]) * DEG_PER_RAD;
}

static void test_gate_functions(void)
{
	struct gate_config g;

	gate_config_defaults(&g);
	CHECK(!gate_field_fires(&g, 57.4, 50.0));
	CHECK(gate_field_fires(&g, 57.6, 50.0));
	CHECK(gate_field_fires(&g, 42.4, 50.0));
	CHECK(!gate_field_fires(&g, 80.0, 0.0));    /* nothing to compare with */
	CHECK(gate_field_fires(&g, NAN, 50.0));
	g.field_enabled = false;
	CHECK(!gate_field_fires(&g, 80.0, 50.0));

	CHECK(!gate_dip_fires(&g, 70.9, true, 66.0));
	CHECK(gate_dip_fires(&g, 71.1, true, 66.0));
	CHECK(gate_dip_fires(&g, -66.0, true, 66.0));
	CHECK(!gate_dip_fires(&g, 0.0, false, 66.0));

	CHECK(!gate_gravity_fires(&g, STANDARD_GRAVITY_MPS2 + 0.59));
	CHECK(gate_gravity_fires(&g, STANDARD_GRAVITY_MPS2 + 0.61));
	CHECK(gate_gravity_fires(&g, STANDARD_GRAVITY_MPS2 - 0.61));
	CHECK(gate_gravity_fires(&g, NAN));

	/* 180 deg/s + 5 deg allowance, against the last trusted heading, across 0/360 */
	CHECK(gate_rate_fires(&g, 3.0, true, 350.0, 0.01));     /* 13 deg > 6.8 */
	CHECK(!gate_rate_fires(&g, 3.0, true, 350.0, 0.05));    /* 13 deg <= 14 */
	CHECK(!gate_rate_fires(&g, 1.0, true, 359.0, 0.01));    /* 2 deg, not 358 */
	CHECK(!gate_rate_fires(&g, 90.0, false, 0.0, 0.0));     /* no reference yet */
	CHECK(gate_rate_fires(&g, 90.0, true, 0.0, 0.01));

	CHECK(gate_disruptor_fires(true));
	CHECK(!gate_disruptor_fires(false));
	CHECK(gate_saturation_fires(SAMPLE_SAT_MAG_Z));
	CHECK(gate_saturation_fires(SAMPLE_SAT_ACCEL_X));
	CHECK(!gate_saturation_fires(0));

	{
		struct gate_inputs in = {
			.field_ut = 49.0, .expected_field_ut = 49.2, .dip_deg = 66.0, .has_expected_dip = true,
			.expected_dip_deg = 66.0, .gravity_mps2 = 9.8, .heading_deg = 10.0,
			.has_previous_heading = true, .previous_heading_deg = 11.0, .elapsed_s = 0.01,
		};

		gate_config_defaults(&g);
		CHECK_INT_EQ(gate_evaluate_all(&g, &in), 0);
		in.disruptor_active = true;
		in.field_ut = 70.0;
		CHECK_INT_EQ(gate_evaluate_all(&g, &in), HEADING_REJECT_FIELD | HEADING_REJECT_DISRUPTOR);
	}
}

/* A firing of fire_s (samples at rate_hz from t = 1 s on), then clean samples: how long
 * after the first clean sample the first trusted one comes, seconds (-1: none in 2 s). */
static double holdoff_held_s(const struct gate_config *cfg, double rate_hz, double fire_s)
{
	struct gate_holdoff h;
	long n_fire = lround(fire_s * rate_hz), n = n_fire + lround(2.0 * rate_hz);
	double first_clean = -1.0;

	if (n_fire < 1)
		n_fire = 1;
	gate_holdoff_reset(&h);
	for (long i = 0; i < n; i++) {
		double t = 1.0 + (double)i / rate_hz;
		bool trusted = gate_holdoff_update(&h, cfg, t, i < n_fire ? HEADING_REJECT_FIELD : 0);

		if (i < n_fire) {
			CHECK(!trusted);
			continue;
		}
		if (first_clean < 0.0)
			first_clean = t;
		if (trusted)
			return t - first_clean;
	}
	return -1.0;
}

static void test_holdoff_timing(void)
{
	static const double rates_hz[] = { 50.0, 100.0, 400.0 };
	struct gate_config cfg, fixed;
	struct gate_holdoff h;

	gate_config_defaults(&cfg);
	/* the old fixed hold-off is floor = cap: first clean sample at 1.01, trusted 0.5 s later */
	fixed = cfg;
	fixed.holdoff_floor_s = fixed.holdoff_s;
	CHECK_NEAR(holdoff_held_s(&fixed, 100.0, 0.01), 0.5, 1e-9);

	/* In proportion, the same in seconds at every rate (to one sample period): a blip of one
	 * sample costs the 0.1 s floor, a 0.1 s firing 2 x 0.1 s, one of 0.2 s 0.4 s, a long one
	 * (1 s, 3 s) the full 0.5 s. */
	for (size_t r = 0; r < sizeof(rates_hz) / sizeof(rates_hz[0]); r++) {
		double period = 1.0 / rates_hz[r];

		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], period), 0.1, period);
		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], 2.0 * period), 0.1, period);
		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], 0.1), 0.2, 2.0 * period + 1e-9);
		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], 0.2), 0.4, 2.0 * period + 1e-9);
		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], 1.0), 0.5, period);
		CHECK_NEAR(holdoff_held_s(&cfg, rates_hz[r], 3.0), 0.5, period);
	}
	CHECK_NEAR(gate_holdoff_required_s(&cfg, 0.0), 0.1, 1e-12);
	CHECK_NEAR(gate_holdoff_required_s(&cfg, 0.15), 0.3, 1e-12);
	CHECK_NEAR(gate_holdoff_required_s(&cfg, 10.0), 0.5, 1e-12);

	/* a gate inside the hold-off extends the same firing: fired at 0.0 and 0.4, clean from
	 * 0.5, so it lasted 0.5 s and earns the full 0.5 s: trusted at 1.0 */
	gate_holdoff_reset(&h);
	CHECK(!gate_holdoff_update(&h, &cfg, 0.0, HEADING_REJECT_DIP));
	CHECK(!gate_holdoff_update(&h, &cfg, 0.3, 0));
	CHECK(!gate_holdoff_update(&h, &cfg, 0.4, HEADING_REJECT_DIP));
	CHECK(!gate_holdoff_update(&h, &cfg, 0.5, 0));
	CHECK(!gate_holdoff_update(&h, &cfg, 0.9, 0));
	CHECK(gate_holdoff_update(&h, &cfg, 1.0, 0));
	CHECK(gate_holdoff_update(&h, &cfg, 1.01, 0));

	/* A firing soon after a hold-off ran out continues it: a blip at 1.00 (trusted again at
	 * 1.11), another at 1.20, clean from 1.21: one firing of 0.21 s, held 0.42 s, trusted
	 * at 1.63. A blip 0.6 s after the release (more than holdoff_s) is a firing of its own. */
	gate_holdoff_reset(&h);
	CHECK(!gate_holdoff_update(&h, &cfg, 1.00, HEADING_REJECT_FIELD));
	for (int i = 1; i <= 10; i++)
		CHECK(!gate_holdoff_update(&h, &cfg, 1.00 + 0.01 * i, 0));
	CHECK(gate_holdoff_update(&h, &cfg, 1.11, 0));
	CHECK(!gate_holdoff_update(&h, &cfg, 1.20, HEADING_REJECT_FIELD));
	CHECK(!gate_holdoff_update(&h, &cfg, 1.21, 0));
	CHECK(!gate_holdoff_update(&h, &cfg, 1.62, 0));
	CHECK(gate_holdoff_update(&h, &cfg, 1.63, 0));
	CHECK(!gate_holdoff_update(&h, &cfg, 2.24, HEADING_REJECT_FIELD));
	CHECK(!gate_holdoff_update(&h, &cfg, 2.25, 0));
	CHECK(gate_holdoff_update(&h, &cfg, 2.35, 0));

	/* zero hold-off: trusted on the first clean sample */
	cfg.holdoff_s = 0.0;
	gate_holdoff_reset(&h);
	CHECK(gate_holdoff_update(&h, &cfg, 0.99, 0));            /* nothing fired yet: trusted */
	CHECK(!gate_holdoff_update(&h, &cfg, 1.0, HEADING_REJECT_RATE));
	CHECK(gate_holdoff_update(&h, &cfg, 1.01, 0));
}

enum disturbance { D_FIELD, D_DIP, D_GRAVITY, D_DISRUPTOR, D_SAT_MAG, D_SAT_ACCEL };

static const char *const disturbance_names[] = {"field+30%", "dip+10", "accel 1.5g", "disruptor",
						  "saturated mag", "saturated accel"};

/* 3 s at 100 Hz at a fixed pose with noise; disturbance on samples [100, 150). */
static void test_injected(enum disturbance d, unsigned expect_bit)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	double held = NAN, incl = atan2(field_ned_ut[2], field_ned_ut[0]) + 10.0 * RAD_PER_DEG;
	double dipped_ned[3] = {vec3_norm(field_ned_ut) * cos(incl), 0.0, vec3_norm(field_ned_ut) * sin(incl)};
	int valid_before = 0, fired_all = 1, only_expected = 1, held_ok = 1, last_fired = -1;
	int first_valid_after = -1, holdoff_only = 1;
	const char *name = disturbance_names[d];

	heading_engine_config_defaults(&cfg);
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	for (int i = 0; i < 300; i++) {
		double t = i * DT_S, fned[3], aned[3];
		bool on = i >= 100 && i < 150, disruptor = false;
		struct sample s;

		memcpy(fned, field_ned_ut, sizeof(fned));
		memcpy(aned, gravity_ned_mps2, sizeof(aned));
		if (on && d == D_FIELD)
			vec3_scale(field_ned_ut, 1.3, fned);
		if (on && d == D_DIP)
			memcpy(fned, dipped_ned, sizeof(fned));
		if (on && d == D_GRAVITY)
			vec3_scale(gravity_ned_mps2, 1.5, aned);
		disruptor = on && d == D_DISRUPTOR;
		make_sample(&s, t, 37.0, 5.0, -3.0, fned, aned, 0.3, 0.02);
		if (on && d == D_SAT_MAG)
			s.saturated = SAMPLE_SAT_MAG_Y;
		if (on && d == D_SAT_ACCEL)
			s.saturated = SAMPLE_SAT_ACCEL_Z;
		heading_engine_step(&e, &s, disruptor, &o);

		if (i < 100) {
			valid_before += o.valid;
			held = o.heading_mag_deg;
		} else if (on) {
			fired_all &= (o.reject & expect_bit) != 0 && !o.valid;
			only_expected &= (o.reject & ~expect_bit) == 0;
			held_ok &= o.heading_mag_deg == held && fabs(o.age_s - (t - 0.99)) < 1e-9;
		}
		if (o.reject & ~(unsigned)HEADING_REJECT_HOLDOFF)
			last_fired = i;
		else if (i >= 150 && first_valid_after < 0) {
			if (o.valid)
				first_valid_after = i;
			else
				holdoff_only &= o.reject == HEADING_REJECT_HOLDOFF;
		}
	}
	CHECK_MSG(valid_before == 100, "%s: %d of 100 clean samples valid before", name, valid_before);
	CHECK_MSG(fired_all, "%s: gate did not fire on every disturbed sample", name);
	CHECK_MSG(only_expected, "%s: other gates fired too", name);
	CHECK_MSG(held_ok, "%s: heading not held (or age wrong) while gated", name);
	CHECK_MSG(holdoff_only, "%s: after the disturbance only HOLDOFF should be set", name);
	/* first clean sample is last_fired + 1; 0.5 s (50 samples) of clean samples later */
	CHECK_MSG(first_valid_after == last_fired + 51, "%s: first valid %d, last fired %d", name,
		  first_valid_after, last_fired);
	/* the accel low-pass lets the gravity gate ring on for a few samples, the others stop at once */
	CHECK_MSG(last_fired >= 149 && last_fired <= (d == D_GRAVITY ? 160 : 149), "%s: last fired %d", name,
		  last_fired);
	CHECK_NEAR(angle_diff_deg(o.heading_mag_deg, 37.0), 0.0, 3.0);
	CHECK(o.valid);
}

/* The robot's heading jumps 90 deg between two samples 0.01 s apart. */
static void test_rate_jump(void)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	int rate_first = -1, rate_last = -1, first_valid = -1, only_rate = 1;

	heading_engine_config_defaults(&cfg);
	/* the jump hold alone: the step gate (gate_step.h) sees the 90 deg turn as a step of the body
	 * field too and holds it step_hold_s (test_gate_step) */
	cfg.gates.step_hold_s = 0.0;
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	for (int i = 0; i < 300; i++) {
		struct sample s;

		make_sample(&s, i * DT_S, i < 100 ? 0.0 : 90.0, 0.0, 0.0, field_ned_ut, gravity_ned_mps2, 0.3, 0.02);
		heading_engine_step(&e, &s, false, &o);
		if (o.reject & HEADING_REJECT_RATE) {
			if (rate_first < 0)
				rate_first = i;
			rate_last = i;
		}
		if (i >= 100)
			only_rate &= (o.reject & ~(unsigned)(HEADING_REJECT_RATE | HEADING_REJECT_HOLDOFF)) == 0;
		if (i > 100 && o.valid && first_valid < 0)
			first_valid = i;
	}
	CHECK_INT_EQ(rate_first, 100);
	CHECK(only_rate);
	/* no robot turns 90 deg in 0.01 s, and the heading does not jump back: held jump_hold_s
	 * (1 s, gate_jump.h; the rate gate alone released it after ~0.47 s, once 180 deg/s *
	 * elapsed + 5 deg covered the 90 deg) */
	CHECK_MSG(rate_last == 100 + lround(cfg.gates.jump_hold_s / DT_S) - 1, "rate last fired at %d", rate_last);
	CHECK_INT_EQ(first_valid, rate_last + 51);
	CHECK_NEAR(angle_diff_deg(o.heading_mag_deg, 90.0), 0.0, 3.0);
}

/* Clean data, moving (yaw 150 deg/s then wandering tilts), noise 0.3 uT / 0.02 m/s^2:
 * the gates must stay quiet (<= 1 % false rejections). */
static void test_clean_false_rejects(void)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	const int n = 5000;
	int invalid = 0;
	double worst = 0.0;

	heading_engine_config_defaults(&cfg);
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	for (int i = 0; i < n; i++) {
		double t = i * DT_S;
		double h = i < 1000 ? 150.0 * t : 150.0 * 10.0 + 20.0 * (t - 10.0);
		double p = 15.0 * sin(0.3 * t), r = 10.0 * sin(0.47 * t + 1.0);
		struct sample s;

		make_sample(&s, t, h, p, r, field_ned_ut, gravity_ned_mps2, 0.3, 0.02);
		heading_engine_step(&e, &s, false, &o);
		if (!o.valid)
			invalid++;
		else
			worst = fmax(worst, fabs(angle_diff_deg(o.heading_mag_deg, h)));
	}
	for (unsigned b = 0; b < HEADING_REJECT_COUNT; b++) if (e.counters.rejected[b]) printf("  %s: %lu\n", heading_reject_name(b), e.counters.rejected[b]);
	printf("clean data: %d of %d samples rejected (%.2f %%), worst valid error %.2f deg\n", invalid, n,
	       100.0 * invalid / n, worst);
	CHECK_MSG(invalid <= n / 100, "%d false rejections of %d", invalid, n);
	CHECK_INT_EQ(e.counters.samples, n);
	CHECK_INT_EQ(e.counters.valid, n - invalid);
	/* noise 0.3 uT on a 20 uT horizontal field: ~0.9 deg 1-sigma, 5 sigma bound */
	CHECK(worst < 5.0);
}

/* Without a location the expected field and dip come from the calibration; with neither
 * the field and dip gates cannot judge and stay quiet. */
static void test_expectation_sources(void)
{
	struct heading_engine_config cfg;
	struct heading_engine e;
	struct heading_output o;
	struct calibration cal;
	double strong_ned[3], incl = atan2(field_ned_ut[2], field_ned_ut[0]) + 10.0 * RAD_PER_DEG;
	double dipped_ned[3] = {vec3_norm(field_ned_ut) * cos(incl), 0.0, vec3_norm(field_ned_ut) * sin(incl)};
	struct sample s;

	vec3_scale(field_ned_ut, 1.3, strong_ned);
	heading_engine_config_defaults(&cfg);
	calibration_identity(&cal);
	cal.has_mag = true;
	cal.field_reference_ut = vec3_norm(field_ned_ut);
	cal.has_dip_reference = true;
	cal.dip_reference_deg = atan2(field_ned_ut[2], field_ned_ut[0]) * DEG_PER_RAD;

	heading_engine_init(&e, &cfg, &cal, NULL);
	make_sample(&s, 0.0, 10.0, 0.0, 0.0, strong_ned, gravity_ned_mps2, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_FIELD);
	heading_engine_init(&e, &cfg, &cal, NULL);
	make_sample(&s, 0.0, 10.0, 0.0, 0.0, dipped_ned, gravity_ned_mps2, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK_INT_EQ(o.reject, HEADING_REJECT_DIP);

	/* the WMM reference wins over the calibration's when there is a location */
	{
		struct heading_reference ref;

		site_reference(&ref);
		ref.total_field_ut = 1.3 * vec3_norm(field_ned_ut);
		heading_engine_init(&e, &cfg, &cal, &ref);
		make_sample(&s, 0.0, 10.0, 0.0, 0.0, strong_ned, gravity_ned_mps2, 0.0, 0.0);
		heading_engine_step(&e, &s, false, &o);
		CHECK_INT_EQ(o.reject, 0);
	}

	heading_engine_init(&e, &cfg, NULL, NULL);
	make_sample(&s, 0.0, 10.0, 0.0, 0.0, strong_ned, gravity_ned_mps2, 0.0, 0.0);
	heading_engine_step(&e, &s, false, &o);
	CHECK_INT_EQ(o.reject, 0);
	CHECK(o.valid);
}

/* ---- tilt stability (ground robots) ---- */

/* A wheeled robot at heading psi on a plane sloping by slope_deg down towards azimuth 30 deg
 * (it yaws about the plane's normal, its own z), with a specific force f_ned on top of
 * gravity: noise-free FLU accel and mag, and the true magnetic heading of body x. */
static double plane_vectors(double psi_deg, double slope_deg, const double f_ned[3], double acc[3], double mag[3])
{
	double a[3][3], b[3][3], bt[3][3], slope[3][3], yaw[3][3], r[3][3], v[3], w[3], x_ned[3];
	const double x_frd[3] = {1.0, 0.0, 0.0};

	mat3_from_euler_zyx(0.0, slope_deg * RAD_PER_DEG, 30.0 * RAD_PER_DEG, a);
	mat3_from_euler_zyx(0.0, 0.0, 30.0 * RAD_PER_DEG, b);
	mat3_transpose(b, bt);
	mat3_mul(a, bt, slope);
	mat3_from_euler_zyx(0.0, 0.0, psi_deg * RAD_PER_DEG, yaw);
	mat3_mul(slope, yaw, r);
	for (int i = 0; i < 3; i++)
		v[i] = gravity_ned_mps2[i] + f_ned[i];
	mat3_mul_vec_transposed(r, v, w);
	acc[0] = w[0], acc[1] = -w[1], acc[2] = -w[2];
	mat3_mul_vec_transposed(r, field_ned_ut, w);
	mag[0] = w[0], mag[1] = -w[1], mag[2] = -w[2];
	mat3_mul_vec(r, x_frd, x_ned);
	return angle_wrap_360_deg(atan2(x_ned[1], x_ned[0]) * DEG_PER_RAD);
}

/* The heading the engine would compute from these two vectors (NaN when none exists). */
static double heading_of(const double mag[3], const double acc[3])
{
	struct tilt_solution t;

	return tilt_compensate(mag, acc, &t) == 0 ? t.heading_deg : NAN;
}

/* The same with datasheet-level noise keyed by seed (identical noise for equal seeds). */
static double plane_sample(struct sample *s, uint64_t seed, double t_s, double psi_deg, double slope_deg,
			   const double f_ned[3])
{
	double truth;

	memset(s, 0, sizeof(*s));
	s->t_s = t_s;
	s->has_accel = s->has_mag = true;
	truth = plane_vectors(psi_deg, slope_deg, f_ned, s->accel_mps2, s->mag_ut);
	rng_state = seed * 0x9E3779B97F4A7C15ull + 1;
	for (int i = 0; i < 3; i++) {
		s->accel_mps2[i] += 0.02 * rng_gauss();
		s->mag_ut[i] += 0.3 * rng_gauss();
	}
	return truth;
}

static void test_tilt_frame(void)
{
	struct gate_config cfg;
	struct gate_tilt g;
	double up0[3], up[3], acc[3], mag[3];
	const double zero[3] = {0, 0, 0};

	gate_config_defaults(&cfg);
	CHECK(!cfg.tilt_enabled);  /* off unless asked for: tumbling users would trip it */
	CHECK(!gate_tilt_fires(&cfg, 50.0));
	cfg.tilt_enabled = true;
	CHECK(!gate_tilt_fires(&cfg, NAN));
	CHECK(!gate_tilt_fires(&cfg, cfg.tilt_heading_tolerance_deg));
	CHECK(gate_tilt_fires(&cfg, cfg.tilt_heading_tolerance_deg + 0.01));
	CHECK(gate_tilt_fires(&cfg, INFINITY));

	/* turning about its z on an 8 deg plane does not move the field-referenced vertical
	 * (1e-9); the same tilt seen in the body frame moves by up to 16 deg */
	plane_vectors(0.0, 8.0, zero, acc, mag);
	CHECK(gate_tilt_frame_up(acc, mag, up0) == 0);
	for (int k = 1; k < 12; k++) {
		plane_vectors(30.0 * k, 8.0, zero, acc, mag);
		CHECK(gate_tilt_frame_up(acc, mag, up) == 0);
		for (int i = 0; i < 3; i++)
			CHECK_NEAR(up[i], up0[i], 1e-9);
	}
	/* an east-west acceleration of 0.5 m/s^2 on the level: 2.9 deg */
	plane_vectors(0.0, 0.0, zero, acc, mag);
	gate_tilt_frame_up(acc, mag, up0);
	plane_vectors(0.0, 0.0, (double[3]){0.0, 0.5, 0.0}, acc, mag);
	gate_tilt_frame_up(acc, mag, up);
	CHECK_NEAR(acos(vec3_dot(up, up0)) * DEG_PER_RAD, atan(0.5 / STANDARD_GRAVITY_MPS2) * DEG_PER_RAD, 1e-6);
	CHECK(gate_tilt_frame_up(zero, mag, up) == -1);
	CHECK(gate_tilt_frame_up(acc, (double[3]){0, 0, 45}, up) == -1);

	/* no average yet: NaN (quiet); a gap of over 1 s restarts it */
	gate_tilt_reset(&g);
	CHECK(isnan(gate_tilt_deviation_deg(&g, 0.0, up0)));
	gate_tilt_update(&g, &cfg, 0.0, true, up0, false, false);
	CHECK_NEAR(gate_tilt_deviation_deg(&g, 0.01, up0), 0.0, 1e-9);
	CHECK_NEAR(gate_tilt_deviation_deg(&g, 0.01, up), 2.917, 0.01);
	CHECK(isnan(gate_tilt_deviation_deg(&g, 5.0, up0)));

	/* What the departure does to the heading. Tilting the vertical by d about the north
	 * axis turns the computed east by atan(tan(I) tan(d)) (I the inclination): an east
	 * acceleration of 0.5 m/s^2 moves the heading ~7 deg at this site, at every heading
	 * the robot faces. A north one tilts the vertical as much about the east axis and
	 * moves no heading: the gate lets it pass. */
	{
		const double incl_rad = atan2(field_ned_ut[2], hypot(field_ned_ut[0], field_ned_ut[1]));
		const double tilt_rad = atan(0.5 / STANDARD_GRAVITY_MPS2);
		const double expect_deg = atan(tan(incl_rad) * tan(tilt_rad)) * DEG_PER_RAD;

		CHECK(expect_deg > 6.0 && expect_deg < 8.0);
		for (int k = 0; k < 12; k++) {
			double psi = 30.0 * k;

			plane_vectors(psi, 0.0, zero, acc, mag);
			gate_tilt_frame_up(acc, mag, up0);
			gate_tilt_reset(&g);
			gate_tilt_update(&g, &cfg, 0.0, true, up0, false, false);
			CHECK(isnan(gate_tilt_heading_shift_deg(&g, 5.0, mag, heading_of(mag, acc))));
			CHECK_NEAR(gate_tilt_heading_shift_deg(&g, 0.01, mag, heading_of(mag, acc)), 0.0, 1e-9);
			plane_vectors(psi, 0.0, (double[3]){0.0, 0.5, 0.0}, acc, mag);
			gate_tilt_frame_up(acc, mag, up);
			/* first order in the tilt: exact facing north or south, within 0.05 deg elsewhere */
			CHECK_NEAR(gate_tilt_heading_shift_deg(&g, 0.01, mag, heading_of(mag, acc)), expect_deg, 0.05);
			CHECK(gate_tilt_fires(&cfg, gate_tilt_heading_shift_deg(&g, 0.01, mag, heading_of(mag, acc))));
			plane_vectors(psi, 0.0, (double[3]){0.5, 0.0, 0.0}, acc, mag);
			gate_tilt_frame_up(acc, mag, up);
			CHECK_NEAR(acos(fmin(1.0, vec3_dot(up, up0))) * DEG_PER_RAD, tilt_rad * DEG_PER_RAD, 1e-6);
			CHECK_NEAR(gate_tilt_heading_shift_deg(&g, 0.01, mag, heading_of(mag, acc)), 0.0, 0.05);
			CHECK(!gate_tilt_fires(&cfg, gate_tilt_heading_shift_deg(&g, 0.01, mag, heading_of(mag, acc))));
		}
		CHECK(isnan(gate_tilt_heading_shift_deg(&g, 0.01, (double[3]){0, 0, 45}, heading_of((double[3]){0, 0, 45}, acc))));
	}
}

struct tilt_run {
	long need, caught, clean, clean_rejected, tilt_bits;
	double worst_missed_deg;
};

/* A robot turning at 20 deg/s on the level or a plane, accelerating with f_mps2 along north
 * or east for 1.5 s from 10 s (shorter than the 2 s a held vertical needs to count as a
 * slope). A twin engine with every gate off sees the same noise without the acceleration,
 * a third one with the acceleration: their heading difference is what the acceleration
 * does. Every sample moved by more than 2 deg must be invalid; the clean run valid. */
static void tilt_run(double f_mps2, bool east, double slope_deg, bool tilt_enabled, struct tilt_run *r)
{
	struct heading_engine_config cfg, open;
	struct heading_reference ref;
	struct heading_engine e, e_clean, raw_dist, raw_clean;
	struct heading_output o, oc, rd, rc;
	struct sample sd, sc;

	memset(r, 0, sizeof(*r));
	heading_engine_config_defaults(&cfg);
	cfg.gates.tilt_enabled = tilt_enabled;
	open = cfg;
	open.gates.field_enabled = open.gates.dip_enabled = open.gates.gravity_enabled = false;
	open.gates.rate_enabled = open.gates.tilt_enabled = false;
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	heading_engine_init(&e_clean, &cfg, NULL, &ref);
	heading_engine_init(&raw_dist, &open, NULL, &ref);
	heading_engine_init(&raw_clean, &open, NULL, &ref);
	for (int i = 0; i < 20 * (int)RATE_HZ; i++) {
		double t = i * DT_S, f[3] = {0, 0, 0}, effect;
		const double zero[3] = {0, 0, 0};

		if (t >= 10.0 && t < 11.5)
			f[east ? 1 : 0] = f_mps2;
		plane_sample(&sd, (uint64_t)i, t, 20.0 * t, slope_deg, f);
		plane_sample(&sc, (uint64_t)i, t, 20.0 * t, slope_deg, zero);
		heading_engine_step(&e, &sd, false, &o);
		heading_engine_step(&e_clean, &sc, false, &oc);
		heading_engine_step(&raw_dist, &sd, false, &rd);
		heading_engine_step(&raw_clean, &sc, false, &rc);
		r->tilt_bits += (o.reject & HEADING_REJECT_TILT) != 0;
		r->clean++;
		r->clean_rejected += !oc.valid;
		effect = fabs(angle_diff_deg(rd.heading_mag_deg, rc.heading_mag_deg));
		if (effect > 2.0) {
			r->need++;
			if (!o.valid)
				r->caught++;
			else if (effect > r->worst_missed_deg)
				r->worst_missed_deg = effect;
		}
	}
}

static void test_tilt_acceleration(double f_mps2, bool east, double slope_deg)
{
	struct tilt_run off, on;

	tilt_run(f_mps2, east, slope_deg, false, &off);
	tilt_run(f_mps2, east, slope_deg, true, &on);
	printf("accel %.1f m/s^2 %s, slope %.0f deg: %ld samples moved > 2 deg, caught %ld without the tilt gate, "
	       "%ld with (worst miss %.2f deg); tilt bit on %ld samples; clean run rejected %ld/%ld\n",
	       f_mps2, east ? "E-W" : "N-S", slope_deg, on.need, off.caught, on.caught, on.worst_missed_deg,
	       on.tilt_bits, on.clean_rejected, on.clean);
	/* the apparent vertical moved about the north axis: the gate named itself; about the
	 * east axis it moved as much, but no heading, so the tilt gate stays quiet */
	if (east)
		CHECK(on.tilt_bits > 0);
	else
		CHECK(on.tilt_bits <= 20);
	CHECK(on.tilt_bits <= 250);     /* 1.5 s + the low-pass, no more */
	CHECK(on.caught == on.need);    /* every sample moved > 2 deg caught */
	CHECK_INT_EQ(on.clean_rejected, 0);
	/* E-W at 0.5 m/s^2 moves the heading by ~6.5 deg and no other gate sees it */
	if (east && f_mps2 < 1.0 && slope_deg == 0.0) {
		CHECK(on.need > 100);
		CHECK_INT_EQ(off.caught, 0);
	}
}

/* Driving onto a 6 deg ramp in 0.6 s while turning: rejected while the vertical moves, learnt
 * once it holds for 2 s, then quiet while turning on it, and quiet again back on the level. */
static void test_tilt_slope_adaptation(void)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	struct sample s;
	const double zero[3] = {0, 0, 0};
	long rejected_on_ramp = 0, rejected_after = 0, rejected_level = 0;
	double last_rejected_s = -1.0, truth;

	heading_engine_config_defaults(&cfg);
	cfg.gates.tilt_enabled = true;
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	for (int i = 0; i < 40 * (int)RATE_HZ; i++) {
		double t = i * DT_S, slope = t < 5.0 ? 0.0 : t < 5.6 ? 10.0 * (t - 5.0) : 6.0;

		truth = plane_sample(&s, (uint64_t)i + 7, t, 25.0 * t, slope, zero);
		heading_engine_step(&e, &s, false, &o);
		if (!o.valid)
			last_rejected_s = t;
		if (t < 5.0)
			rejected_level += !o.valid;
		else if (t < 9.0)
			rejected_on_ramp += !o.valid;
		else
			rejected_after += !o.valid;
		if (t > 9.0 && o.valid)
			CHECK(fabs(angle_diff_deg(o.heading_mag_deg, truth)) < 4.0);
	}
	printf("ramp to 6 deg: rejected %ld samples on the level, %ld in 5-9 s, %ld after (last at %.2f s)\n",
	       rejected_level, rejected_on_ramp, rejected_after, last_rejected_s);
	CHECK_INT_EQ(rejected_level, 0);
	CHECK(rejected_on_ramp > 0);            /* the ramp itself looks like acceleration */
	CHECK(last_rejected_s < 5.6 + 2.0 + 0.5 + 0.3);  /* settle 2 s + hold-off 0.5 s */
	CHECK_INT_EQ(rejected_after, 0);        /* turning 31 turns on the slope: quiet */
}

/* An acceleration must not teach the average: held for 1.8 s (under the 2 s settle) the gate
 * fires throughout, and releases once it is over. */
static void test_tilt_no_learning_while_gated(void)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	struct sample s;
	long valid_during = 0, valid_after = 0;

	heading_engine_config_defaults(&cfg);
	cfg.gates.tilt_enabled = true;
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	for (int i = 0; i < 8 * (int)RATE_HZ; i++) {
		double t = i * DT_S, f[3] = {0, 0, 0};

		if (t >= 3.0 && t < 4.8)
			f[1] = 1.0;
		plane_sample(&s, (uint64_t)i, t, 0.0, 0.0, f);
		heading_engine_step(&e, &s, false, &o);
		if (t >= 3.1 && t < 4.8)
			valid_during += o.valid;
		if (t >= 5.5)
			valid_after += o.valid;
	}
	CHECK_INT_EQ(valid_during, 0);
	CHECK_INT_EQ(valid_after, 250);
}

/* The local field gates on their own: tolerance, no average yet, switched off with their
 * site gate or by local_enabled. */
static void test_local_gate_functions(void)
{
	struct gate_config cfg;

	gate_config_defaults(&cfg);
	CHECK(cfg.local_enabled);
	CHECK(!gate_local_field_fires(&cfg, 50.0 * 1.039, true, 50.0));
	CHECK(gate_local_field_fires(&cfg, 50.0 * 1.041, true, 50.0));
	CHECK(gate_local_field_fires(&cfg, 50.0 * 0.959, true, 50.0));
	CHECK(gate_local_field_fires(&cfg, NAN, true, 50.0));
	CHECK(!gate_local_field_fires(&cfg, 80.0, false, 50.0));
	CHECK(!gate_local_dip_fires(&cfg, 66.0 + 1.99, true, 66.0));
	CHECK(gate_local_dip_fires(&cfg, 66.0 - 2.01, true, 66.0));
	CHECK(!gate_local_dip_fires(&cfg, 80.0, false, 66.0));
	cfg.field_enabled = false;
	CHECK(!gate_local_field_fires(&cfg, 80.0, true, 50.0));
	cfg.field_enabled = true;
	cfg.dip_enabled = false;
	CHECK(!gate_local_dip_fires(&cfg, 80.0, true, 66.0));
	cfg.dip_enabled = true;
	cfg.local_enabled = false;
	CHECK(!gate_local_field_fires(&cfg, 80.0, true, 50.0));
	CHECK(!gate_local_dip_fires(&cfg, 80.0, true, 66.0));
}

/* The local averages: quiet for the first 3 s, the mean of trusted samples only, kept over
 * a gap, started afresh after 10 s of firing without a break. */
static void test_local_averages(void)
{
	struct gate_config cfg;
	struct gate_local g;
	double field, dip, t = 0.0;

	gate_config_defaults(&cfg);
	gate_local_reset(&g);
	for (int i = 0; i < 299; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, i % 2 ? 49.0 : 51.0, i % 2 ? 65.0 : 67.0, true, false);
	CHECK(!gate_local_judging(&g, &field, &dip));  /* 2.98 s of data */
	for (int i = 0; i < 2; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, i % 2 ? 51.0 : 49.0, i % 2 ? 67.0 : 65.0, true, false);
	CHECK(gate_local_judging(&g, &field, &dip));
	CHECK_NEAR(field, 50.0, 0.05);
	CHECK_NEAR(dip, 66.0, 0.05);
	/* untrusted samples (another gate, the hold-off) teach nothing */
	for (int i = 0; i < 500; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, 70.0, 80.0, false, false);
	CHECK(gate_local_judging(&g, &field, &dip));
	CHECK_NEAR(field, 50.0, 0.05);
	/* a 60 s gap: one sample after it moves the average by at most one sample period's share */
	t += 60.0;
	gate_local_update(&g, &cfg, t, 60.0, 66.0, true, false);
	CHECK(gate_local_judging(&g, &field, &dip));
	CHECK_MSG(field < 50.5, "one sample after a gap moved the average to %.2f", field);
	/* firing for 9.9 s keeps the average; at 10 s it starts afresh */
	for (int i = 0; i < 990; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, 60.0, 66.0, false, true);
	CHECK(gate_local_judging(&g, &field, &dip));
	for (int i = 0; i < 20; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, 60.0, 66.0, false, true);
	CHECK(!gate_local_judging(&g, &field, &dip));
	for (int i = 0; i < 400; i++, t += DT_S)
		gate_local_update(&g, &cfg, t, 60.0, 66.0, true, false);
	CHECK(gate_local_judging(&g, &field, &dip));
	CHECK_NEAR(field, 60.0, 1e-9);
}

/* In the engine, with the site gates at their defaults: a robot turning at 10 deg/s and
 * rocking by a few degrees meets pulses of pulse_ut fixed in its body (a motor nobody
 * flagged), on for on_s every period_s from first_s, which move the heading by up to ~14 deg
 * (5 uT) but |m| and the dip too little for the site gates. Truth: the heading the same
 * sample gives without the pulse. */
struct pulse_run {
	const double *pulse_ut;
	double first_s, period_s, on_s;
	bool local_enabled;
	double warmup_deg;          /* warmup_heading_tolerance_deg; NaN: the default */
	double field_scale;         /* the field here against the WMM's */
	int samples;
	long moved, caught;         /* samples the pulse moved > 2 deg; of them flagged */
	long rejected;              /* samples rejected from 5 s on */
	double first_valid_s;
};

static void pulse_run(struct pulse_run *r)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;

	heading_engine_config_defaults(&cfg);
	cfg.gates.local_enabled = r->local_enabled;
	/* the local and site gates, what each catches: the step gate (gate_step.h) catches these
	 * pulses by itself (test_gate_step) */
	cfg.gates.step_hold_s = 0.0;
	if (!isnan(r->warmup_deg))
		cfg.gates.warmup_heading_tolerance_deg = r->warmup_deg;
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	r->moved = r->caught = r->rejected = 0;
	r->first_valid_s = NAN;
	rng_state = 0x9E3779B97F4A7C15ull;
	for (int i = 0; i < r->samples; i++) {
		double t = i * DT_S, h = 10.0 * t, p = 5.0 * sin(0.2 * t), rl = 3.0 * cos(0.3 * t);
		bool on = r->pulse_ut && t >= r->first_s && fmod(t - r->first_s, r->period_s) < r->on_s;
		struct tilt_solution clean, disturbed;
		struct sample s;

		make_sample(&s, t, h, p, rl, field_ned_ut, gravity_ned_mps2, 0.3, 0.02);
		for (int k = 0; k < 3; k++)
			s.mag_ut[k] *= r->field_scale;
		tilt_compensate(s.mag_ut, s.accel_mps2, &clean);
		if (on)
			for (int k = 0; k < 3; k++)
				s.mag_ut[k] += r->pulse_ut[k];
		tilt_compensate(s.mag_ut, s.accel_mps2, &disturbed);
		heading_engine_step(&e, &s, false, &o);
		if (o.valid && isnan(r->first_valid_s))
			r->first_valid_s = t;
		r->rejected += !o.valid && t >= 5.0;
		if (on && fabs(angle_diff_deg(disturbed.heading_deg, clean.heading_deg)) > 2.0) {
			r->moved++;
			r->caught += !o.valid;
		}
	}
}

/* bench_gates' pulses: 1 s in 5 from 5 s on, for 60 s */
static void local_pulse_run(const double pulse_ut[3], bool local_enabled, bool pulses, long *moved, long *caught,
			    long *rejected)
{
	struct pulse_run r = { pulses ? pulse_ut : NULL, 5.0, 5.0, 1.0, local_enabled, NAN, 1.0, 6000, 0, 0, 0, 0 };

	pulse_run(&r);
	*moved = r.moved;
	*caught = r.caught;
	*rejected = r.rejected;
}

static void test_local_small_disturbance(void)
{
	/* as bench_gates' unflagged motor; and the worst geometry, horizontal along body y, which
	 * facing north is across the field: 14 deg of heading for 0.5 % of |m| and 0.6 deg of dip */
	const double motor_ut[3] = { 3.0, -3.5, 2.0 }, across_ut[3] = { 0.0, 5.0, 0.0 };
	long moved, caught, rejected, moved_site, caught_site;

	local_pulse_run(motor_ut, true, true, &moved, &caught, &rejected);
	local_pulse_run(motor_ut, false, true, &moved_site, &caught_site, &rejected);
	printf("5 uT motor pulses: %ld samples moved > 2 deg; caught %.1f %% with the local gates, %.1f %% by "
	       "the site gates alone\n", moved, 100.0 * caught / moved, 100.0 * caught_site / moved_site);
	CHECK(moved > 500);
	CHECK_MSG(caught >= moved * 99 / 100, "local gates caught %ld of %ld", caught, moved);
	CHECK_MSG(caught_site < moved_site * 90 / 100, "site gates alone caught %ld of %ld", caught_site, moved_site);

	/* Across the field the change is inside the noise of one sample: the local gates and the
	 * shift detector add what they can see, and the jump hold (gate_jump.h) holds from each
	 * onset the rate gate sees to the jump back (measured 100 % against 93 % by the site gates
	 * with it; 82 % against 38 % before it). */
	local_pulse_run(across_ut, true, true, &moved, &caught, &rejected);
	local_pulse_run(across_ut, false, true, &moved_site, &caught_site, &rejected);
	printf("5 uT across the field: %ld samples moved > 2 deg; caught %.1f %% with the local gates, %.1f %% "
	       "by the site gates alone\n", moved, 100.0 * caught / moved, 100.0 * caught_site / moved_site);
	CHECK_MSG(caught >= moved * 99 / 100 && caught > caught_site,
		  "across the field: local %ld, site alone %ld of %ld", caught, caught_site, moved);

	local_pulse_run(motor_ut, true, false, &moved, &caught, &rejected);
	CHECK_MSG(rejected == 0, "the local gates rejected %ld clean samples", rejected);
}

/* After a sensor re-initialisation the local averages start again: 20 s at one scale, then
 * the readings 6 % larger (the re-initialised part's gain differs from before the brown-out,
 * within the site tolerance). Without the restart the local field gate holds them until it
 * relearns (10 s); with heading_engine_sensor_restarted it judges afresh after its warm-up
 * (the warm-up gate holding them meanwhile). */
static long restart_rejected(bool restarted)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	struct heading_output o;
	long rejected = 0;

	heading_engine_config_defaults(&cfg);
	site_reference(&ref);
	heading_engine_init(&e, &cfg, NULL, &ref);
	rng_state = 0x9E3779B97F4A7C15ull;
	for (int i = 0; i < 3000; i++) {
		double t = i * DT_S, h = 10.0 * t;
		struct sample s;

		make_sample(&s, t, h, 0.0, 0.0, field_ned_ut, gravity_ned_mps2, 0.3, 0.02);
		if (t >= 20.0)
			for (int k = 0; k < 3; k++)
				s.mag_ut[k] *= 1.06;
		if (restarted && i == 2000)
			heading_engine_sensor_restarted(&e);
		heading_engine_step(&e, &s, false, &o);
		rejected += t >= 20.0 && !o.valid;
	}
	return rejected;
}

static void test_sensor_restart(void)
{
	long kept = restart_rejected(false), fresh = restart_rejected(true);

	printf("6 %% gain change at a sensor restart: %ld of 1000 samples rejected without the restart reset, "
	       "%ld with it\n", kept, fresh);
	CHECK(kept >= 900);
	/* with it the local averages start afresh, and until they judge (3 s of data) the
	 * warm-up gate weighs the 6 % (3 uT, 8 deg of heading were it across the field) against
	 * the WMM: 3 s held, then published (0 before the warm-up gate) */
	CHECK_MSG(fresh >= 290 && fresh <= 310, "%ld rejected", fresh);
}

/* What gate_heading_effect_deg weighs, against ground truth from the vectors: a disturbance
 * along the horizontal field (or vertical) is all seen by |m| and the dip and moves no heading;
 * the same one across the field moves the heading by atan(d / H) and is (to first order) not
 * seen; the weight of a seen deviation is the heading it would move were it across. */
static void test_heading_effect(void)
{
	const double level_acc[3] = { 0.0, 0.0, STANDARD_GRAVITY_MPS2 }; /* FLU, at rest */
	double b = vec3_norm(field_ned_ut), inc = atan2(field_ned_ut[2], field_ned_ut[0]) * DEG_PER_RAD;
	double h = field_ned_ut[0];
	struct tilt_solution clean, along, across;
	double m[3];

	/* facing north, level: body x = north, body y = west (FLU), body z = up */
	m[0] = field_ned_ut[0];
	m[1] = 0.0;
	m[2] = -field_ned_ut[2];
	CHECK_INT_EQ(tilt_compensate(m, level_acc, &clean), 0);
	m[0] += 2.0;  /* 2 uT along the horizontal field */
	CHECK_INT_EQ(tilt_compensate(m, level_acc, &along), 0);
	m[0] -= 2.0;
	m[1] += 2.0;  /* 2 uT across it */
	CHECK_INT_EQ(tilt_compensate(m, level_acc, &across), 0);
	/* the truth: along moves no heading, across atan(2 / 20) = 5.7 deg */
	CHECK(fabs(angle_diff_deg(along.heading_deg, clean.heading_deg)) < 0.5);
	CHECK_NEAR(fabs(angle_diff_deg(across.heading_deg, clean.heading_deg)), atan(2.0 / h) * DEG_PER_RAD, 1e-6);
	/* what |m| and the dip see of each: all of the along one, nearly none of the across one */
	CHECK_NEAR(gate_heading_effect_deg(along.field_ut, along.dip_deg, b, inc), atan(2.0 / h) * DEG_PER_RAD, 1e-6);
	CHECK(gate_heading_effect_deg(across.field_ut, across.dip_deg, b, inc) < 0.6);
	CHECK_NEAR(gate_heading_effect_deg(clean.field_ut, clean.dip_deg, b, inc), 0.0, 1e-9);
	/* the same 2 uT weighs by the horizontal field: README's three sites */
	CHECK_NEAR(gate_heading_effect_deg(51.0 + 2.0, 66.0, 51.0, 66.0), 5.5, 0.05);
	CHECK_NEAR(gate_heading_effect_deg(42.0 + 2.0, -13.0, 42.0, -13.0), 2.8, 0.05);
	CHECK_NEAR(gate_heading_effect_deg(25.0 + 2.0, -65.0, 25.0, -65.0), 10.7, 0.05);
	CHECK(isnan(gate_heading_effect_deg(NAN, 66.0, 51.0, 66.0)));
	CHECK(isnan(gate_heading_effect_deg(50.0, 66.0, 0.0, 66.0)));
}

/* The warm-up gate in the engine: the robot starts with a 5 uT motor running (bench_gates'
 * unflagged motor, fixed in the body) that stops after 1 s, then runs clean; turning at
 * 10 deg/s and rocking. Truth: the heading each sample gives without the motor. Before the
 * local averages judge, only the warm-up gate can see the motor; without it the site gates
 * let it through. A second run starts where the building's field is 8 % above the WMM
 * (inside the site's 15 %, outside the warm-up's 4 deg of heading): held only until the
 * local averages judge, never for good. */
static void warmup_run(double warmup_deg, double motor_s, double field_scale, long *moved, long *caught,
		       double *first_valid_s, long *invalid_after_5s)
{
	static const double motor_ut[3] = { 3.0, -3.5, 2.0 };
	struct pulse_run r = { motor_ut, 0.0, 1000.0, motor_s, true, warmup_deg, field_scale, 1500, 0, 0, 0, 0 };

	pulse_run(&r);
	*moved = r.moved;
	*caught = r.caught;
	*first_valid_s = r.first_valid_s;
	*invalid_after_5s = r.rejected;
}

static void test_warmup_gate(void)
{
	long moved, caught, moved_off, caught_off, after;
	double first_s;

	warmup_run(NAN, 1.0, 1.0, &moved, &caught, &first_s, &after);
	warmup_run(0.0, 1.0, 1.0, &moved_off, &caught_off, &first_s, &after);
	printf("motor running at start-up: %ld samples moved > 2 deg; caught %.1f %% with the warm-up gate, "
	       "%.1f %% without\n", moved, 100.0 * caught / moved, 100.0 * caught_off / moved_off);
	CHECK(moved >= 90);
	CHECK_MSG(caught >= moved * 99 / 100, "warm-up gate caught %ld of %ld", caught, moved);
	CHECK_MSG(caught_off < moved_off / 2, "without it %ld of %ld", caught_off, moved_off);
	CHECK_INT_EQ(after, 0);
	/* clean from the start: published at once */
	warmup_run(NAN, 0.0, 1.0, &moved, &caught, &first_s, &after);
	CHECK_INT_EQ(moved, 0);
	CHECK_NEAR(first_s, 0.0, 1e-9);
	CHECK_INT_EQ(after, 0);
	/* a building's field 8 % off the WMM: held while the local averages learn it (3 s of
	 * data), then published; the motor-free samples teach them although none is published */
	warmup_run(NAN, 0.0, 1.08, &moved, &caught, &first_s, &after);
	printf("field 8 %% above the WMM: first valid heading at %.2f s\n", first_s);
	CHECK(first_s >= 2.9 && first_s <= 3.2);
	CHECK_INT_EQ(after, 0);
}

int main(void)
{
	test_expectation_sources();
	test_gate_functions();
	test_holdoff_timing();
	test_injected(D_FIELD, HEADING_REJECT_FIELD);
	test_injected(D_DIP, HEADING_REJECT_DIP);
	test_injected(D_GRAVITY, HEADING_REJECT_GRAVITY);
	test_injected(D_DISRUPTOR, HEADING_REJECT_DISRUPTOR);
	test_injected(D_SAT_MAG, HEADING_REJECT_SATURATED);
	test_injected(D_SAT_ACCEL, HEADING_REJECT_SATURATED);
	test_rate_jump();
	test_clean_false_rejects();
	test_local_gate_functions();
	test_local_averages();
	test_local_small_disturbance();
	test_heading_effect();
	test_warmup_gate();
	test_sensor_restart();
	test_tilt_frame();
	for (int k = 0; k < 8; k++)
		test_tilt_acceleration(k & 1 ? 2.0 : 0.5, (k & 2) != 0, k & 4 ? 6.0 : 0.0);
	test_tilt_slope_adaptation();
	test_tilt_no_learning_while_gated();
	return check_exit();
}
