/* gate_step: a step of the body-frame field and its episode (gate_step.h). */
#include "headingd/engine/gate_step.h"

#include <math.h>
#include <string.h>

#include "headingd/engine/heading.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

/* The predictor's time constant: at 100 Hz a turn's change of rate (the simulated drive's
 * up to 7 deg/s^2) is followed within 0.1 s, and the prediction's own noise stays a fraction
 * of one reading's. */
#define GATE_STEP_TREND_S 0.1
/* The residual's variance: an average over this long (a cumulative mean until then) */
#define GATE_STEP_VARIANCE_S 2.0
/* Quiet until this much data: the trend settles in 3 time constants, the variance after */
#define GATE_STEP_SETTLE_S 0.3
#define GATE_STEP_WARMUP_S 1.0
/* Onset: a 3-D Gaussian residual exceeds 5.5 sigma (chi-square 30, 3 degrees) once in 8e5
 * readings (at 5 sigma, once in 7e4: bench_availability's 20-s cells at 400 Hz lost up to
 * 0.8 % to one); a 5 uT step against 0.6 uT of noise is ~7.8 sigma on its first reading at
 * 100 Hz, one of 3.5 uT still 5.5. At 50 Hz the prediction's own noise is larger and a 5 uT
 * onset can stay under it (one pulse in 24 at 0.6 uT). A second look at two readings
 * together (a suspect over 3.5 sigma, then their mean) caught those but confirmed episodes
 * on clean drives and vibration, whose residuals have heavier tails than a Gaussian's
 * (bench_availability: 33 cells under 99 %), and was left out. */
#define GATE_STEP_ONSET_SIGMAS 5.5
/* Confirmation: the readings after the onset's, for this long and at least
 * GATE_STEP_CONFIRM_MIN of them: 2 readings at 50 Hz, 4 at 100 Hz, 16 at 400 Hz */
#define GATE_STEP_CONFIRM_S 0.04
#define GATE_STEP_CONFIRM_MIN 2u
/* ... the step they show is significant beyond this many sigma of their mean (chi-square
 * 20 in 3 degrees: 1.6e-4), the prediction's own error counted as GATE_STEP_PREDICTION_SHARE
 * of a reading's variance */
#define GATE_STEP_CONFIRM_SIGMAS 4.5
#define GATE_STEP_PREDICTION_SHARE 0.25
/* A step whose horizontal part can move no heading by more than this is no episode: the
 * catch counts samples moved by more than 2 deg */
#define GATE_STEP_EFFECT_DEG 1.5
/* While an onset is confirmed, a reading within this many sigma of the clean prediction
 * (chi-square 16 in 3 degrees: 1 in 1000) is not held */
#define GATE_STEP_CLEAN_SIGMAS 4.0
/* A gap in the readings longer than this: the rotation since is unknown, start afresh */
#define GATE_STEP_MAX_GAP_S 0.5
/* The fit: while an episode holds, how much better the field as it is (m) fits the reference
 * |B| and dip than the field without the step (m - d), summed over the readings less a drift of
 * this many sigma; past GATE_STEP_FIT_SIGMAS the "step" was a disturbance going away (one on
 * from the start, before the predictor knew the clean field), and the field is taken as it is. */
#define GATE_STEP_FIT_DRIFT_SIGMAS 0.5
#define GATE_STEP_FIT_SIGMAS 6.0
/* ... and at least this many sigma of d's own error (the mean of the confirming readings
 * against the prediction): m - d is off by that much, and it must not add up */
#define GATE_STEP_FIT_STEP_SIGMAS 3.0
/* the variance's floor, uT^2 per axis: a quantised or noiseless field must not make every
 * rounding a step */
#define GATE_STEP_VARIANCE_FLOOR_UT2 0.0025

void gate_step_reset(struct gate_step *g)
{
	memset(g, 0, sizeof(*g));
}

/* the horizontal part of v for the vertical u (unit) */
static void horizontal(const double v[3], const double u[3], double out[3])
{
	double along = vec3_dot(v, u);

	for (int i = 0; i < 3; i++)
		out[i] = v[i] - along * u[i];
}

double gate_step_effect_max_deg(const double step_ut[3], const double clean_ut[3], const double accel_mps2[3])
{
	double u[3], dh[3], ch[3], d, c;

	if (vec3_normalize(accel_mps2, u) <= 0.0)
		return NAN;
	horizontal(step_ut, u, dh);
	horizontal(clean_ut, u, ch);
	d = vec3_norm(dh);
	c = vec3_norm(ch);
	if (!isfinite(d) || !isfinite(c))
		return NAN;
	if (d >= c)
		return 90.0;
	return asin(d / c) * DEG_PER_RAD;
}

/* the predictor's value at t_s */
static void predict(const struct gate_step *g, double t_s, double out[3])
{
	double dt = t_s - g->last_t_s;

	for (int i = 0; i < 3; i++)
		out[i] = g->level_ut[i] + g->trend_ut_per_s[i] * dt;
}

/* one clean reading c at t_s into the predictor (and, teach_variance, into the scatter) */
static void learn(struct gate_step *g, double t_s, const double c[3], bool teach_variance)
{
	double dt = t_s - g->last_t_s, pred[3], e[3], alpha, a1, a2, e2;

	predict(g, t_s, pred);
	vec3_sub(c, pred, e);
	alpha = 1.0 - exp(-dt / GATE_STEP_TREND_S);
	/* Brown's double exponential smoothing: level and trend, critically damped */
	a1 = alpha * (2.0 - alpha);
	a2 = alpha * alpha;
	for (int i = 0; i < 3; i++) {
		g->level_ut[i] = pred[i] + a1 * e[i];
		g->trend_ut_per_s[i] += a2 * e[i] / dt;
	}
	g->last_t_s = t_s;
	g->learnt_s += dt;
	if (teach_variance && g->learnt_s > GATE_STEP_SETTLE_S) {
		double w = fmin(g->learnt_s - GATE_STEP_SETTLE_S, GATE_STEP_VARIANCE_S), k = fmin(1.0, dt / w);

		/* a residual the onset test would take for a step teaches at most that much: one
		 * step in the warm-up must not raise the scatter fourfold */
		e2 = vec3_dot(e, e) / 3.0;
		if (g->variance_ut2 > 0.0)
			e2 = fmin(e2, GATE_STEP_ONSET_SIGMAS * GATE_STEP_ONSET_SIGMAS / 3.0 * g->variance_ut2);
		g->variance_ut2 += k * (e2 - g->variance_ut2);
	}
}

static double variance(const struct gate_step *g)
{
	return fmax(g->variance_ut2, GATE_STEP_VARIANCE_FLOOR_UT2);
}

/* |v|, and its dip for the vertical a, against the reference's, as vectors in the meridian's
 * vertical plane (gate_heading_effect_deg's distance), uT */
static double fit_ut(const double v[3], const double accel_mps2[3], double ref_field_ut, double ref_dip_deg)
{
	double f = vec3_norm(v), dip = tilt_dip_deg(v, accel_mps2) * RAD_PER_DEG, r = ref_dip_deg * RAD_PER_DEG;

	return hypot(f * cos(dip) - ref_field_ut * cos(r), f * sin(dip) - ref_field_ut * sin(r));
}

static unsigned step_bit(const struct gate_config *cfg, const double mag_ut[3], const double step_ut[3],
			 const double accel_mps2[3]);

/* how much better the field as it is (mag) fits the reference than the field before the step
 * (before), uT; NAN without a reference */
static double fit_gain_ut(const double mag_ut[3], const double before_ut[3], const double accel_mps2[3],
			  double ref_field_ut, double ref_dip_deg)
{
	if (!(ref_field_ut > 0.0) || !isfinite(ref_field_ut) || !isfinite(ref_dip_deg))
		return NAN;
	return fit_ut(before_ut, accel_mps2, ref_field_ut, ref_dip_deg) - fit_ut(mag_ut, accel_mps2, ref_field_ut, ref_dip_deg);
}

/* whether the field as it is fits the reference clearly better (by GATE_STEP_FIT_SIGMAS) than
 * the field before the step: the step took a disturbance away */
static bool after_fits_better(const struct gate_step *g, const double mag_ut[3], const double before_ut[3],
			      const double accel_mps2[3], double ref_field_ut, double ref_dip_deg)
{
	return fit_gain_ut(mag_ut, before_ut, accel_mps2, ref_field_ut, ref_dip_deg) >
	       GATE_STEP_FIT_SIGMAS * sqrt(variance(g));
}

/* whether the clean prediction explains the reading (seen = mag - pred, the step it shows):
 * within GATE_STEP_CLEAN_SIGMAS of it, or the field as it is fits the reference clearly better */
static bool prediction_explains(const struct gate_step *g, const double mag_ut[3], const double pred[3],
				const double accel_mps2[3], double ref_field_ut, double ref_dip_deg, double seen[3])
{
	vec3_sub(mag_ut, pred, seen);
	return vec3_dot(seen, seen) <= GATE_STEP_CLEAN_SIGMAS * GATE_STEP_CLEAN_SIGMAS * variance(g) ||
	       after_fits_better(g, mag_ut, pred, accel_mps2, ref_field_ut, ref_dip_deg);
}

/* the readings after an onset are in: what the step is, and whether it holds */
static void confirm(struct gate_step *g, const struct gate_config *cfg, double t_s, const double mag_ut[3],
		    const double accel_mps2[3], double ref_field_ut, double ref_dip_deg)
{
	double mean[3], total[3], pred[3], clean[3], noise, d_new[3] = { 0.0, 0.0, 0.0 };
	unsigned n = g->confirm_n;

	for (int i = 0; i < 3; i++) {
		mean[i] = g->confirm_sum_ut[i] / (double)n;
		total[i] = g->step_ut[i] + mean[i];
	}
	noise = variance(g) * (1.0 / (double)n + GATE_STEP_PREDICTION_SHARE);
	/* per axis, as the variance */
	g->step_sigma_ut = sqrt(noise);
	vec3_sub(mag_ut, total, clean);
	if (vec3_dot(total, total) > GATE_STEP_CONFIRM_SIGMAS * GATE_STEP_CONFIRM_SIGMAS * noise &&
	    !(gate_step_effect_max_deg(total, clean, accel_mps2) <= GATE_STEP_EFFECT_DEG) &&
	    !after_fits_better(g, mag_ut, clean, accel_mps2, ref_field_ut, ref_dip_deg)) {
		if (g->state != GATE_STEP_EPISODE) {
			g->state = GATE_STEP_EPISODE;
			g->since_s = g->confirm_since_s;
			g->fit_sum_ut = 0.0;
		}
		memcpy(d_new, total, sizeof(d_new));
		g->bit = step_bit(cfg, mag_ut, total, accel_mps2);
	} else {
		g->state = GATE_STEP_IDLE;
	}
	/* the predictor jumps to the field after the step, less what the episode now takes out */
	predict(g, t_s, pred);
	for (int i = 0; i < 3; i++)
		g->level_ut[i] = pred[i] + total[i] - d_new[i];
	memcpy(g->step_ut, d_new, sizeof(g->step_ut));
	g->learnt_s += t_s - g->last_t_s;
	g->last_t_s = t_s;
	g->confirming = false;
}

/* the episode's fit test (GATE_STEP_FIT_SIGMAS): whether the field as it is fits the reference
 * clearly better than the field without the step */
static bool fit_released(struct gate_step *g, const double mag_ut[3], const double accel_mps2[3],
			 double ref_field_ut, double ref_dip_deg)
{
	double c[3], sigma = sqrt(variance(g)), s, drift;

	vec3_sub(mag_ut, g->step_ut, c);
	s = fit_gain_ut(mag_ut, c, accel_mps2, ref_field_ut, ref_dip_deg);
	if (!isfinite(s))
		return false;
	drift = fmax(GATE_STEP_FIT_DRIFT_SIGMAS * sigma, GATE_STEP_FIT_STEP_SIGMAS * g->step_sigma_ut);
	g->fit_sum_ut = fmax(0.0, g->fit_sum_ut + s - drift);
	return g->fit_sum_ut > GATE_STEP_FIT_SIGMAS * sigma;
}

/* the episode ends: the field is taken as it is, d = 0 */
static void episode_end(struct gate_step *g)
{
	for (int i = 0; i < 3; i++)
		g->level_ut[i] += g->step_ut[i];
	memset(g->step_ut, 0, sizeof(g->step_ut));
	g->state = GATE_STEP_IDLE;
	g->confirming = false;
}

/* Which gate the step shows in: |m| (the part along the field) or the dip (across it), as
 * gate_warmup_evaluate names them; a step across the horizontal field moves neither much
 * and is the field's. */
static unsigned step_bit(const struct gate_config *cfg, const double mag_ut[3], const double step_ut[3],
			 const double accel_mps2[3])
{
	double before[3], along, across;

	vec3_sub(mag_ut, step_ut, before);
	along = fabs(vec3_norm(mag_ut) - vec3_norm(before));
	across = vec3_norm(mag_ut) * fabs(tilt_dip_deg(mag_ut, accel_mps2) - tilt_dip_deg(before, accel_mps2)) * RAD_PER_DEG;
	return cfg->dip_enabled && across > along ? HEADING_REJECT_DIP : HEADING_REJECT_FIELD;
}

unsigned gate_step_update(struct gate_step *g, const struct gate_config *cfg, double t_s, const double mag_ut[3],
			  const double accel_mps2[3], double ref_field_ut, double ref_dip_deg, bool known_active,
			  bool fresh)
{
	double c[3], pred[3], r[3], seen[3], dt;
	bool restart;

	if (!(cfg->step_hold_s > 0.0) || !cfg->field_enabled) {
		gate_step_reset(g);
		return 0;
	}
	/* a reading that is not a number says nothing about the step: an open episode holds */
	if (!isfinite(vec3_norm(mag_ut)))
		return g->state == GATE_STEP_EPISODE ? g->bit : 0;
	if (!fresh)
		return g->last_fired;
	dt = t_s - g->last_t_s;
	restart = !g->have || !(dt > 0.0) || dt > GATE_STEP_MAX_GAP_S || known_active != g->known_active;
	if (restart && g->have && g->state == GATE_STEP_EPISODE) {
		/* The predictor's field is stale (a gap) or of the other state (a known disruptor
		 * came or went), but the unknown step d is still what it was: starting afresh
		 * would learn m, d included, as the clean field and publish it (7 deg off at
		 * 42 uT / -13 deg). Keep the episode; restart the prediction on m - d. */
		g->confirming = false;
		g->known_active = known_active;
		vec3_sub(mag_ut, g->step_ut, g->level_ut);
		memset(g->trend_ut_per_s, 0, sizeof(g->trend_ut_per_s));
		g->last_t_s = t_s;
		return g->last_fired = g->bit;
	}
	if (restart) {
		/* a known disruptor switching is its own gate's, and its field (or the learnt model's
		 * correction) came or went: what the predictor knew is of the other state */
		gate_step_reset(g);
		g->have = true;
		g->known_active = known_active;
		memcpy(g->level_ut, mag_ut, sizeof(g->level_ut));
		g->last_t_s = t_s;
		return g->last_fired = 0;
	}
	/* a step that came to stay: the field is what it is now */
	if (g->state == GATE_STEP_EPISODE && !(t_s - g->since_s < cfg->step_hold_s))
		episode_end(g);
	/* a disturbance that went: the field without "the step" fits worse than the field as it is */
	if (g->state == GATE_STEP_EPISODE && !g->confirming &&
	    fit_released(g, mag_ut, accel_mps2, ref_field_ut, ref_dip_deg))
		episode_end(g);
	vec3_sub(mag_ut, g->step_ut, c);
	if (g->confirming) {
		bool clean;

		predict(g, t_s, pred);
		vec3_sub(c, pred, r);
		vec3_add(g->confirm_sum_ut, r, g->confirm_sum_ut);
		g->confirm_n++;
		/* a reading the clean prediction explains is published meanwhile: the disturbance
		 * went (a step of about -d), or the onset was a spike */
		clean = prediction_explains(g, mag_ut, pred, accel_mps2, ref_field_ut, ref_dip_deg, seen);
		if (g->confirm_n >= GATE_STEP_CONFIRM_MIN && t_s - g->confirm_since_s + 1e-9 >= GATE_STEP_CONFIRM_S)
			confirm(g, cfg, t_s, mag_ut, accel_mps2, ref_field_ut, ref_dip_deg);
		if (!g->confirming)  /* decided: the episode holds, or the field is clean */
			return g->last_fired = g->state == GATE_STEP_EPISODE ? g->bit : 0u;
		return g->last_fired = clean ? 0u : step_bit(cfg, mag_ut, seen, accel_mps2);
	}
	if (g->learnt_s + 1e-9 >= GATE_STEP_WARMUP_S) {
		predict(g, t_s, pred);
		vec3_sub(c, pred, r);
		if (vec3_dot(r, r) > GATE_STEP_ONSET_SIGMAS * GATE_STEP_ONSET_SIGMAS * variance(g)) {
			/* the onset reading itself is not in d's mean: a spike is one reading */
			g->confirming = true;
			g->confirm_since_s = t_s;
			g->confirm_n = 0;
			memset(g->confirm_sum_ut, 0, sizeof(g->confirm_sum_ut));
			if (prediction_explains(g, mag_ut, pred, accel_mps2, ref_field_ut, ref_dip_deg, seen))
				return g->last_fired = 0;  /* d went, or the field before was the disturbed one */
			return g->last_fired = step_bit(cfg, mag_ut, seen, accel_mps2);
		}
	}
	learn(g, t_s, c, g->state == GATE_STEP_IDLE);
	return g->last_fired = g->state == GATE_STEP_EPISODE ? g->bit : 0u;
}
