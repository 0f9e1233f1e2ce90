/* test_gate_noise: the online noise estimate (gate_noise.h) inside the engine against the
 * noise the test puts in, and the tolerances it gives the gates.
 *
 * Ground truth: isotropic white noise sigma per axis on the magnetometer moves |m| by sigma
 * and the dip by sigma/|B| radians (accel noise 0 here, so the dip's noise is the mag's). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gate_noise.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"

/* the simulator's counter-based Gaussian: every draw its own index */
static uint64_t noise_index;

static double rng_gauss(void)
{
	return sim_noise_gaussian(12, noise_index++, 0);
}

struct run {
	double field_ut, inclination_deg, sigma_ut, rate_hz;
	int repeat;              /* each mag reading held for this many polls */
	double tilt_deg;         /* slow 0.5 Hz pitching (a manoeuvre, not noise) */
	double pulse_ut[3];      /* a disturbance in the body frame from 8 to 9 s */
	/* results */
	bool has_noise;
	double field_sigma_ut, dip_sigma_deg;
	long counted, valid;     /* after 2 s, outside the pulse and 1 s after it */
	long moved, caught;      /* pulse samples whose heading it moved > 2 deg; flagged */
};

/* A body turning at 20 deg/s for 15 s; the engine's estimate and verdicts. */
static void run_engine(struct run *r)
{
	struct heading_engine_config cfg;
	struct heading_reference ref = { true, 0.0, 0.0, r->inclination_deg, r->field_ut, false };
	struct heading_engine e;
	struct heading_output o;
	double inc = r->inclination_deg * RAD_PER_DEG, mag[3] = { 0, 0, 0 }, clean[3] = { 0, 0, 0 };

	heading_engine_config_defaults(&cfg);
	heading_engine_init(&e, &cfg, NULL, &ref);
	r->counted = r->valid = r->moved = r->caught = 0;
	for (long i = 0; i < lround(15.0 * r->rate_hz); i++) {
		double t = (double)i / r->rate_hz, h = 20.0 * t * RAD_PER_DEG;
		double p = r->tilt_deg * sin(2.0 * M_PI * 0.5 * t) * RAD_PER_DEG;
		bool pulse = t >= 8.0 && t < 9.0;
		struct tilt_solution with, without;
		struct sample s;

		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		/* pitch p: gravity and the field both seen from a body pitched nose up */
		s.accel_mps2[0] = STANDARD_GRAVITY_MPS2 * sin(p);
		s.accel_mps2[2] = STANDARD_GRAVITY_MPS2 * cos(p);
		if (i % r->repeat == 0) {
			double n = r->field_ut * cos(inc), d = r->field_ut * sin(inc);
			double x = n * cos(h), y = n * sin(h);   /* level body frame, FLU: y left */

			clean[0] = x * cos(p) - d * sin(p) + r->sigma_ut * rng_gauss();
			clean[1] = y + r->sigma_ut * rng_gauss();
			clean[2] = -(x * sin(p) + d * cos(p)) + r->sigma_ut * rng_gauss();
		}
		for (int k = 0; k < 3; k++)
			mag[k] = clean[k] + (pulse ? r->pulse_ut[k] : 0.0);
		memcpy(s.mag_ut, mag, sizeof(mag));
		heading_engine_step(&e, &s, false, &o);
		if (pulse) {
			tilt_compensate(mag, s.accel_mps2, &with);
			tilt_compensate(clean, s.accel_mps2, &without);
			if (fabs(angle_diff_deg(with.heading_deg, without.heading_deg)) > 2.0) {
				r->moved++;
				r->caught += !o.valid;
			}
		} else if (t >= 2.0 && !(t >= 8.0 && t < 10.0)) {
			r->counted++;
			r->valid += o.valid;
		}
	}
	r->has_noise = gate_noise_sigma(&e.noise, &r->field_sigma_ut, &r->dip_sigma_deg);
}

static bool estimate(double field_ut, double inclination_deg, double sigma_ut, double rate_hz, int repeat,
		     double tilt_deg, double *field_sigma_ut, double *dip_sigma_deg)
{
	struct run r = { field_ut, inclination_deg, sigma_ut, rate_hz, repeat, tilt_deg, { 0, 0, 0 }, false, 0, 0,
			 0, 0, 0, 0 };

	run_engine(&r);
	*field_sigma_ut = r.field_sigma_ut;
	*dip_sigma_deg = r.dip_sigma_deg;
	return r.has_noise;
}

static void check_estimate(double field_ut, double inclination_deg, double sigma_ut, double rate_hz, int repeat,
			   double tilt_deg)
{
	double f = NAN, d = NAN, dip_truth = sigma_ut / field_ut * DEG_PER_RAD;

	CHECK(estimate(field_ut, inclination_deg, sigma_ut, rate_hz, repeat, tilt_deg, &f, &d));
	printf("%4.0f uT %4.0f deg, sigma %.2f uT, %3.0f Hz, each reading x%d, tilt %.0f deg: |m| %.3f uT "
	       "(truth %.3f), dip %.3f deg (truth %.3f)\n", field_ut, inclination_deg, sigma_ut, rate_hz, repeat,
	       tilt_deg, f, sigma_ut, d, dip_truth);
	/* 15 % (the estimate averages ~20 s of data: its own scatter is ~2 %; the clamp and
	 * the engine's 5 Hz accel low-pass bias it by a few %) */
	CHECK_NEAR(f, sigma_ut, 0.15 * sigma_ut);
	CHECK_NEAR(d, dip_truth, 0.15 * dip_truth);
}

static void test_estimate_matches_noise(void)
{
	/* datasheet noise and twice it, at the three sites of bench_availability */
	check_estimate(51.0, 66.0, 0.3, 100.0, 1, 0.0);
	check_estimate(42.0, -13.0, 0.3, 50.0, 1, 0.0);
	check_estimate(25.0, -65.0, 0.3, 100.0, 1, 0.0);
	check_estimate(25.0, -65.0, 0.6, 100.0, 1, 0.0);
	/* 400 Hz polling of a 100 Hz magnetometer: repeats are not noise-free readings */
	check_estimate(25.0, -65.0, 0.6, 400.0, 4, 0.0);
	/* a manoeuvre that tilts by 3 deg at 0.5 Hz is not noise */
	check_estimate(51.0, 66.0, 0.3, 100.0, 1, 3.0);
}

static void test_tolerances_follow_noise(void)
{
	struct gate_config cfg, eff;
	struct gate_inputs in;

	gate_config_defaults(&cfg);
	memset(&in, 0, sizeof(in));
	in.expected_field_ut = 25.0;
	in.has_expected_dip = true;
	in.expected_dip_deg = -65.0;
	/* no estimate yet: the configured values */
	gate_config_for_noise(&cfg, &in, &eff);
	CHECK_NEAR(eff.local_field_tolerance_pct, 4.0, 1e-12);
	CHECK_NEAR(eff.rate_allowance_deg, 5.0, 1e-12);
	/* 0.6 uT at 25 uT: 5 sigma is 12 % of the field; dip 1.375 deg -> 6.9 deg; the heading
	 * 1.375 / cos 65 = 3.25 deg -> allowance 5 sqrt2 x 3.25 = 23 deg */
	in.has_noise = true;
	in.field_sigma_ut = 0.6;
	in.dip_sigma_deg = 1.375;
	gate_config_for_noise(&cfg, &in, &eff);
	CHECK_NEAR(eff.local_field_tolerance_pct, 12.0, 1e-9);
	CHECK_NEAR(eff.field_tolerance_pct, 15.0, 1e-12);   /* the floor stands */
	CHECK_NEAR(eff.local_dip_tolerance_deg, 6.875, 1e-9);
	CHECK_NEAR(eff.dip_tolerance_deg, 6.875, 1e-9);
	CHECK_NEAR(eff.rate_allowance_deg, 5.0 * M_SQRT2 * 1.375 / cos(65.0 * RAD_PER_DEG), 1e-9);
	/* small noise: the configured values are floors */
	in.field_sigma_ut = 0.05;
	in.dip_sigma_deg = 0.05;
	gate_config_for_noise(&cfg, &in, &eff);
	CHECK_NEAR(eff.local_field_tolerance_pct, 4.0, 1e-12);
	CHECK_NEAR(eff.local_dip_tolerance_deg, 2.0, 1e-12);
	CHECK_NEAR(eff.rate_allowance_deg, 5.0, 1e-12);
	/* noise_sigmas 0: off */
	cfg.noise_sigmas = 0.0;
	in.field_sigma_ut = 0.6;
	gate_config_for_noise(&cfg, &in, &eff);
	CHECK_NEAR(eff.local_field_tolerance_pct, 4.0, 1e-12);
	/* a 15 % jump still fires at 25 uT and 0.6 uT of noise (12 %) */
	cfg.noise_sigmas = 5.0;
	in.has_local = true;
	in.local_field_ut = 25.0;
	in.local_dip_deg = -65.0;
	in.field_ut = 25.0 * 1.15;
	in.dip_deg = -65.0;
	in.gravity_mps2 = STANDARD_GRAVITY_MPS2;
	CHECK_INT_EQ(gate_evaluate_all(&cfg, &in), HEADING_REJECT_FIELD);
	in.field_ut = 25.0 * 1.10;
	CHECK_INT_EQ(gate_evaluate_all(&cfg, &in), 0);
}

/* The point of it: at 25 uT with twice datasheet noise clean samples are published (the
 * fixed tolerances held 95-99 % of them, bench_availability), and a disturbance that moves
 * the heading is still flagged: 8 uT (a third of the field) for 1 s. */
static void test_available_and_catching(void)
{
	static const double rates_hz[] = { 50.0, 100.0, 400.0 };

	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct run r = { 25.0, -65.0, 0.6, rates_hz[i], rates_hz[i] > 100.0 ? 4 : 1, 1.0, { 4.0, -6.0, 4.0 },
				 false, 0, 0, 0, 0, 0, 0 };

		run_engine(&r);
		printf("25 uT, 0.6 uT noise, %3.0f Hz: %.2f %% of clean samples valid; %ld of %ld samples the "
		       "8 uT pulse moved > 2 deg flagged\n", rates_hz[i], 100.0 * (double)r.valid / (double)r.counted,
		       r.caught, r.moved);
		CHECK(r.counted > 0 && r.moved > 0);
		CHECK_MSG(r.valid * 100 >= r.counted * 99, "%ld of %ld valid", r.valid, r.counted);
		CHECK_MSG(r.caught * 100 >= r.moved * 99, "%ld of %ld caught", r.caught, r.moved);
	}
}

/* The ceiling. Vibration or a failing sensor inflates the noise estimate (here 3 uT and 3 deg
 * of dip per sample at 51 uT / 66 deg, ten times datasheet noise); 5 sigma of that would
 * loosen the local dip tolerance to 15 deg and the field ones to 29 %, and a disturbance that
 * turns the field 13 deg down in the meridian and adds 1.5 uT across it would pass, though it
 * moves the heading by 2.9 deg (ground truth from the vectors through tilt_compensate). At
 * noise_max_factor 6 the tolerances stop at 12 deg and 24 %, the gate fires, and
 * gate_config_for_noise says the ceiling bound. At datasheet noise the ceiling is not reached. */
static void test_noise_ceiling(void)
{
	const double b = 51.0, inc = 66.0, turned = inc - 13.0;
	const double level_acc[3] = { 0.0, 0.0, STANDARD_GRAVITY_MPS2 }; /* FLU at rest, facing north */
	double clean_m[3] = { b * cos(inc * RAD_PER_DEG), 0.0, -b * sin(inc * RAD_PER_DEG) };
	double dist_m[3] = { b * cos(turned * RAD_PER_DEG), 1.5, -b * sin(turned * RAD_PER_DEG) };
	struct tilt_solution clean, dist;
	struct gate_config cfg, eff;
	struct gate_inputs in;

	CHECK_INT_EQ(tilt_compensate(clean_m, level_acc, &clean), 0);
	CHECK_INT_EQ(tilt_compensate(dist_m, level_acc, &dist), 0);
	CHECK(fabs(angle_diff_deg(dist.heading_deg, clean.heading_deg)) > 2.0);
	gate_config_defaults(&cfg);
	CHECK_NEAR(cfg.noise_max_factor, 6.0, 1e-12);
	memset(&in, 0, sizeof(in));
	in.expected_field_ut = b;
	in.has_expected_dip = true;
	in.expected_dip_deg = inc;
	in.has_local = true;
	in.local_field_ut = clean.field_ut;
	in.local_dip_deg = clean.dip_deg;
	in.field_ut = dist.field_ut;
	in.dip_deg = dist.dip_deg;
	in.gravity_mps2 = STANDARD_GRAVITY_MPS2;
	in.has_noise = true;
	in.field_sigma_ut = 3.0;
	in.dip_sigma_deg = 3.0;

	CHECK(gate_config_for_noise(&cfg, &in, &eff));
	CHECK_NEAR(eff.local_dip_tolerance_deg, 12.0, 1e-9);
	CHECK_NEAR(eff.dip_tolerance_deg, 15.0, 1e-9);      /* 6 x 5 = 30 deg is above 15: not bound */
	CHECK_NEAR(eff.local_field_tolerance_pct, 24.0, 1e-9);
	CHECK_NEAR(eff.field_tolerance_pct, 100.0 * 5.0 * 3.0 / clean.field_ut, 1e-6);
	CHECK_NEAR(eff.rate_allowance_deg, 30.0, 1e-9);
	CHECK_INT_EQ(gate_evaluate_all(&cfg, &in), HEADING_REJECT_DIP);

	/* without the ceiling the same disturbance passes: the test can fail */
	cfg.noise_max_factor = 0.0;
	CHECK(!gate_config_for_noise(&cfg, &in, &eff));
	CHECK_NEAR(eff.local_dip_tolerance_deg, 15.0, 1e-9);
	CHECK_INT_EQ(gate_evaluate_all(&cfg, &in), 0);

	/* datasheet noise (0.3 uT, 0.35 deg): nothing near the ceiling, the floors stand */
	cfg.noise_max_factor = 6.0;
	in.field_sigma_ut = 0.3;
	in.dip_sigma_deg = 0.35;
	CHECK(!gate_config_for_noise(&cfg, &in, &eff));
	CHECK_NEAR(eff.local_dip_tolerance_deg, 2.0, 1e-12);
	CHECK_INT_EQ(gate_evaluate_all(&cfg, &in), HEADING_REJECT_DIP);
}

/* In the engine: the counter of samples on which the ceiling bound (status shows it). 25 uT
 * with 3 uT of noise per axis (ten times datasheet): the noise asks for more than 6 x on
 * many samples once the estimate is ready; at 0.3 uT on none. */
static unsigned long ceiling_samples(double sigma_ut)
{
	struct heading_engine e;
	struct heading_reference ref;
	struct heading_output o;
	const double inc = -65.0 * RAD_PER_DEG, b = 25.0;
	const double level_acc[3] = { 0.0, 0.0, STANDARD_GRAVITY_MPS2 };

	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = b;
	ref.inclination_deg = inc * DEG_PER_RAD;
	heading_engine_init(&e, NULL, NULL, &ref);
	noise_index = 0;
	for (int i = 0; i < 1000; i++) {
		struct sample s;

		memset(&s, 0, sizeof(s));
		s.t_s = i * 0.01;
		s.has_accel = s.has_mag = true;
		memcpy(s.accel_mps2, level_acc, sizeof(level_acc));
		s.mag_ut[0] = b * cos(inc) + sigma_ut * rng_gauss();
		s.mag_ut[1] = sigma_ut * rng_gauss();
		s.mag_ut[2] = -b * sin(inc) + sigma_ut * rng_gauss();
		heading_engine_step(&e, &s, false, &o);
	}
	return e.counters.noise_ceiling;
}

static void test_noise_ceiling_counted(void)
{
	unsigned long quiet = ceiling_samples(0.3), loud = ceiling_samples(3.0);

	printf("noise ceiling bound on %lu of 1000 samples at 0.3 uT, %lu at 3 uT (25 uT site)\n", quiet, loud);
	CHECK_INT_EQ(quiet, 0);
	CHECK_MSG(loud >= 300, "%lu", loud);  /* measured 440: the estimate is ready after 1 s */
}

int main(void)
{
	test_estimate_matches_noise();
	test_available_and_catching();
	test_tolerances_follow_noise();
	test_noise_ceiling();
	test_noise_ceiling_counted();
	return check_exit();
}
