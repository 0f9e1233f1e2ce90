/* heading_engine: the per-sample pipeline glue and its counters (heading_engine.h).
 * calibration -> mount -> accel low-pass -> tilt -> gates + hold-off -> smoother ->
 * true/grid north. The pieces are pure functions in their own modules; this file only
 * wires them and keeps the state that links one sample to the next. */
#include "headingd/engine/heading_engine.h"

#include <math.h>
#include <string.h>

#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

/* A gap longer than this between samples restarts the accelerometer low-pass: the old
 * state says nothing about the attitude now. */
#define ENGINE_LOWPASS_MAX_GAP_S 1.0

void heading_engine_config_defaults(struct heading_engine_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	mount_config_identity(&cfg->mount);
	gate_config_defaults(&cfg->gates);
	cfg->accel_lowpass_hz = 5.0;
	cfg->heading_smoothing_s = 0.0;
	cfg->require_calibration = false;
	/* odometry at 10 Hz or more: two reports may be lost before it stops counting */
	cfg->motion_max_age_s = 0.25;
	/* 50 ms: with 3 mm/s of encoder noise at 50 Hz the best of 0-0.2 s (test_motion's table:
	 * RMS 0.43 deg against 0.60 for a plain difference and 3.5 without odometry) */
	cfg->motion_accel_window_s = 0.05;
	gate_odometry_config_defaults(&cfg->yaw_gate);
	disruptor_model_config_defaults(&cfg->disruptors);
	hard_iron_tracker_config_defaults(&cfg->hard_iron);
	cfg->hard_iron.enabled = false;
}

static void reference_none(struct heading_reference *ref)
{
	memset(ref, 0, sizeof(*ref));
	ref->declination_deg = NAN;
	ref->convergence_deg = NAN;
	ref->inclination_deg = NAN;
	ref->total_field_ut = NAN;
}

void heading_engine_init(struct heading_engine *engine, const struct heading_engine_config *cfg,
			 const struct calibration *cal, const struct heading_reference *ref)
{
	memset(engine, 0, sizeof(*engine));
	if (cfg)
		engine->config = *cfg;
	else
		heading_engine_config_defaults(&engine->config);
	if (cal)
		engine->calibration = *cal;
	else
		calibration_identity(&engine->calibration);
	if (ref)
		engine->reference = *ref;
	else
		reference_none(&engine->reference);
	heading_filter_lowpass_reset(&engine->accel_lowpass);
	heading_filter_smoother_reset(&engine->smoother);
	gate_holdoff_reset(&engine->holdoff);
	gate_tilt_reset(&engine->tilt);
	gate_local_reset(&engine->local);
	gate_noise_reset(&engine->noise);
	gate_shift_reset(&engine->shift);
	gate_jump_reset(&engine->jump);
	gate_step_reset(&engine->step);
	motion_state_reset(&engine->motion);
	gate_odometry_reset(&engine->yaw_gate);
	disruptor_set_reset(&engine->disruptors);
	hard_iron_tracker_init(&engine->hard_iron, &engine->config.hard_iron);
	engine->have_good = false;
	engine->good_raw_heading_deg = NAN;
	engine->good_heading_deg = NAN;
	engine->good_t_s = NAN;
}

void heading_engine_set_calibration_refused(struct heading_engine *engine, bool refused)
{
	engine->calibration_refused = refused;
}

void heading_engine_set_calibration(struct heading_engine *engine, const struct calibration *cal)
{
	if (cal)
		engine->calibration = *cal;
	else
		calibration_identity(&engine->calibration);
	/* the filtered accel was in the old calibration's units, and the tilt and local
	 * averages are referenced to the old calibration's field: start them afresh */
	heading_filter_lowpass_reset(&engine->accel_lowpass);
	gate_tilt_reset(&engine->tilt);
	gate_local_reset(&engine->local);
	gate_noise_reset(&engine->noise);
	gate_shift_reset(&engine->shift);
	gate_jump_reset(&engine->jump);
	gate_step_reset(&engine->step);
	gate_odometry_reset(&engine->yaw_gate);
	/* what it learnt was a change of the old calibration */
	hard_iron_tracker_init(&engine->hard_iron, &engine->config.hard_iron);
	engine->hard_iron_holding = false;
}

void heading_engine_set_config(struct heading_engine *engine, const struct heading_engine_config *cfg)
{
	/* Filters and the last good heading carry over; the new tolerances apply from the next sample. */
	engine->config = *cfg;
	hard_iron_tracker_set_config(&engine->hard_iron, &cfg->hard_iron);
}

void heading_engine_set_reference(struct heading_engine *engine, const struct heading_reference *ref)
{
	if (ref)
		engine->reference = *ref;
	else
		reference_none(&engine->reference);
}

/* The field the gate expects: the WMM at the site, else the calibration's own reference
 * (which is the WMM total field or the fitted radius); <= 0 = unknown. */
static double expected_field_ut(const struct heading_engine *engine)
{
	if (engine->reference.has_location && engine->reference.total_field_ut > 0.0)
		return engine->reference.total_field_ut;
	if (engine->calibration.has_mag && engine->calibration.field_reference_ut > 0.0)
		return engine->calibration.field_reference_ut;
	return 0.0;
}

static bool expected_dip_deg(const struct heading_engine *engine, double *dip_deg)
{
	if (engine->reference.has_location && isfinite(engine->reference.inclination_deg)) {
		*dip_deg = engine->reference.inclination_deg;
		return true;
	}
	if (engine->calibration.has_mag && engine->calibration.has_dip_reference) {
		*dip_deg = engine->calibration.dip_reference_deg;
		return true;
	}
	return false;
}

/* The tracker's reference: the calibration's own field and dip (what the calibrated field
 * looked like when it was fitted: for a planar fit the WMM's), else the gates'. */
static bool hard_iron_reference(const struct heading_engine *engine, double *field_ut, double *dip_deg)
{
	if (engine->calibration.field_reference_ut > 0.0 && engine->calibration.has_dip_reference) {
		*field_ut = engine->calibration.field_reference_ut;
		*dip_deg = engine->calibration.dip_reference_deg;
		return true;
	}
	*field_ut = expected_field_ut(engine);
	return *field_ut > 0.0 && expected_dip_deg(engine, dip_deg);
}

/* One sample for the hard-iron tracker (mag_seen: the body field before its correction);
 * returns whether it holds the heading.
 * It learns from the samples the gates trust against the site at twice the field and dip
 * tolerances (and gravity, rate, disruptor, saturation, tilt as they are), not against the
 * local averages: those are what a stale offset breaks (after a 5 uT step |m| swings with the
 * heading and the local gates hold 60 % of the samples for as long as it lasts), and at
 * 25 uT the same step moves |m| by 20 %, past the site's 15 %, at a third of the headings.
 * What passes that, it weighs down itself. */
static bool hard_iron_track(struct heading_engine *engine, double t_s, const double mag_seen[3],
			    const double accel_filtered[3], const struct gate_inputs *in, double heading_deg,
			    bool usable)
{
	struct gate_inputs site_in = *in;
	struct gate_config site_gates = engine->config.gates;
	struct hard_iron_input hi;
	bool holding;

	site_in.has_local = false;
	site_gates.field_tolerance_pct *= 2.0;
	site_gates.dip_tolerance_deg *= 2.0;
	memset(&hi, 0, sizeof(hi));
	hi.t_s = t_s;
	memcpy(hi.mag_ut, mag_seen, sizeof(hi.mag_ut));
	memcpy(hi.accel_mps2, accel_filtered, sizeof(hi.accel_mps2));
	hi.heading_deg = heading_deg;
	hi.trusted = usable && hard_iron_reference(engine, &hi.field_ut, &hi.dip_deg) &&
		     gate_evaluate_all(&site_gates, &site_in) == 0;
	hard_iron_tracker_update(&engine->hard_iron, &hi);
	holding = hard_iron_tracker_holding(&engine->hard_iron, t_s);
	/* the local averages learnt the field of the stale offset: a step resolved, they start
	 * afresh from the corrected field (a suspicion dismissed changed nothing they learnt) */
	if (engine->hard_iron_holding && !holding && engine->hard_iron.hold_changed)
		gate_local_reset(&engine->local);
	engine->hard_iron_holding = holding;
	return holding;
}

static void output_clear(struct heading_output *out, double t_s)
{
	memset(out, 0, sizeof(*out));
	out->t_s = t_s;
	out->heading_mag_deg = NAN;
	out->heading_true_deg = NAN;
	out->heading_grid_deg = NAN;
	out->declination_deg = NAN;
	out->convergence_deg = NAN;
	out->pitch_deg = NAN;
	out->roll_deg = NAN;
	out->field_ut = NAN;
	out->dip_deg = NAN;
	out->age_s = -1.0;
}

/* Hold the last good heading (NaN before the first) and say how old it is. */
static void output_hold(const struct heading_engine *engine, struct heading_output *out)
{
	out->valid = false;
	if (engine->have_good) {
		out->heading_mag_deg = engine->good_heading_deg;
		out->age_s = out->t_s - engine->good_t_s;
		if (out->age_s < 0.0)
			out->age_s = 0.0;
	} else {
		out->heading_mag_deg = NAN;
		out->age_s = -1.0;
	}
}

/* true = magnetic + declination, grid = true - convergence; only with a location. */
static void output_north_references(const struct heading_engine *engine, struct heading_output *out)
{
	const struct heading_reference *ref = &engine->reference;

	out->declination_flagged = ref->has_location && ref->outside_model_validity;
	if (!ref->has_location)
		return;
	out->declination_deg = ref->declination_deg;
	out->convergence_deg = ref->convergence_deg;
	if (!isfinite(out->heading_mag_deg))
		return;
	out->heading_true_deg = angle_wrap_360_deg(out->heading_mag_deg + ref->declination_deg);
	out->heading_grid_deg = angle_wrap_360_deg(out->heading_true_deg - ref->convergence_deg);
}

static void counters_account(struct heading_engine *engine, const struct heading_output *out)
{
	engine->counters.samples++;
	if (out->valid)
		engine->counters.valid++;
	for (unsigned i = 0; i < HEADING_REJECT_COUNT; i++)
		if (out->reject & (1u << i))
			engine->counters.rejected[i]++;
}

void heading_engine_step_missing(struct heading_engine *engine, double t_s, struct heading_output *out)
{
	output_clear(out, t_s);
	output_hold(engine, out);
	out->reject = HEADING_REJECT_SENSOR;
	output_north_references(engine, out);
	counters_account(engine, out);
}

/* The flags and references every output gets, however it was produced. */
static void finish_output(struct heading_engine *engine, struct heading_output *out)
{
	if (engine->config.require_calibration && !engine->calibration.has_mag) {
		out->reject |= HEADING_REJECT_UNCALIBRATED;
		out->valid = false;
	}
	if (engine->calibration_refused) {
		out->reject |= HEADING_REJECT_CALIBRATION;
		out->valid = false;
	}
	output_north_references(engine, out);
	counters_account(engine, out);
}

void heading_engine_sensor_restarted(struct heading_engine *engine)
{
	heading_filter_lowpass_reset(&engine->accel_lowpass);
	gate_tilt_reset(&engine->tilt);
	gate_local_reset(&engine->local);
	gate_noise_reset(&engine->noise);
	gate_shift_reset(&engine->shift);
	gate_jump_reset(&engine->jump);
	gate_step_reset(&engine->step);
	gate_odometry_reset(&engine->yaw_gate);
	engine->disruptors.have_previous = false;
}

const struct disruptor_model *heading_engine_disruptor(const struct heading_engine *engine, unsigned i)
{
	return i < DISRUPTOR_MODEL_LINES_MAX ? &engine->disruptors.lines[i] : NULL;
}

void heading_engine_set_disruptor(struct heading_engine *engine, unsigned i, const struct disruptor_model *m)
{
	if (i >= DISRUPTOR_MODEL_LINES_MAX)
		return;
	if (m)
		engine->disruptors.lines[i] = *m;
	else
		disruptor_model_reset(&engine->disruptors.lines[i]);
}

/* What the disruptor models learn from: the field expected here (local averages, else the
 * site's) and the vertical the tilt used. */
static void disruptor_observe(struct heading_engine *engine, const struct gate_inputs *in, unsigned lines,
			      double t_s, const double mag_body[3], const double accel_filtered[3], bool attitude_ok,
			      bool published)
{
	struct disruptor_observation obs;

	if (!lines)
		return;
	obs.t_s = t_s;
	memcpy(obs.mag_body_ut, mag_body, sizeof(obs.mag_body_ut));
	if (vec3_normalize(accel_filtered, obs.up) <= 0.0)
		return;
	obs.field_ut = in->has_local ? in->local_field_ut : in->expected_field_ut;
	obs.dip_deg = in->has_local ? in->local_dip_deg : in->has_expected_dip ? in->expected_dip_deg : NAN;
	disruptor_set_observe(&engine->disruptors, &engine->config.disruptors, lines, &obs, attitude_ok, published);
}

int heading_engine_set_motion(struct heading_engine *engine, const struct motion_input *in)
{
	return motion_state_update(&engine->motion, in, engine->config.motion_accel_window_s);
}

static void engine_step(struct heading_engine *engine, const struct sample *s, bool disruptor_active,
			unsigned lines, struct heading_output *out)
{
	const struct heading_engine_config *cfg = &engine->config;
	double mag_cal[3], accel_cal[3], mag_body[3], accel_body[3], accel_filtered[3], mag_raw_body[3];
	double up[3], motion_mps2[3], mag_tracked[3], mag_seen[3];
	struct tilt_solution tilt;
	struct gate_inputs in;
	struct gate_config effective;
	unsigned fired, per_sample, warmup, shifted;
	enum disruptor_set_verdict verdict;
	bool trusted, has_up, fresh, tracking;
	int rc;

	if ((!s->has_accel || !s->has_mag) && s->saturated) {
		/* The driver withholds a clipped reading (lsm303.h): no heading comes from it, but it
		 * is a disturbance like any other gate, so the hold-off runs from it too. */
		output_clear(out, s->t_s);
		gate_holdoff_update(&engine->holdoff, &cfg->gates, s->t_s, HEADING_REJECT_SATURATED);
		output_hold(engine, out);
		out->reject = HEADING_REJECT_SATURATED;
		finish_output(engine, out);
		return;
	}
	if (!s->has_accel || !s->has_mag) {
		heading_engine_step_missing(engine, s->t_s, out);
		return;
	}
	output_clear(out, s->t_s);

	/* calibration is defined in the sensor frame it was fitted in, so it comes first */
	calibration_apply_mag(&engine->calibration, s->mag_ut, mag_cal);
	calibration_apply_accel(&engine->calibration, s->accel_mps2, accel_cal);
	mount_apply(&cfg->mount, mag_cal, mag_raw_body);
	mount_apply(&cfg->mount, accel_cal, accel_body);
	/* the hard-iron change learnt since the calibration (none without one) first: it is the
	 * robot's own, at every moment */
	tracking = engine->calibration.has_mag && engine->hard_iron.state != HARD_IRON_OFF;
	memcpy(mag_tracked, mag_raw_body, sizeof(mag_tracked));
	if (tracking)
		hard_iron_tracker_correct(&engine->hard_iron, mag_raw_body, mag_tracked);
	/* a learnt disruptor's field out before anything looks at the field; an unlearnt one holds */
	fresh = memcmp(s->mag_ut, engine->last_mag_raw_ut, sizeof(s->mag_ut)) != 0;
	verdict = disruptor_set_correct(&engine->disruptors, &cfg->disruptors, s->t_s, lines, mag_tracked, fresh,
					mag_body);
	if (verdict == DISRUPTOR_SET_HOLD)
		disruptor_active = true;
	/* what the tracker judges: the field without its own correction, but without a learnt
	 * disruptor's (else a motor running would look like a hard-iron step) */
	for (int i = 0; i < 3; i++)
		mag_seen[i] = mag_body[i] + (mag_raw_body[i] - mag_tracked[i]);
	/* the robot's own acceleration is no part of gravity: out before the low-pass, so that
	 * both pass through the same filter */
	if (motion_state_body_accel(&engine->motion, s->t_s, cfg->motion_max_age_s, motion_mps2) == 0) {
		for (int i = 0; i < 3; i++)
			accel_body[i] -= motion_mps2[i];
		engine->counters.motion_corrected++;
	}
	heading_filter_lowpass_step(&engine->accel_lowpass, cfg->accel_lowpass_hz, ENGINE_LOWPASS_MAX_GAP_S,
				    s->t_s, accel_body, accel_filtered);

	rc = tilt_compensate(mag_body, accel_filtered, &tilt);
	out->pitch_deg = tilt.pitch_deg;
	out->roll_deg = tilt.roll_deg;
	out->field_ut = tilt.field_ut;
	out->dip_deg = tilt.dip_deg;
	if (verdict == DISRUPTOR_SET_SKIP) {
		/* the reading may predate the line's switching: one sample held, no gate */
		memcpy(engine->last_mag_raw_ut, s->mag_ut, sizeof(engine->last_mag_raw_ut));
		output_hold(engine, out);
		out->reject = HEADING_REJECT_DISRUPTOR;
		finish_output(engine, out);
		return;
	}

	memset(&in, 0, sizeof(in));
	in.field_ut = tilt.field_ut;
	in.expected_field_ut = expected_field_ut(engine);
	in.dip_deg = tilt.dip_deg;
	in.has_expected_dip = expected_dip_deg(engine, &in.expected_dip_deg);
	in.has_local = gate_local_judging(&engine->local, &in.local_field_ut, &in.local_dip_deg);
	in.has_noise = gate_noise_sigma(&engine->noise, &in.field_sigma_ut, &in.dip_sigma_deg);
	in.noise_provisional = gate_noise_provisional(&engine->noise);
	/* the filtered vector is the one the tilt used, so its norm is what matters */
	in.gravity_mps2 = tilt.gravity_mps2;
	in.heading_deg = tilt.heading_deg;
	in.has_previous_heading = engine->have_good && rc == 0;
	in.previous_heading_deg = engine->good_raw_heading_deg;
	in.elapsed_s = engine->have_good ? s->t_s - engine->good_t_s : 0.0;
	in.disruptor_active = disruptor_active;
	in.saturated_bits = s->saturated;
	/* the filtered vertical, as the tilt compensation used it */
	has_up = cfg->gates.tilt_enabled && gate_tilt_frame_up(accel_filtered, mag_body, up) == 0;
	in.tilt_heading_shift_deg =
		has_up ? gate_tilt_heading_shift_deg(&engine->tilt, s->t_s, mag_body, tilt.heading_deg) : NAN;
	/* the tolerances the noise raised, once for every gate that uses them */
	if (gate_config_for_noise(&cfg->gates, &in, &effective))
		engine->counters.noise_ceiling++;
	per_sample = fired = gate_evaluate_effective(&effective, &in);
	shifted = gate_shift_update(&engine->shift, &cfg->gates, &in, fresh);
	fired |= shifted;
	/* the body field the tilt used (a learnt disruptor's out) and its vertical */
	fired |= gate_step_update(&engine->step, &cfg->gates, s->t_s, mag_body, accel_filtered,
				  in.has_local ? in.local_field_ut : in.expected_field_ut,
				  in.has_local ? in.local_dip_deg : in.has_expected_dip ? in.expected_dip_deg : NAN,
				  disruptor_active || lines != 0, fresh);
	if (rc == 0)
		fired |= gate_jump_update(&engine->jump, &effective, &in, (fired & HEADING_REJECT_RATE) != 0, fresh,
					  s->t_s);
	gate_odometry_propagate(&engine->yaw_gate, &cfg->yaw_gate, s->t_s,
				motion_state_yaw_rate_dps(&engine->motion, s->t_s, cfg->motion_max_age_s));
	if (rc == 0 && gate_odometry_fires(&engine->yaw_gate, &cfg->yaw_gate, &cfg->gates, &in, s->t_s))
		fired |= HEADING_REJECT_YAW;
	/* withheld from publication only: it still teaches the local averages (gates.h); the warm-up
	 * sums (gate_shift.h) catch what lasts under the warm-up tolerance */
	warmup = gate_warmup_evaluate(&cfg->gates, &effective, &in) |
		 gate_shift_warmup_update(&engine->shift, &cfg->gates, &in, fresh);
	/* a shift only the CUSUMs see does not keep the vertical from the tilt average: under a
	 * manoeuvre they see the dip the acceleration turns (bench_gates' centripetal rows with
	 * the tilt gate caught 56.5 -> 53.3 % when it did) */
	gate_tilt_update(&engine->tilt, &cfg->gates, s->t_s, has_up, up, ((fired & ~shifted) | per_sample) != 0,
			 (fired & HEADING_REJECT_TILT) != 0);

	if (rc != 0 && !fired) {
		/* no heading exists for this geometry: hold, but it is no disturbance to wait out */
		output_hold(engine, out);
		out->reject = HEADING_REJECT_SENSOR;
	} else {
		trusted = gate_holdoff_update(&engine->holdoff, &cfg->gates, s->t_s, fired);
		/* the noise from fresh magnetometer readings only: a repeated one (mag ODR below
		 * the poll rate) would look noiseless. Held-off samples count: were they left out,
		 * a sensor whose noise fires the configured tolerances before the estimate is
		 * ready would hold itself off and never learn it (0.3 % valid at 400 Hz). */
		if (fresh)
			gate_shift_learn(&engine->shift, &cfg->gates, s->t_s, tilt.field_ut, tilt.dip_deg, !fired && rc == 0);
		if (fresh)
			gate_noise_update(&engine->noise, cfg->gates.local_time_constant_s, s->t_s, tilt.field_ut,
					  tilt.dip_deg, !fired && rc == 0);
		memcpy(engine->last_mag_raw_ut, s->mag_ut, sizeof(engine->last_mag_raw_ut));
		/* a sample only the yaw gate holds teaches the local averages: |m| and the dip passed,
		 * and it judges neither (after a reference seeded on a disturbed heading it holds clean
		 * ones for yaw_hold_s, and the local averages' warm-up must not wait for it) */
		gate_local_update(&engine->local, &cfg->gates, s->t_s, tilt.field_ut, tilt.dip_deg,
				  (trusted || fired == HEADING_REJECT_YAW) && rc == 0,
				  shifted != 0 ||
					  gate_local_field_fires(&cfg->gates, in.field_ut, in.has_local, in.local_field_ut) ||
					  gate_local_dip_fires(&cfg->gates, in.dip_deg, in.has_local, in.local_dip_deg));
		/* a repeated reading is no new evidence about the field (nor about a misfit) */
		disruptor_observe(engine, &in, lines, s->t_s, mag_tracked, accel_filtered,
				  fresh && rc == 0 &&
					  !(fired & (HEADING_REJECT_GRAVITY | HEADING_REJECT_SATURATED | HEADING_REJECT_TILT)),
				  trusted && rc == 0);
		if (rc != 0)
			fired |= HEADING_REJECT_SENSOR;
		if (tracking && hard_iron_track(engine, s->t_s, mag_seen, accel_filtered, &in, tilt.heading_deg,
						rc == 0 && fresh) && trusted) {
			trusted = false;
			fired |= HEADING_REJECT_FIELD;
		}
		if (trusted && warmup) {
			output_hold(engine, out);
			out->reject = warmup;
		} else if (trusted) {
			engine->good_raw_heading_deg = tilt.heading_deg;
			engine->good_heading_deg = heading_filter_smoother_step(
				&engine->smoother, cfg->heading_smoothing_s, s->t_s, tilt.heading_deg);
			engine->good_t_s = s->t_s;
			engine->have_good = true;
			gate_odometry_update(&engine->yaw_gate, &cfg->yaw_gate, s->t_s, tilt.heading_deg, true);
			out->heading_mag_deg = engine->good_heading_deg;
			out->age_s = 0.0;
			out->valid = true;
		} else {
			output_hold(engine, out);
			out->reject = fired ? fired : HEADING_REJECT_HOLDOFF;
		}
	}

	finish_output(engine, out);
}

void heading_engine_step(struct heading_engine *engine, const struct sample *s, bool disruptor_active,
			 struct heading_output *out)
{
	engine_step(engine, s, disruptor_active, 0u, out);
}

void heading_engine_step_lines(struct heading_engine *engine, const struct sample *s, unsigned lines_active,
			       struct heading_output *out)
{
	engine_step(engine, s, false, lines_active, out);
}
