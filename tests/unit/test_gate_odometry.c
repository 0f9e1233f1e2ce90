/* test_gate_odometry: the yaw gate (gate_odometry.h) on its own, and in the engine on the
 * simulator (sim_world) with its ground truth: a 5 uT field across the horizontal field, which
 * |m| and the dip cannot see, is caught with odometry and not without; clean fast turns and
 * odometry within the stated error are not held; a disturbance that stays is held for yaw_hold_s
 * and then published. The truth of what a disturbance does: the heading of the same sample
 * without it (it is added in the sensor frame, so it is subtracted exactly). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gate_odometry.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"

#define RATE_HZ 100.0
#define ODOMETRY_HZ 50.0
/* the first pulse starts with the run, before anything is trusted: no gate can know it */
#define MID_RUN_S 2.0

static void test_propagate_and_allowance(void)
{
	struct gate_odometry_config cfg;
	struct gate_odometry g;
	double t = 0.0;

	gate_odometry_config_defaults(&cfg);
	gate_odometry_reset(&g);
	/* nothing to judge before a trusted heading */
	CHECK(isnan(gate_odometry_allowance_deg(&g, &cfg, 0.0, 1.0, 5.0)));
	gate_odometry_update(&g, &cfg, 0.0, 100.0, true);
	CHECK(g.have);
	CHECK_NEAR(g.reference_deg, 100.0, 1e-12);
	/* 1 s of 10 deg/s counterclockwise: the heading (clockwise) goes down by 10 deg; the
	 * budget grows by (1 deg/s + 5 % of 10 deg/s) x 1 s */
	for (int i = 1; i <= 100; i++) {
		t = i / RATE_HZ;
		gate_odometry_propagate(&g, &cfg, t, 10.0);
	}
	CHECK_NEAR(g.reference_deg, 90.0, 1e-9);
	CHECK_NEAR(g.budget_deg, 1.5, 1e-9);
	/* allowance = k sigma sqrt(1 + v) + budget; the seed alone: v = 1 */
	CHECK_NEAR(gate_odometry_allowance_deg(&g, &cfg, t, 0.8, 5.0), 5.0 * 0.8 * M_SQRT2 + 1.5, 1e-9);
	/* a noise estimate of ~0 (noise-free data): the floor */
	CHECK_NEAR(gate_odometry_allowance_deg(&g, &cfg, t, 0.0, 5.0), 1.5 + 1.5, 1e-9);
	/* no noise estimate yet: the gate does not judge */
	CHECK(isnan(gate_odometry_allowance_deg(&g, &cfg, t, NAN, 5.0)));
	/* a trusted heading pulls the reference: the seed and it weigh alike (v = 1/2) */
	gate_odometry_update(&g, &cfg, t, 92.0, true);
	CHECK_NEAR(g.reference_deg, 91.0, 1e-9);
	CHECK_NEAR(g.reference_var, 0.5, 1e-12);
	CHECK_NEAR(g.budget_deg, 0.75, 1e-9);
	/* across 0/360 */
	gate_odometry_reset(&g);
	gate_odometry_update(&g, &cfg, 0.0, 359.0, true);
	gate_odometry_propagate(&g, &cfg, 0.1, -20.0);
	CHECK_NEAR(g.reference_deg, 1.0, 1e-9);
	/* past hold_s without a trusted heading: quiet, and the next trusted one re-anchors */
	gate_odometry_propagate(&g, &cfg, 0.1 + cfg.hold_s, 0.0);
	CHECK(isnan(gate_odometry_allowance_deg(&g, &cfg, 0.1 + cfg.hold_s, 1.0, 5.0)));
	gate_odometry_update(&g, &cfg, 0.1 + cfg.hold_s, 50.0, true);
	CHECK_NEAR(g.reference_deg, 50.0, 1e-12);
	CHECK_NEAR(g.budget_deg, 0.0, 1e-12);
	CHECK(!isnan(gate_odometry_allowance_deg(&g, &cfg, 0.1 + cfg.hold_s, 1.0, 5.0)));
	/* odometry gone (NaN yaw rate): the reference is forgotten */
	gate_odometry_propagate(&g, &cfg, 0.2 + cfg.hold_s, NAN);
	CHECK(!g.have);
}

/* One run in the engine: the simulator's world (motion, site default 49 uT / 66 deg, 0.3 uT),
 * a disturbance added in the sensor frame, and odometry (none when hz is 0) whose yaw rate is
 * the truth x (1 + scale) + bias + white noise. */
struct yaw_run {
	enum sim_motion motion;
	double spin_rate_dps;
	double pulse_ut[3];        /* on for on_s every period_s from first_s; period_s 0: stays */
	double first_s, period_s, on_s;
	double odometry_hz, scale, bias_dps, noise_dps;
	double duration_s;
	/* results */
	long moved, caught;        /* from MID_RUN_S: samples moved > 3 deg, of them flagged */
	long clean, rejected;      /* from MID_RUN_S: samples the disturbance moved < 0.5 deg, of them
	                            * invalid (the hold-off after a pulse included) */
	long yaw_rejected;         /* samples with the yaw bit, whole run */
	double held_after_onset_s; /* period_s 0: from the onset to the first valid heading */
};

static bool pulse_on(const struct yaw_run *r, double t)
{
	if (r->first_s <= 0.0 || t < r->first_s)
		return false;
	return r->period_s <= 0.0 || fmod(t - r->first_s, r->period_s) < r->on_s;
}

static double yaw_rate_ccw_dps(const struct sim_params *p, double t)
{
	struct sim_world_state w0, w1;

	sim_world_at(p, t - 0.005, &w0);
	sim_world_at(p, t + 0.005, &w1);
	return -angle_diff_deg(w1.heading_deg, w0.heading_deg) / 0.01;
}

static void yaw_run(struct yaw_run *r)
{
	struct sim_params p;
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine e;
	double next_report_s = 0.0;
	uint64_t k = 0;
	long n = (long)(r->duration_s * RATE_HZ);

	sim_params_defaults(&p);
	p.motion = r->motion;
	p.seed = 11;
	if (r->spin_rate_dps > 0.0)
		p.spin_rate_dps = r->spin_rate_dps;
	p.drive_tilt_deg = 0.5;
	heading_engine_config_defaults(&cfg);
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = vec3_norm(p.earth_field_ned_ut);
	ref.inclination_deg = atan2(p.earth_field_ned_ut[2], p.earth_field_ned_ut[0]) * DEG_PER_RAD;
	heading_engine_init(&e, &cfg, NULL, &ref);
	r->moved = r->caught = r->clean = r->rejected = r->yaw_rejected = 0;
	r->held_after_onset_s = NAN;

	for (long i = 0; i < n; i++) {
		double t = (double)i / RATE_HZ, effect_deg;
		struct sim_world_state w;
		struct tilt_solution clean, seen;
		struct heading_output o;
		struct sample s;
		bool on = pulse_on(r, t);

		sim_world_at(&p, t, &w);
		if (r->odometry_hz > 0.0 && t + 1e-9 >= next_report_s) {
			double yaw = yaw_rate_ccw_dps(&p, t) * (1.0 + r->scale) + r->bias_dps +
				     r->noise_dps * sim_noise_gaussian(99, k++, 0);

			CHECK_INT_EQ(heading_engine_set_motion(&e, &(struct motion_input){ t, 0.0, yaw, t }), 0);
			next_report_s += 1.0 / r->odometry_hz;
		}
		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, w.mag_ut, sizeof(s.mag_ut));
		if (tilt_compensate(s.mag_ut, s.accel_mps2, &clean) != 0)
			continue;
		if (on)
			for (int j = 0; j < 3; j++)
				s.mag_ut[j] += r->pulse_ut[j];
		tilt_compensate(s.mag_ut, s.accel_mps2, &seen);
		heading_engine_step(&e, &s, false, &o);
		effect_deg = fabs(angle_diff_deg(seen.heading_deg, clean.heading_deg));
		r->yaw_rejected += (o.reject & HEADING_REJECT_YAW) != 0;
		if (r->period_s <= 0.0 && on && o.valid && isnan(r->held_after_onset_s))
			r->held_after_onset_s = t - r->first_s;
		if (t < MID_RUN_S)
			continue;
		if (on && effect_deg > 3.0) {
			r->moved++;
			r->caught += !o.valid;
		} else if (effect_deg < 0.5) {
			r->clean++;
			r->rejected += !o.valid;
		}
	}
}

/* 5 uT along body y, 1 s in 5 (bench_gates' horizontal pulses), on the simulator's drive
 * (turns up to ~30 deg/s): facing north that is across the field, 14 deg of heading, 0.5 % of
 * |m| and 0.3 deg of dip. */
static void test_pulses_across_the_field(void)
{
	struct yaw_run without = { SIM_MOTION_DRIVE, 0, { 0.0, 5.0, 0.0 }, 2.0, 5.0, 1.0, 0, 0, 0, 0, 120.0,
				   0, 0, 0, 0, 0, 0 };
	struct yaw_run with = without, noisy = without;

	with.odometry_hz = ODOMETRY_HZ;
	noisy.odometry_hz = ODOMETRY_HZ;
	noisy.scale = 0.03;
	noisy.bias_dps = 1.0;
	noisy.noise_dps = 1.0;
	yaw_run(&without);
	yaw_run(&with);
	yaw_run(&noisy);
	printf("5 uT across the field, samples moved > 3 deg caught: %.2f %% without odometry, %.2f %% with, "
	       "%.2f %% with 1 deg/s bias + noise and 3 %% scale error (%ld samples)\n",
	       100.0 * without.caught / without.moved, 100.0 * with.caught / with.moved,
	       100.0 * noisy.caught / noisy.moved, with.moved);
	CHECK(with.moved > 1000);
	/* measured 100 % / 100 % / 100 %. Without odometry 89.1 % before the jump hold (gate_jump.h:
	 * the rate gate fires at each onset, and the heading is held until it jumps back, here within
	 * the second each pulse lasts); it needs the onset to be a jump beyond the rate allowance,
	 * which the yaw gate does not (bench_gates' rows at 0.6 uT) */
	CHECK_MSG(without.caught >= without.moved * 99 / 100, "without odometry %ld of %ld", without.caught,
		  without.moved);
	CHECK_MSG(with.caught >= with.moved * 99 / 100, "with odometry %ld of %ld", with.caught, with.moved);
	CHECK_MSG(noisy.caught >= noisy.moved * 99 / 100, "with noisy odometry %ld of %ld", noisy.caught,
		  noisy.moved);
	CHECK(with.yaw_rejected > 0 && without.yaw_rejected == 0);
}

/* Clean turns, fast and slow, with odometry exact and within the stated error (1 deg/s of bias,
 * 5 % of scale; white noise of 1 deg/s on top): nothing held. Beyond the stated error (20 % of
 * scale at 120 deg/s) the gate does hold, and a yaw rate of the wrong sign holds nearly all. */
static void test_clean_turns_not_held(void)
{
	static const struct {
		enum sim_motion motion;
		double rate_dps, scale, bias_dps, noise_dps;
		const char *what;
	} cases[] = {
		{ SIM_MOTION_SPIN, 120.0, 0.0, 0.0, 0.0, "spin 120 deg/s, exact" },
		{ SIM_MOTION_SPIN, 120.0, 0.05, 1.0, 1.0, "spin 120 deg/s, +5 % +1 deg/s" },
		{ SIM_MOTION_SPIN, 120.0, -0.05, -1.0, 1.0, "spin 120 deg/s, -5 % -1 deg/s" },
		{ SIM_MOTION_DRIVE, 0.0, 0.05, 1.0, 1.0, "drive, +5 % +1 deg/s" },
		{ SIM_MOTION_DRIVE, 0.0, -0.05, -1.0, 1.0, "drive, -5 % -1 deg/s" },
	};

	for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
		struct yaw_run r = { cases[c].motion, cases[c].rate_dps, { 0, 0, 0 }, 0, 0, 0, ODOMETRY_HZ,
				     cases[c].scale, cases[c].bias_dps, cases[c].noise_dps, 60.0, 0, 0, 0, 0, 0, 0 };

		yaw_run(&r);
		printf("clean %s: %ld of %ld samples rejected (%ld with the yaw bit)\n", cases[c].what, r.rejected,
		       r.clean, r.yaw_rejected);
		CHECK(r.clean > 5000);
		CHECK_MSG(r.rejected == 0, "%s: %ld rejected", cases[c].what, r.rejected);
	}
	{
		struct yaw_run beyond = { SIM_MOTION_SPIN, 120.0, { 0, 0, 0 }, 0, 0, 0, ODOMETRY_HZ, 0.2, 0, 0, 60.0,
					  0, 0, 0, 0, 0, 0 };
		struct yaw_run sign = beyond;

		sign.scale = -2.0;  /* truth x (1 - 2): clockwise taken for counterclockwise */
		yaw_run(&beyond);
		yaw_run(&sign);
		printf("clean spin 120 deg/s: %ld of %ld rejected with 20 %% of scale error, %ld with the sign "
		       "wrong\n", beyond.rejected, beyond.clean, sign.rejected);
		CHECK_MSG(beyond.yaw_rejected > 0, "20 %% of scale error went unnoticed");
		CHECK_MSG(sign.rejected > sign.clean / 2, "%ld of %ld", sign.rejected, sign.clean);
	}
}

/* A disturbance that comes to stay: a static robot facing north, 5 uT along body y from 10 s
 * on (14 deg of heading, |m| and the dip unchanged to 0.5 % and 0.3 deg). Without odometry the
 * jump hold (gate_jump.h) holds it for jump_hold_s (before it the rate gate let it through after
 * its first samples), and the step gate (gate_step.h) for step_hold_s, the longer; with it the yaw gate holds it for yaw_hold_s and then stops judging; after
 * either the hold-off (0.5 s: the firing was long) ends and the disturbed heading is published:
 * a permanent change ends in a published heading, not a hold forever. */
static void test_disturbance_that_stays(void)
{
	struct heading_engine_config defaults;
	struct yaw_run without = { SIM_MOTION_STATIC, 0, { 0.0, 5.0, 0.0 }, 10.0, 0, 0, 0, 0, 0, 0, 20.0,
				   0, 0, 0, 0, 0, 0 };
	struct yaw_run with = without;
	double expected_s;

	heading_engine_config_defaults(&defaults);
	expected_s = defaults.yaw_gate.hold_s + defaults.gates.holdoff_s;
	with.odometry_hz = ODOMETRY_HZ;
	yaw_run(&without);
	yaw_run(&with);
	printf("5 uT across the field that stays: held %.2f s without odometry, %.2f s with (hold %.1f s + "
	       "hold-off %.1f s)\n", without.held_after_onset_s, with.held_after_onset_s, defaults.yaw_gate.hold_s,
	       defaults.gates.holdoff_s);
	CHECK_MSG(fabs(without.held_after_onset_s -
		       (fmax(defaults.gates.jump_hold_s, defaults.gates.step_hold_s) + defaults.gates.holdoff_s)) < 0.05,
		  "%.2f s", without.held_after_onset_s);
	CHECK_MSG(fabs(with.held_after_onset_s - expected_s) < 0.05, "%.2f s, expected %.2f s",
		  with.held_after_onset_s, expected_s);
}

int main(void)
{
	test_propagate_and_allowance();
	test_pulses_across_the_field();
	test_clean_turns_not_held();
	test_disturbance_that_stays();
	return check_exit();
}
