/* test_gate_step: a step of the body-frame field and its episode (gate_step.h), on its own
 * and in the engine on the simulator's drive, at 50, 100 and 400 Hz.
 *
 * Ground truth: on its own, the test makes the body field (a level robot turning, isotropic
 * white noise per axis) and knows the step; in the engine, the heading the same sample has
 * without the pulse (added in the sensor frame, so it is subtracted exactly) is what the
 * pulse does, and a clean twin run (the same noise, no pulse) is what the gates cost. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gate_step.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"

static const double rates_hz[] = { 50.0, 100.0, 400.0 };

/* the body field of a level robot turning at turn_dps (FLU, north at -heading), plus step_ut
 * while on, plus noise: 51 uT / 66 deg */
static void body_field(double t, double turn_dps, bool on, const double step_ut[3], double sigma_ut, uint64_t *k,
		       double out[3])
{
	double h = turn_dps * t * RAD_PER_DEG, inc = 66.0 * RAD_PER_DEG;

	out[0] = 51.0 * cos(inc) * cos(h);
	out[1] = 51.0 * cos(inc) * sin(h);
	out[2] = -51.0 * sin(inc);
	for (int j = 0; j < 3; j++)
		out[j] += (on ? step_ut[j] : 0.0) + sigma_ut * sim_noise_gaussian(41, (*k)++, 0);
}

struct step_run {
	double rate_hz, turn_dps, step_ut[3], on_s, off_s; /* off_s <= on_s: stays */
	/* results */
	long on_readings, held_on;   /* readings while the step is on; of them held */
	long off_readings, held_off; /* from off_s + 0.1 s on (after the confirmation) */
	long held_from_off;          /* readings held from off_s to off_s + 0.1 s */
	double released_s;           /* a step that stays: the first reading not held after on_s */
	double step_ut_at_on[3];     /* d, 0.2 s after on_s */
	bool episode;                /* an episode opened */
};

static void step_run(struct step_run *r)
{
	static const double up[3] = { 0.0, 0.0, STANDARD_GRAVITY_MPS2 };
	const double ref_field_ut = 51.0, ref_dip_deg = 66.0;
	struct gate_config cfg;
	struct gate_step g;
	uint64_t k = 0;

	gate_config_defaults(&cfg);
	gate_step_reset(&g);
	r->on_readings = r->held_on = r->off_readings = r->held_off = r->held_from_off = 0;
	r->released_s = NAN;
	r->episode = false;
	memset(r->step_ut_at_on, 0, sizeof(r->step_ut_at_on));
	for (long i = 0; i < lround(12.0 * r->rate_hz); i++) {
		double t = (double)i / r->rate_hz, m[3];
		bool stays = r->off_s <= r->on_s, on = t >= r->on_s && (stays || t < r->off_s);
		unsigned fired;

		body_field(t, r->turn_dps, on, r->step_ut, 0.3, &k, m);
		fired = gate_step_update(&g, &cfg, t, m, up, ref_field_ut, ref_dip_deg, false, true);
		r->episode |= g.state == GATE_STEP_EPISODE;
		if (fabs(t - (r->on_s + 0.2)) < 0.5 / r->rate_hz)
			memcpy(r->step_ut_at_on, g.step_ut, sizeof(r->step_ut_at_on));
		if (on) {
			r->on_readings++;
			r->held_on += fired != 0;
			if (stays && !fired && isnan(r->released_s))
				r->released_s = t - r->on_s;
		} else if (!stays && t >= r->off_s && t < r->off_s + 0.1) {
			r->held_from_off += fired != 0;
		} else if (!stays && t >= r->off_s + 0.1) {
			r->off_readings++;
			r->held_off += fired != 0;
		}
	}
}

/* A 5 uT step along body y for 1 s while turning at 30 deg/s: held from its first reading to
 * its last, d estimated within 3 sigma of the mean of the n readings after the onset (0.3 uT
 * per axis, sqrt(3/n) of it in 3-D; n = 2, 4, 16) plus 0.1 uT of prediction, and the readings
 * after it are not held (it steps back). */
static void test_step_and_back(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct step_run r = { rates_hz[i], 30.0, { 0.0, 5.0, 0.0 }, 5.0, 6.0, 0, 0, 0, 0, 0, 0, { 0 }, false };
		double err[3], n = fmax(2.0, 0.04 * rates_hz[i]), tol_ut = 3.0 * 0.3 * sqrt(3.0 / n) + 0.1;

		step_run(&r);
		vec3_sub(r.step_ut_at_on, r.step_ut, err);
		printf("%3.0f Hz: 5 uT for 1 s while turning: held %ld of %ld, d off by %.2f uT, %ld held after it\n",
		       rates_hz[i], r.held_on, r.on_readings, vec3_norm(err), r.held_from_off + r.held_off);
		CHECK_INT_EQ(r.held_on, r.on_readings);
		CHECK_MSG(vec3_norm(err) < tol_ut, "d off by %.2f uT, tolerance %.2f", vec3_norm(err), tol_ut);
		CHECK_INT_EQ(r.held_from_off, 0);
		CHECK_INT_EQ(r.held_off, 0);
	}
}

/* A one-reading spike of 10 uT: that reading held, no episode (d is the mean of the readings
 * after the onset). */
static void test_spike(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct step_run r = { rates_hz[i], 30.0, { 6.0, 8.0, 0.0 }, 5.0, 5.0 + 0.5 / rates_hz[i],
				      0, 0, 0, 0, 0, 0, { 0 }, false };

		step_run(&r);
		CHECK_INT_EQ(r.on_readings, 1);
		CHECK_INT_EQ(r.held_on, 1);
		CHECK(!r.episode);
		CHECK_INT_EQ(r.held_from_off + r.held_off, 0);
	}
}

/* A step that could move no heading by more than 1.5 deg (0.4 uT horizontal against 20.7 uT:
 * 1.1 deg at most) opens no episode; 0.4 uT is 1.3 sigma of the noise, so most readings do
 * not even look (and those that do are confirmed clean). */
static void test_small_step(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct step_run r = { rates_hz[i], 30.0, { 0.0, 0.4, 0.0 }, 5.0, 6.0, 0, 0, 0, 0, 0, 0, { 0 }, false };

		step_run(&r);
		CHECK(!r.episode);
		CHECK_MSG(r.held_on * 50 <= r.on_readings, "held %ld of %ld", r.held_on, r.on_readings);
	}
}

/* A step that stays: held step_hold_s, then the field is taken as it is. */
static void test_stays(void)
{
	struct gate_config cfg;

	gate_config_defaults(&cfg);
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct step_run r = { rates_hz[i], 30.0, { 0.0, 5.0, 0.0 }, 5.0, 0.0, 0, 0, 0, 0, 0, 0, { 0 }, false };

		step_run(&r);
		printf("%3.0f Hz: 5 uT that stays: released %.3f s after its onset\n", rates_hz[i], r.released_s);
		CHECK_NEAR(r.released_s, cfg.step_hold_s, 1.5 / rates_hz[i]);
	}
}

/* The most a step can move the heading, level: asin(|d_h| / |c_h|). */
static void test_effect_max(void)
{
	const double up[3] = { 0.0, 0.0, 9.8 }, clean[3] = { 20.0, 0.0, -45.0 };
	const double across[3] = { 0.0, 5.0, 0.0 }, vertical[3] = { 0.0, 0.0, 30.0 }, big[3] = { 30.0, 0.0, 0.0 };

	CHECK_NEAR(gate_step_effect_max_deg(across, clean, up), asin(0.25) * DEG_PER_RAD, 1e-9);
	CHECK_NEAR(gate_step_effect_max_deg(vertical, clean, up), 0.0, 1e-9);
	CHECK_NEAR(gate_step_effect_max_deg(big, clean, up), 90.0, 1e-9);
}

/* The simulator's drive (turns up to 31 deg/s, 0.5 deg of pitch and roll) with its disruptor:
 * 5 uT along body y, on 1 s in 5 from t = 0 (square wave), at a site and noise. */
struct drive_run {
	double field_ut, inclination_deg, noise_ut, rate_hz;
	/* results, from 2 s on (the first pulse is on from t = 0, before anything is known) */
	long moved, caught;      /* samples moved > 2 deg from a pulse's second reading on; flagged */
	long clean, clean_valid; /* the clean twin's samples; of them valid */
	long bad;                /* disturbed run: valid yet > 2 deg from the truth */
	long clean_episodes;     /* the clean twin: readings inside an episode */
};

static void sim_for(const struct drive_run *r, bool disturbed, struct sim_params *p)
{
	sim_params_defaults(p);
	p->earth_field_ned_ut[0] = r->field_ut * cos(r->inclination_deg * RAD_PER_DEG);
	p->earth_field_ned_ut[1] = 0.0;
	p->earth_field_ned_ut[2] = r->field_ut * sin(r->inclination_deg * RAD_PER_DEG);
	p->mag_noise_ut = r->noise_ut;
	p->motion = SIM_MOTION_DRIVE;
	p->seed = 7;
	p->drive_tilt_deg = 0.5;
	if (disturbed) {
		p->disruptor_ut[1] = 5.0;
		p->disruptor_period_s = 5.0;
		p->disruptor_duty = 0.2;
	}
}

static void drive_run(struct drive_run *r)
{
	struct sim_params dist, clean;
	struct heading_reference ref;
	struct heading_engine_config cfg;
	struct heading_engine e_dist, e_clean;
	bool was_on = false;

	sim_for(r, true, &dist);
	sim_for(r, false, &clean);
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = r->field_ut;
	ref.inclination_deg = r->inclination_deg;
	heading_engine_config_defaults(&cfg);
	heading_engine_init(&e_dist, &cfg, NULL, &ref);
	heading_engine_init(&e_clean, &cfg, NULL, &ref);
	r->moved = r->caught = r->clean = r->clean_valid = r->bad = r->clean_episodes = 0;
	for (long i = 0; i < lround(60.0 * r->rate_hz); i++) {
		double t = (double)i / r->rate_hz;
		struct sim_world_state wd, wc;
		struct tilt_solution td, tc;
		struct heading_output od, oc;
		struct sample sd, sc;
		bool second;

		sim_world_at(&dist, t, &wd);
		sim_world_at(&clean, t, &wc);
		memset(&sd, 0, sizeof(sd));
		sd.t_s = t;
		sd.has_accel = sd.has_mag = true;
		memcpy(sd.accel_mps2, wd.accel_mps2, sizeof(sd.accel_mps2));
		memcpy(sd.mag_ut, wd.mag_ut, sizeof(sd.mag_ut));
		sc = sd;
		memcpy(sc.accel_mps2, wc.accel_mps2, sizeof(sc.accel_mps2));
		memcpy(sc.mag_ut, wc.mag_ut, sizeof(sc.mag_ut));
		heading_engine_step(&e_dist, &sd, false, &od);
		heading_engine_step(&e_clean, &sc, false, &oc);
		second = wd.disruptor_on && was_on;
		was_on = wd.disruptor_on;
		if (t < 2.0 || tilt_compensate(sd.mag_ut, sd.accel_mps2, &td) != 0 ||
		    tilt_compensate(sc.mag_ut, sc.accel_mps2, &tc) != 0)
			continue;
		r->clean++;
		r->clean_valid += oc.valid;
		r->clean_episodes += e_clean.step.state == GATE_STEP_EPISODE;
		r->bad += od.valid && fabs(angle_diff_deg(od.heading_mag_deg, tc.heading_deg)) > 2.0;
		if (second && fabs(angle_diff_deg(td.heading_deg, tc.heading_deg)) > 2.0) {
			r->moved++;
			r->caught += !od.valid;
		}
	}
}

/* At three sites, datasheet noise and twice it, 50, 100 and 400 Hz: >= 99 % of the samples
 * the pulses move by more than 2 deg flagged from each pulse's second reading on, published
 * wrong <= 0.5 %, the clean twin >= 99 % valid and in no episode. */
static void test_drive_pulses(void)
{
	static const double sites[][2] = { { 51.0, 66.0 }, { 42.0, -13.0 }, { 25.0, -65.0 } };
	static const double noises_ut[] = { 0.3, 0.6 };

	for (size_t s = 0; s < sizeof(sites) / sizeof(sites[0]); s++)
		for (size_t n = 0; n < sizeof(noises_ut) / sizeof(noises_ut[0]); n++)
			for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
				struct drive_run r = { sites[s][0], sites[s][1], noises_ut[n], rates_hz[i], 0, 0, 0, 0, 0, 0 };

				drive_run(&r);
				printf("%2.0f uT / %3.0f deg, %.1f uT, %3.0f Hz: caught %.2f %% of %ld; clean valid %.2f %%; "
				       "published wrong %.2f %%\n", sites[s][0], sites[s][1], noises_ut[n], rates_hz[i],
				       100.0 * (double)r.caught / (double)r.moved, r.moved,
				       100.0 * (double)r.clean_valid / (double)r.clean, 100.0 * (double)r.bad / (double)r.clean);
				CHECK(r.moved > 5 * (long)rates_hz[i]);
				CHECK_MSG(r.caught * 100 >= r.moved * 99, "caught %ld of %ld", r.caught, r.moved);
				CHECK_MSG(r.clean_valid * 100 >= r.clean * 99, "clean valid %ld of %ld", r.clean_valid, r.clean);
				CHECK_MSG(r.bad * 200 <= r.clean, "published wrong %ld of %ld", r.bad, r.clean);
				CHECK_INT_EQ(r.clean_episodes, 0);
			}
}

int main(void)
{
	test_effect_max();
	test_step_and_back();
	test_spike();
	test_small_step();
	test_stays();
	test_drive_pulses();
	return check_exit();
}
