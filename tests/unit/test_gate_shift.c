/* test_gate_shift: the sustained-shift detector (gate_shift.h), alone on residuals whose shift
 * the test puts in, and inside the engine on the simulator's drive with an unflagged 5 uT motor
 * at twice datasheet noise, at 50, 100 and 400 Hz.
 *
 * Ground truth: alone, the step's onset and end (the test makes them); in the engine, the
 * heading the same noisy reading gives without the motor's field (the simulator says when the
 * motor runs and what it adds in the body frame). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gate_shift.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"

static const double rates_hz[] = { 50.0, 100.0, 400.0 };

/* 25 uT / -65 deg with 0.6 uT of noise: sigma of |m| 0.6 uT (2.4 %), of the dip 1.4 deg; the
 * drift is 1.5 sigma (over half the local tolerances: 0.5 uT, 1 deg) */
#define FIELD_UT 25.0
#define DIP_DEG -65.0
#define SIGMA_F_UT 0.6
#define SIGMA_D_DEG 1.4

struct shift_run {
	double rate_hz;
	double step_f_sigmas, step_d_sigmas; /* the step, in sigma, from 10 s to 11 s */
	int repeat;                          /* each reading held for this many polls */
	double swing_d_sigmas;               /* a slow swing of the dip (20 s period), in sigma */
	/* results */
	long clean_readings, clean_fired;    /* fresh readings outside the step and 0.1 s after it */
	int first_fired;                     /* fresh readings of the step until the first firing (1 = its first) */
	long step_readings, step_caught;     /* fresh readings of the step from its second on; fired */
	int cleared_after;                   /* fresh readings after the step until quiet */
	unsigned bits;                       /* reject bits seen during the step */
};

/* The detector alone, driven as the engine drives it: the local averages judge, the noise is
 * known, a fresh reading no gate fired on teaches the recent field. */
static void shift_run(struct shift_run *r)
{
	struct gate_config cfg;
	struct gate_shift g;
	struct gate_inputs in;
	uint64_t k = 0;
	long n = lround(60.0 * r->rate_hz);
	bool after = false;

	gate_config_defaults(&cfg);
	gate_shift_reset(&g);
	memset(&in, 0, sizeof(in));
	in.has_local = in.has_noise = true;
	in.local_field_ut = FIELD_UT;
	in.local_dip_deg = DIP_DEG;
	in.field_sigma_ut = SIGMA_F_UT;
	in.dip_sigma_deg = SIGMA_D_DEG;
	r->clean_readings = r->clean_fired = r->step_readings = r->step_caught = 0;
	r->first_fired = r->cleared_after = -1;
	r->bits = 0;
	for (long i = 0, step_n = 0, after_n = 0; i < n; i++) {
		double t = (double)i / r->rate_hz;
		bool fresh = i % r->repeat == 0, step = t >= 10.0 && t < 11.0;
		unsigned fired;

		if (fresh) {
			double swing = r->swing_d_sigmas * SIGMA_D_DEG * sin(2.0 * M_PI * t / 20.0);

			in.field_ut = FIELD_UT + SIGMA_F_UT * sim_noise_gaussian(31, k++, 0) +
				      (step ? r->step_f_sigmas * SIGMA_F_UT : 0.0);
			in.dip_deg = DIP_DEG + swing + SIGMA_D_DEG * sim_noise_gaussian(31, k++, 0) +
				     (step ? r->step_d_sigmas * SIGMA_D_DEG : 0.0);
		}
		fired = gate_shift_update(&g, &cfg, &in, fresh);
		if (fresh)
			gate_shift_learn(&g, &cfg, t, in.field_ut, in.dip_deg, fired == 0);
		if (!fresh || t < 2.0)
			continue;
		if (step) {
			step_n++;
			r->bits |= fired;
			if (fired && r->first_fired < 0)
				r->first_fired = (int)step_n;
			if (step_n >= 2) {
				r->step_readings++;
				r->step_caught += fired != 0;
			}
			after = true;
			continue;
		}
		if (after) {
			after_n++;
			if (!fired && r->cleared_after < 0)
				r->cleared_after = (int)after_n - 1;
			if (t < 11.1)
				continue;
		}
		r->clean_readings++;
		r->clean_fired += fired != 0;
	}
}

static void test_detector_alone(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		/* 4 sigma of |m| for 1 s */
		struct shift_run f = { rates_hz[i], 4.0, 0.0, 1, 0.0, 0, 0, 0, 0, 0, 0, 0 };
		/* no step; the dip swings slowly by 2 sigma (20 s period) */
		struct shift_run sw = { rates_hz[i], 0.0, 0.0, 1, 2.0, 0, 0, 0, 0, 0, 0, 0 };
		/* 3 sigma of the dip only, at 400 Hz each reading held 4 polls (a 100 Hz ODR) */
		struct shift_run d = { rates_hz[i], 0.0, -3.0, rates_hz[i] > 100.0 ? 4 : 1, 0.0, 0, 0, 0, 0, 0, 0, 0 };

		shift_run(&f);
		shift_run(&d);
		shift_run(&sw);
		printf("%3.0f Hz: |m| +4 sigma for 1 s: first fired on reading %d, %ld of %ld readings from the "
		       "second on flagged, quiet %d readings after; clean readings fired %ld of %ld\n", rates_hz[i],
		       f.first_fired, f.step_caught, f.step_readings, f.cleared_after, f.clean_fired,
		       f.clean_readings);
		printf("%3.0f Hz: dip -3 sigma for 1 s: first fired on reading %d, %ld of %ld flagged from the "
		       "second; clean readings fired %ld of %ld\n", rates_hz[i], d.first_fired, d.step_caught,
		       d.step_readings, d.clean_fired, d.clean_readings);
		/* 4 sigma less 1.5 of drift is 2.5 a reading: over the 4-sigma threshold on the second
		 * reading (the noise may delay it by one) */
		CHECK_MSG(f.first_fired >= 1 && f.first_fired <= 3, "first fired on %d", f.first_fired);
		CHECK_MSG(f.step_caught * 100 >= f.step_readings * 99, "%ld of %ld", f.step_caught, f.step_readings);
		CHECK_INT_EQ(f.bits, HEADING_REJECT_FIELD);
		/* the cap (8 sigma) falls by 1.5 sigma a clean reading on average: quiet within a few */
		CHECK_MSG(f.cleared_after >= 0 && f.cleared_after <= 8, "quiet after %d", f.cleared_after);
		/* clean: about once in 10^6 readings a sum */
		CHECK_MSG(f.clean_fired * 10000 <= f.clean_readings, "%ld of %ld", f.clean_fired, f.clean_readings);
		/* a slow swing (0.9 deg/s at most) is followed by the recent field, not summed */
		printf("%3.0f Hz: dip swinging by 2 sigma: fired on %ld of %ld readings\n", rates_hz[i],
		       sw.clean_fired + sw.step_caught, sw.clean_readings + sw.step_readings);
		CHECK_INT_EQ(sw.clean_fired + sw.step_caught, 0);
		/* 3 sigma less 1.5 of drift: the fourth reading, give or take the noise; repeats count once */
		CHECK_MSG(d.first_fired >= 2 && d.first_fired <= 6, "first fired on %d", d.first_fired);
		CHECK_MSG(d.step_caught * 100 >= d.step_readings * 90, "%ld of %ld", d.step_caught, d.step_readings);
		CHECK_INT_EQ(d.bits, HEADING_REJECT_DIP);
		CHECK_MSG(d.clean_fired * 10000 <= d.clean_readings, "%ld of %ld", d.clean_fired, d.clean_readings);
	}
}

/* Quiet until it may judge: no local averages, no noise, or shift_sigmas 0. */
/* default gates, the sums at 0, inputs with the noise known (SIGMA_F_UT, SIGMA_D_DEG) */
static void detector_start(struct gate_config *cfg, struct gate_shift *g, struct gate_inputs *in)
{
	gate_config_defaults(cfg);
	gate_shift_reset(g);
	memset(in, 0, sizeof(*in));
	in->has_noise = true;
	in->field_sigma_ut = SIGMA_F_UT;
	in->dip_sigma_deg = SIGMA_D_DEG;
}

static void test_quiet_until_judging(void)
{
	struct gate_config cfg;
	struct gate_shift g;
	struct gate_inputs in;
	unsigned fired = 0;

	detector_start(&cfg, &g, &in);
	in.local_field_ut = FIELD_UT;
	in.local_dip_deg = DIP_DEG;
	for (int i = 0; i < 200; i++) {
		double t = i * 0.01;

		/* the recent field learns 25 uT for 2 s, then sees 10 sigma more */
		in.field_ut = FIELD_UT + (i >= 150 ? 10.0 * SIGMA_F_UT : 0.0);
		in.dip_deg = DIP_DEG;
		in.has_local = i >= 100 && i < 170;
		fired |= gate_shift_update(&g, &cfg, &in, true) << (i >= 150 && i < 170 ? 0 : 16);
		gate_shift_learn(&g, &cfg, t, in.field_ut, in.dip_deg, i < 150);
	}
	/* it fired only while the local averages judged, and then at once */
	CHECK_INT_EQ(fired, HEADING_REJECT_FIELD);
	cfg.shift_sigmas = 0.0;
	CHECK_INT_EQ(gate_shift_update(&g, &cfg, &in, true), 0);
	cfg.shift_sigmas = 4.0;
	in.has_noise = false;
	CHECK_INT_EQ(gate_shift_update(&g, &cfg, &in, true), 0);
}

/* The warm-up sums alone, against the site's 25 uT / -65 deg (H = 10.6 uT: the warm-up tolerance
 * of 4 deg is 0.74 uT, under the drift of 1.5 sigma = 0.9 uT): clean readings add nothing up; a
 * residual of 4 sigma of |m| fires on its 2nd or 3rd reading (4 - 1.5 = 2.5 sigma a reading
 * against 4), one of 4 sigma of the dip (as a field turn) likewise, with its own bit; quiet once
 * the local averages judge, without the noise, and with the warm-up or shift_sigmas off. */
static void test_warmup_sums(void)
{
	struct gate_config cfg;
	struct gate_shift g;
	struct gate_inputs in;
	uint64_t k = 0;
	long clean_fired = 0;
	int first_f = -1, first_d = -1;

	detector_start(&cfg, &g, &in);
	in.expected_field_ut = FIELD_UT;
	in.has_expected_dip = true;
	in.expected_dip_deg = DIP_DEG;
	for (int i = 0; i < 100000; i++) {
		in.field_ut = FIELD_UT + SIGMA_F_UT * sim_noise_gaussian(41, k++, 0);
		in.dip_deg = DIP_DEG + SIGMA_D_DEG * sim_noise_gaussian(41, k++, 0);
		clean_fired += gate_shift_warmup_update(&g, &cfg, &in, true) != 0;
	}
	printf("warm-up sums: %ld of 100000 clean readings fired\n", clean_fired);
	CHECK_MSG(clean_fired <= 10, "%ld", clean_fired);
	for (int i = 1; i <= 5; i++) {
		in.field_ut = FIELD_UT + 4.0 * SIGMA_F_UT;
		in.dip_deg = DIP_DEG;
		if (gate_shift_warmup_update(&g, &cfg, &in, true) == HEADING_REJECT_FIELD && first_f < 0)
			first_f = i;
	}
	CHECK_MSG(first_f >= 2 && first_f <= 3, "first fired on %d", first_f);
	/* a repeated reading gets the last verdict */
	CHECK_INT_EQ(gate_shift_warmup_update(&g, &cfg, &in, false), HEADING_REJECT_FIELD);
	gate_shift_reset(&g);
	for (int i = 1; i <= 5; i++) {
		in.field_ut = FIELD_UT;
		in.dip_deg = DIP_DEG - 4.0 * SIGMA_D_DEG;
		if (gate_shift_warmup_update(&g, &cfg, &in, true) == HEADING_REJECT_DIP && first_d < 0)
			first_d = i;
	}
	CHECK_MSG(first_d >= 2 && first_d <= 3, "first fired on %d", first_d);
	in.has_local = true;
	CHECK_INT_EQ(gate_shift_warmup_update(&g, &cfg, &in, true), 0);
	in.has_local = false;
	in.has_noise = false;
	CHECK_INT_EQ(gate_shift_warmup_update(&g, &cfg, &in, true), 0);
	in.has_noise = true;
	cfg.warmup_heading_tolerance_deg = 0.0;
	CHECK_INT_EQ(gate_shift_warmup_update(&g, &cfg, &in, true), 0);
	gate_config_defaults(&cfg);
	cfg.shift_sigmas = 0.0;
	CHECK_INT_EQ(gate_shift_warmup_update(&g, &cfg, &in, true), 0);
}

/* The engine on the simulator's drive (turns up to ~30 deg/s, 0.5 deg tilts), twice datasheet
 * noise, bench_gates' unflagged motor: (3, -3.5, 2) uT in the body, 1 s in every 5. */
struct drive_run {
	double field_ut, inclination_deg, rate_hz, shift_sigmas;
	bool motor;
	long moved, caught;    /* from 2 s on, from the second fresh reading of each run of the motor */
	long counted, valid;   /* motor off: from 2 s on, outside the motor and 0.6 s after it */
	long early_moved, early_caught;   /* the motor on from t = 0: moved > 2 deg in 0.6-1 s */
	long early_counted, early_valid;  /* motor off: the first 3 s (the warm-up) */
};

static void drive_run(struct drive_run *r)
{
	static const double motor_ut[3] = { 3.0, -3.5, 2.0 };
	struct heading_engine_config cfg;
	struct heading_reference ref = { true, 0.0, 0.0, r->inclination_deg, r->field_ut, false };
	struct heading_engine e;
	struct sim_params p;
	int repeat = r->rate_hz > 100.0 ? 4 : 1, fresh_on = 0;
	double mag[3] = { 0, 0, 0 }, off_since_s = -10.0;

	sim_params_defaults(&p);
	p.earth_field_ned_ut[0] = r->field_ut * cos(r->inclination_deg * RAD_PER_DEG);
	p.earth_field_ned_ut[1] = 0.0;
	p.earth_field_ned_ut[2] = r->field_ut * sin(r->inclination_deg * RAD_PER_DEG);
	p.mag_noise_ut = 0.6;
	p.motion = SIM_MOTION_DRIVE;
	p.drive_tilt_deg = 0.5;
	p.seed = 11;
	if (r->motor) {
		memcpy(p.disruptor_ut, motor_ut, sizeof(motor_ut));
		p.disruptor_period_s = 5.0;
		p.disruptor_duty = 0.2;
	}
	heading_engine_config_defaults(&cfg);
	cfg.gates.shift_sigmas = r->shift_sigmas;
	heading_engine_init(&e, &cfg, NULL, &ref);
	r->moved = r->caught = r->counted = r->valid = 0;
	r->early_moved = r->early_caught = r->early_counted = r->early_valid = 0;
	for (long i = 0; i < lround(60.0 * r->rate_hz); i++) {
		double t = (double)i / r->rate_hz, without[3];
		struct sim_world_state w;
		struct tilt_solution with_motor, without_motor;
		struct heading_output o;
		struct sample s;
		bool moved;

		sim_world_at(&p, t, &w);
		if (i % repeat == 0) {
			memcpy(mag, w.mag_ut, sizeof(mag));
			fresh_on = w.disruptor_on ? fresh_on + 1 : 0;
		}
		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, mag, sizeof(mag));
		heading_engine_step(&e, &s, false, &o);
		moved = false;
		if (fresh_on > 0) {
			for (int k = 0; k < 3; k++)
				without[k] = mag[k] - motor_ut[k];
			moved = tilt_compensate(mag, w.accel_mps2, &with_motor) == 0 &&
				tilt_compensate(without, w.accel_mps2, &without_motor) == 0 &&
				fabs(angle_diff_deg(with_motor.heading_deg, without_motor.heading_deg)) > 2.0;
		}
		if (t < 3.0 && !r->motor) {
			r->early_counted++;
			r->early_valid += o.valid;
		}
		if (t >= 0.6 && t < 1.0 && moved) {
			r->early_moved++;
			r->early_caught += !o.valid;
		}
		if (t < 2.0)
			continue;
		if (fresh_on > 0) {
			if (moved && fresh_on >= 2) {
				r->moved++;
				r->caught += !o.valid;
			}
			off_since_s = t;
		} else if (t - off_since_s > 0.6) {
			r->counted++;
			r->valid += o.valid;
		}
	}
}

/* the motor with the detector (on), without it (off: shift_sigmas 0), and no motor (clean) */
static void drive_three(double field_ut, double inclination_deg, double rate_hz, struct drive_run *on,
			struct drive_run *off, struct drive_run *clean)
{
	memset(on, 0, sizeof(*on));
	on->field_ut = field_ut;
	on->inclination_deg = inclination_deg;
	on->rate_hz = rate_hz;
	on->shift_sigmas = 4.0;
	on->motor = true;
	*off = *on;
	*clean = *on;
	off->shift_sigmas = 0.0;
	clean->motor = false;
	drive_run(on);
	drive_run(off);
	drive_run(clean);
}

static void test_engine_motor(void)
{
	static const double sites[][2] = { { 51.0, 66.0 }, { 42.0, -13.0 }, { 25.0, -65.0 } };

	for (size_t k = 0; k < sizeof(sites) / sizeof(sites[0]); k++) {
		for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
			struct drive_run on, off, clean;

			drive_three(sites[k][0], sites[k][1], rates_hz[i], &on, &off, &clean);
			printf("%2.0f uT %3.0f deg, 0.6 uT, %3.0f Hz: 5 uT motor, %ld samples moved > 2 deg: caught "
			       "%.2f %% (%.2f %% without the detector); clean drive %.2f %% valid\n", sites[k][0],
			       sites[k][1], rates_hz[i], on.moved, 100.0 * (double)on.caught / (double)on.moved,
			       100.0 * (double)off.caught / (double)off.moved,
			       100.0 * (double)clean.valid / (double)clean.counted);
			CHECK(on.moved > 100);
			CHECK_MSG(on.caught * 100 >= on.moved * 99, "caught %ld of %ld", on.caught, on.moved);
			CHECK_MSG(clean.valid * 100 >= clean.counted * 99, "valid %ld of %ld", clean.valid, clean.counted);
		}
	}
}

/* The first second: the motor runs from t = 0, before the local averages (3 s) and the recent
 * field know the site, so only the site's field (the WMM) says it is there. 42 uT / -13 deg at
 * 0.6 uT: the motor moves |m| by ~2.6 uT, under the warm-up gate's 4 deg of heading effect
 * (2.9 uT), and the heading by ~5 deg (bench_gates: 16 of the cell's 27 misses were there).
 * From 0.6 s on (the noise is known after 25 fresh pairs: 0.5 s at 50 Hz) the warm-up sums
 * (gate_shift.h) must hold >= 99 % of the samples it moved > 2 deg (truth: the same reading
 * without the motor's field); with them off (shift_sigmas 0) the warm-up gate held 80-85 %. A
 * clean drive's warm-up still publishes >= 99 % of its first 3 s less what the noise estimate
 * needs (the first 0.5 s at most). */
static void test_engine_first_second(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct drive_run on, off, clean;

		drive_three(42.0, -13.0, rates_hz[i], &on, &off, &clean);
		printf("42 uT -13 deg, 0.6 uT, %3.0f Hz, motor on from t = 0: %ld samples in 0.6-1 s moved > 2 deg: "
		       "held %.2f %% (%.2f %% without the sums); clean drive's first 3 s %.2f %% valid\n", rates_hz[i],
		       on.early_moved, 100.0 * (double)on.early_caught / (double)on.early_moved,
		       100.0 * (double)off.early_caught / (double)off.early_moved,
		       100.0 * (double)clean.early_valid / (double)clean.early_counted);
		CHECK(on.early_moved * 2 >= lround(0.4 * rates_hz[i]));
		CHECK_MSG(on.early_caught * 100 >= on.early_moved * 99, "held %ld of %ld", on.early_caught, on.early_moved);
		CHECK_MSG(off.early_caught * 100 < off.early_moved * 99, "without the sums held %ld of %ld", off.early_caught,
			  off.early_moved);
		CHECK_MSG(clean.early_valid * 100 >= lround(2.5 * rates_hz[i]) * 99, "valid %ld of %ld", clean.early_valid,
			  clean.early_counted);
	}
}

int main(void)
{
	test_detector_alone();
	test_quiet_until_judging();
	test_warmup_sums();
	test_engine_motor();
	test_engine_first_second();
	return check_exit();
}
