/* test_gate_jump: the hold after an implausible jump of the heading (gate_jump.h), inside the
 * engine, at 50, 100 and 400 Hz.
 *
 * Ground truth: the test makes the field (a level body, isotropic white noise per axis) and
 * knows which readings are disturbed: a one-reading spike, a 5 uT field across the horizontal
 * field for 0.5 s, one that comes to stay, and clean turns. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/gate_jump.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"

static const double rates_hz[] = { 50.0, 100.0, 400.0 };

enum disturbance { D_NONE, D_SPIKE, D_PULSE, D_STAYS };

struct jump_run {
	double field_ut, inclination_deg, sigma_ut, rate_hz, turn_dps, jump_hold_s;
	enum disturbance what;         /* at 10 s: a spike, 0.5 s across the field, or for good */
	/* results */
	long disturbed, held;          /* disturbed samples; of them not valid */
	double first_valid_after_s;    /* from the disturbance's end (its onset for D_STAYS) */
	long clean, clean_invalid;     /* undisturbed samples from 2 s on, before the disturbance */
	long rate_bits;                /* clean samples with the rate bit */
};

static void jump_run(struct jump_run *r)
{
	struct heading_engine_config cfg;
	struct heading_reference ref = { true, 0.0, 0.0, r->inclination_deg, r->field_ut, false };
	struct heading_engine e;
	double inc = r->inclination_deg * RAD_PER_DEG, end_s;
	uint64_t k = 0;

	heading_engine_config_defaults(&cfg);
	cfg.gates.jump_hold_s = r->jump_hold_s;
	/* the jump hold alone: the step gate (gate_step.h) sees these onsets as steps of the body
	 * field too (test_gate_step) */
	cfg.gates.step_hold_s = 0.0;
	heading_engine_init(&e, &cfg, NULL, &ref);
	r->disturbed = r->held = r->clean = r->clean_invalid = r->rate_bits = 0;
	r->first_valid_after_s = NAN;
	end_s = r->what == D_SPIKE ? 10.0 + 0.5 / r->rate_hz : r->what == D_PULSE ? 10.5 : 10.0;
	for (long i = 0; i < lround(16.0 * r->rate_hz); i++) {
		double t = (double)i / r->rate_hz, h = r->turn_dps * t * RAD_PER_DEG;
		double n = r->field_ut * cos(inc), d = r->field_ut * sin(inc);
		bool on = r->what != D_NONE && t >= 10.0 && (r->what == D_STAYS || t < end_s);
		struct heading_output o;
		struct sample s;

		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		s.accel_mps2[2] = STANDARD_GRAVITY_MPS2;
		/* level body, FLU (y left): north is at -heading */
		s.mag_ut[0] = n * cos(h);
		s.mag_ut[1] = n * sin(h);
		s.mag_ut[2] = -d;
		if (on && r->what == D_SPIKE) {
			/* one reading turned 30 deg about the vertical: a glitch */
			s.mag_ut[0] = n * cos(h + 30.0 * RAD_PER_DEG);
			s.mag_ut[1] = n * sin(h + 30.0 * RAD_PER_DEG);
		} else if (on) {
			s.mag_ut[1] += 5.0;  /* along body y: facing north, across the field */
		}
		for (int j = 0; j < 3; j++)
			s.mag_ut[j] += r->sigma_ut * sim_noise_gaussian(23, k++, 0);
		heading_engine_step(&e, &s, false, &o);
		if (on) {
			r->disturbed++;
			r->held += !o.valid;
		} else if (t >= 2.0 && t < 10.0) {
			r->clean++;
			r->clean_invalid += !o.valid;
			r->rate_bits += (o.reject & HEADING_REJECT_RATE) != 0;
		}
		if (t >= end_s && o.valid && isnan(r->first_valid_after_s))
			r->first_valid_after_s = t - (r->what == D_STAYS ? 10.0 : end_s);
	}
}

/* A one-reading spike of 30 deg: held on that reading, released on the next (it jumps back),
 * then the hold-off's floor (0.1 s). */
static void test_spike(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct jump_run r = { 51.0, 66.0, 0.3, rates_hz[i], 0.0, 1.0, D_SPIKE, 0, 0, 0, 0, 0, 0 };

		jump_run(&r);
		printf("%3.0f Hz: a 30 deg spike: held %ld of %ld; valid again %.3f s after it\n", rates_hz[i], r.held,
		       r.disturbed, r.first_valid_after_s);
		CHECK_INT_EQ(r.disturbed, 1);
		CHECK_INT_EQ(r.held, 1);
		/* the firing lasted one sample: 0.1 s of hold-off from the reading after it */
		CHECK_NEAR(r.first_valid_after_s, 0.1, 1.5 / rates_hz[i]);
	}
}

/* 5 uT across the field for 0.5 s, static robot facing north at 51 uT / 66 deg: 13.6 deg of
 * heading, |m| and the dip unchanged to 0.5 % and 0.3 deg. The rate gate fires at the onset;
 * the heading is held until it jumps back at the end, then the hold-off (2 x 0.5 s, at most
 * 0.5 s). Without the jump hold the rate gate releases it once max_turn_rate_dps covers it. */
static void test_pulse_across(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct jump_run r = { 51.0, 66.0, 0.3, rates_hz[i], 0.0, 1.0, D_PULSE, 0, 0, 0, 0, 0, 0 };
		struct jump_run off = r;

		off.jump_hold_s = 0.0;
		jump_run(&r);
		jump_run(&off);
		printf("%3.0f Hz: 5 uT across the field for 0.5 s: held %ld of %ld (%ld without the jump hold); "
		       "valid again %.3f s after it\n", rates_hz[i], r.held, r.disturbed, off.held,
		       r.first_valid_after_s);
		CHECK_INT_EQ(r.held, r.disturbed);
		CHECK_NEAR(r.first_valid_after_s, 0.5, 1.5 / rates_hz[i]);
		/* without it: the rate gate's ~30 ms and the hold-off after them */
		CHECK_MSG(off.held * 2 < off.disturbed, "without: %ld of %ld", off.held, off.disturbed);
	}
}

/* The same field, come to stay: held jump_hold_s, then the hold-off (0.5 s), then published. */
static void test_stays(void)
{
	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		struct jump_run r = { 51.0, 66.0, 0.3, rates_hz[i], 0.0, 1.0, D_STAYS, 0, 0, 0, 0, 0, 0 };

		jump_run(&r);
		printf("%3.0f Hz: 5 uT across the field that stays: first valid %.3f s after its onset\n", rates_hz[i],
		       r.first_valid_after_s);
		CHECK_NEAR(r.first_valid_after_s, 1.5, 1.5 / rates_hz[i]);
	}
}

/* Clean turns at 15, 40 and 120 deg/s at 25 uT / -65 deg with 0.6 uT of noise (the heading's
 * own noise 3.3 deg a sample): nothing held, and the valid share as without the jump hold. */
static void test_clean_turns(void)
{
	static const double turns_dps[] = { 15.0, 40.0, 120.0 };

	for (size_t i = 0; i < sizeof(rates_hz) / sizeof(rates_hz[0]); i++) {
		for (size_t j = 0; j < sizeof(turns_dps) / sizeof(turns_dps[0]); j++) {
			struct jump_run r = { 25.0, -65.0, 0.6, rates_hz[i], turns_dps[j], 1.0, D_NONE, 0, 0, 0, 0, 0, 0 };
			struct jump_run off = r;

			off.jump_hold_s = 0.0;
			jump_run(&r);
			jump_run(&off);
			printf("%3.0f Hz, turning %3.0f deg/s: %ld of %ld clean samples invalid (%ld without the jump "
			       "hold), rate bit on %ld\n", rates_hz[i], turns_dps[j], r.clean_invalid, r.clean,
			       off.clean_invalid, r.rate_bits);
			CHECK_INT_EQ(r.clean_invalid, off.clean_invalid);
			CHECK_MSG(r.clean_invalid * 200 <= r.clean, "%ld of %ld", r.clean_invalid, r.clean);
		}
	}
}

/* Off with jump_hold_s 0, the rate gate off or the noise unknown; holds only once the rate
 * gate fired. */
static void test_unit(void)
{
	struct gate_config cfg;
	struct gate_jump g;
	struct gate_inputs in;

	gate_config_defaults(&cfg);
	gate_jump_reset(&g);
	memset(&in, 0, sizeof(in));
	in.has_previous_heading = true;
	in.has_noise = true;
	in.previous_heading_deg = 10.0;
	in.heading_deg = 40.0;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, false, true, 1.0), 0);
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, true, true, 1.01), HEADING_REJECT_RATE);
	/* still 30 deg off, the rate gate quiet: held */
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, false, true, 1.02), HEADING_REJECT_RATE);
	/* back by 29 deg in one reading: released (the allowance is the rate gate's 5 deg) */
	in.heading_deg = 11.0;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, false, true, 1.03), 0);
	/* timeout */
	in.heading_deg = 40.0;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, true, true, 2.0), HEADING_REJECT_RATE);
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, false, true, 2.99), HEADING_REJECT_RATE);
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, false, true, 3.0), 0);
	cfg.jump_hold_s = 0.0;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, true, true, 4.0), 0);
	/* before the noise is known: the rate gate alone */
	cfg.jump_hold_s = 1.0;
	in.has_noise = false;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, true, true, 4.0), 0);
	in.has_noise = true;
	cfg.jump_hold_s = 1.0;
	cfg.rate_enabled = false;
	CHECK_INT_EQ(gate_jump_update(&g, &cfg, &in, true, true, 4.0), 0);
}

int main(void)
{
	test_unit();
	test_spike();
	test_pulse_across();
	test_stays();
	test_clean_turns();
	return check_exit();
}
