/* hard_iron_tracker: the running hard-iron estimate, its decision and its slew
 * (hard_iron_tracker.h). */
#include "headingd/engine/hard_iron_tracker.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

#define UNKNOWNS 4
/* A sector takes part in the fit with this much data (seconds of trusted samples)... */
#define SECTOR_MIN_WEIGHT_S 0.5
/* ...if its last sample is no older than this many time constants. */
#define SECTOR_MAX_AGE_TC 3.0
/* The fit needs at least this many sectors (6 rows for 4 unknowns). */
#define FIT_MIN_SECTORS 3
/* The fit's residual scatter is taken as at least this (uT): sector means average the white
 * noise away, not the slow errors (a tilt error of 0.3 deg moves the vertical of a 20 uT
 * horizontal field by 0.1 uT). */
#define FIT_SIGMA_FLOOR_UT 0.1
/* The change detector's fast mean (s). */
#define DETECT_FAST_S 1.0
/* Gaps between trusted samples count as at most this much time. */
#define MAX_STEP_S 0.1
/* The correction has reached its target within this. */
#define SLEW_DONE_UT 1e-3

void hard_iron_tracker_config_defaults(struct hard_iron_tracker_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->enabled = true;
	cfg->time_constant_s = 20.0;
	cfg->min_coverage_deg = 180.0;
	cfg->decide_sigmas = 4.0;
	cfg->min_change_ut = 0.25;
	cfg->max_sigma_ut = 0.5;
	cfg->detect_ut = 1.5;
	cfg->detect_persist_s = 3.0;
	cfg->reject_ut = 3.0;
	cfg->track_slew_ut_per_s = 0.1;
	cfg->step_slew_ut_per_s = 2.0;
	cfg->hold_max_s = 60.0;
}

/* The fit's data (a sector with no weight restarts its means with its next sample); the
 * detector's baselines stay. */
static void sectors_clear(struct hard_iron_tracker *t)
{
	for (int i = 0; i < HARD_IRON_SECTORS; i++)
		t->sector[i].weight_s = 0.0;
	t->has_estimate = false;
	t->coverage_deg = 0.0;
}

void hard_iron_tracker_init(struct hard_iron_tracker *t, const struct hard_iron_tracker_config *cfg)
{
	memset(t, 0, sizeof(*t));
	if (cfg)
		t->config = *cfg;
	else
		hard_iron_tracker_config_defaults(&t->config);
	t->state = t->config.enabled ? HARD_IRON_TRACKING : HARD_IRON_OFF;
	t->last_t_s = NAN;
	t->suspect_since_s = NAN;
	t->unproven = true;
	sectors_clear(t);
}

void hard_iron_tracker_set_config(struct hard_iron_tracker *t, const struct hard_iron_tracker_config *cfg)
{
	if (!cfg->enabled || t->state == HARD_IRON_OFF) {
		hard_iron_tracker_init(t, cfg);
		return;
	}
	t->config = *cfg;
}

void hard_iron_tracker_correct(const struct hard_iron_tracker *t, const double mag_ut[3], double out_ut[3])
{
	vec3_sub(mag_ut, t->applied_ut, out_ut);
}

const char *hard_iron_state_name(enum hard_iron_state s)
{
	switch (s) {
	case HARD_IRON_OFF:
		return "off";
	case HARD_IRON_TRACKING:
		return "tracking";
	case HARD_IRON_SUSPECT:
		return "suspect";
	case HARD_IRON_APPLIED:
		return "applied";
	}
	return "unknown";
}

/* The vertical (up +) and horizontal components the reference expects. */
static void reference_components(const struct hard_iron_input *in, double *up_ut, double *horizontal_ut)
{
	double dip = in->dip_deg * RAD_PER_DEG;

	*up_ut = -in->field_ut * sin(dip);
	*horizontal_ut = in->field_ut * cos(dip);
}

/* Residuals of m - correction against the reference: [0] vertical, [1] horizontal magnitude. */
static void residuals(const double m_ut[3], const double correction_ut[3], const double up[3], double up_ut,
		      double horizontal_ut, double r[2])
{
	double c[3], v, h[3];

	vec3_sub(m_ut, correction_ut, c);
	v = vec3_dot(c, up);
	for (int i = 0; i < 3; i++)
		h[i] = c[i] - v * up[i];
	r[0] = v - up_ut;
	r[1] = vec3_norm(h) - horizontal_ut;
}

static void sector_add(struct hard_iron_sector *s, double tc_s, double t_s, double dt_s, const double m_ut[3],
		       const double up[3])
{
	double a, v, h[3];

	if (s->weight_s > 0.0)
		s->weight_s *= exp(-fmax(0.0, t_s - s->t_s) / tc_s);
	s->weight_s += dt_s;
	s->t_s = t_s;
	a = dt_s / s->weight_s;
	v = vec3_dot(m_ut, up);
	for (int i = 0; i < 3; i++)
		h[i] = m_ut[i] - v * up[i];
	for (int i = 0; i < 3; i++) {
		s->h_ut[i] += a * (h[i] - s->h_ut[i]);
		s->up[i] += a * (up[i] - s->up[i]);
	}
	s->h2_ut2 += a * (vec3_dot(h, h) - s->h2_ut2);
	s->m_up_ut += a * (v - s->m_up_ut);
}

/* Invert the symmetric positive 4x4 n (Gauss-Jordan with partial pivoting); -1 if singular. */
static int invert4(double n[UNKNOWNS][UNKNOWNS], double inv[UNKNOWNS][UNKNOWNS])
{
	double a[UNKNOWNS][2 * UNKNOWNS], scale = 0.0;

	for (int i = 0; i < UNKNOWNS; i++) {
		for (int j = 0; j < UNKNOWNS; j++) {
			a[i][j] = n[i][j];
			a[i][UNKNOWNS + j] = i == j ? 1.0 : 0.0;
		}
		scale = fmax(scale, fabs(n[i][i]));
	}
	for (int c = 0; c < UNKNOWNS; c++) {
		int p = c;

		for (int r = c + 1; r < UNKNOWNS; r++)
			if (fabs(a[r][c]) > fabs(a[p][c]))
				p = r;
		if (!(fabs(a[p][c]) > 1e-12 * scale))
			return -1;
		if (p != c)
			for (int j = 0; j < 2 * UNKNOWNS; j++) {
				double tmp = a[c][j];

				a[c][j] = a[p][j];
				a[p][j] = tmp;
			}
		for (int j = 2 * UNKNOWNS - 1; j >= c; j--)
			a[c][j] /= a[c][c];
		for (int r = 0; r < UNKNOWNS; r++) {
			double f = a[r][c];

			if (r == c || f == 0.0)
				continue;
			for (int j = c; j < 2 * UNKNOWNS; j++)
				a[r][j] -= f * a[c][j];
		}
	}
	for (int i = 0; i < UNKNOWNS; i++)
		for (int j = 0; j < UNKNOWNS; j++)
			inv[i][j] = a[i][UNKNOWNS + j];
	return 0;
}

/* Least squares over the sectors' rows (hard_iron_tracker.h): offset, its sigma, coverage. */
static void fit(struct hard_iron_tracker *t, double t_s, double horizontal_ut, double up_ut)
{
	double n[UNKNOWNS][UNKNOWNS] = { { 0 } }, inv[UNKNOWNS][UNKNOWNS], b[UNKNOWNS] = { 0 }, x[UNKNOWNS] = { 0 };
	double rows[2 * HARD_IRON_SECTORS][UNKNOWNS + 1], rss = 0.0, s2;
	double max_age_s = SECTOR_MAX_AGE_TC * t->config.time_constant_s;
	int k = 0, nrows = 0;

	t->has_estimate = false;
	for (int i = 0; i < HARD_IRON_SECTORS; i++) {
		const struct hard_iron_sector *s = &t->sector[i];
		double *ra = rows[nrows], *rb = rows[nrows + 1];

		if (s->weight_s < SECTOR_MIN_WEIGHT_S || t_s - s->t_s > max_age_s)
			continue;
		/* |h|^2 = 2 h . delta + c, scaled by 1 / 2H so that both rows are in uT */
		for (int j = 0; j < 3; j++) {
			ra[j] = s->h_ut[j] / horizontal_ut;
			rb[j] = s->up[j];
		}
		ra[3] = 0.5 / horizontal_ut;
		ra[4] = 0.5 * s->h2_ut2 / horizontal_ut;
		rb[3] = 0.0;
		rb[4] = s->m_up_ut - up_ut;
		nrows += 2;
		k++;
	}
	t->coverage_deg = k * (360.0 / HARD_IRON_SECTORS);
	if (k < FIT_MIN_SECTORS)
		return;
	for (int r = 0; r < nrows; r++)
		for (int i = 0; i < UNKNOWNS; i++) {
			b[i] += rows[r][i] * rows[r][UNKNOWNS];
			for (int j = 0; j < UNKNOWNS; j++)
				n[i][j] += rows[r][i] * rows[r][j];
		}
	if (invert4(n, inv) != 0)
		return;
	for (int i = 0; i < UNKNOWNS; i++)
		for (int j = 0; j < UNKNOWNS; j++)
			x[i] += inv[i][j] * b[j];
	for (int r = 0; r < nrows; r++) {
		double e = -rows[r][UNKNOWNS];

		for (int i = 0; i < UNKNOWNS; i++)
			e += rows[r][i] * x[i];
		rss += e * e;
	}
	s2 = fmax(rss / (nrows - UNKNOWNS), FIT_SIGMA_FLOOR_UT * FIT_SIGMA_FLOOR_UT);
	for (int i = 0; i < 3; i++) {
		t->estimate_ut[i] = x[i];
		t->sigma_ut[i] = sqrt(fmax(0.0, inv[i][i] * s2));
	}
	t->fit_horizontal_ut = sqrt(fmax(0.0, x[3] + x[0] * x[0] + x[1] * x[1]));
	t->has_estimate = true;
}

/* Whether the fit can decide (coverage, precision) and whether it differs from the applied
 * correction by more than its uncertainty explains (and min_change_ut). */
static bool fit_decides(const struct hard_iron_tracker *t, double min_change_ut, bool *differs)
{
	const struct hard_iron_tracker_config *cfg = &t->config;
	double d[3], z = 0.0, sigma_max = 0.0;

	*differs = false;
	/* a step seen is decided on min_coverage_deg; a drift can wait for a whole turn (half a
	 * turn of a tilted robot read a planar calibration's limits as 0.7 uT: bench_availability) */
	if (!t->has_estimate ||
	    t->coverage_deg + 1e-9 < (t->state == HARD_IRON_SUSPECT || t->refining ? cfg->min_coverage_deg : 360.0))
		return false;
	vec3_sub(t->estimate_ut, t->applied_ut, d);
	for (int i = 0; i < 3; i++) {
		sigma_max = fmax(sigma_max, t->sigma_ut[i]);
		z = fmax(z, fabs(d[i]) / fmax(t->sigma_ut[i], 1e-9));
	}
	if (sigma_max > cfg->max_sigma_ut)
		return false;
	*differs = z > cfg->decide_sigmas && vec3_norm(d) > min_change_ut;
	return true;
}

static void baselines_clear(struct hard_iron_tracker *t);

static enum hard_iron_state settled_state(const struct hard_iron_tracker *t)
{
	return vec3_norm(t->applied_ut) > 0.0 ? HARD_IRON_APPLIED : HARD_IRON_TRACKING;
}

static void slew(struct hard_iron_tracker *t, double dt_s)
{
	double d[3], len, step;

	vec3_sub(t->target_ut, t->applied_ut, d);
	len = vec3_norm(d);
	step = (t->fast_slew ? t->config.step_slew_ut_per_s : t->config.track_slew_ut_per_s) * dt_s;
	if (len <= step || len < SLEW_DONE_UT) {
		memcpy(t->applied_ut, t->target_ut, sizeof(t->applied_ut));
		if (t->fast_slew) {
			t->fast_slew = false;
			t->hold_changed = true;
			t->state = settled_state(t);
			/* the residuals are judged afresh under the new correction */
			baselines_clear(t);
		}
		return;
	}
	for (int i = 0; i < 3; i++)
		t->applied_ut[i] += d[i] * (step / len);
}

/* The residuals this heading sector showed so far under the correction in force: what the
 * calibration leaves (a residual soft iron makes |h| swing with the heading by a percent or
 * two, a tilted robot shows the offset along its own z) is no change. */
static void baseline_add(struct hard_iron_sector *s, double tc_s, double t_s, double dt_s, const double r[2])
{
	double a;

	if (s->baseline_weight_s > 0.0)
		s->baseline_weight_s *= exp(-fmax(0.0, t_s - s->baseline_t_s) / tc_s);
	s->baseline_weight_s += dt_s;
	s->baseline_t_s = t_s;
	a = dt_s / s->baseline_weight_s;
	for (int i = 0; i < 2; i++)
		s->baseline_ut[i] += a * (r[i] - s->baseline_ut[i]);
}

static bool baseline_ready(const struct hard_iron_tracker *t, const struct hard_iron_sector *s, double t_s)
{
	return s->baseline_weight_s >= SECTOR_MIN_WEIGHT_S &&
	       t_s - s->baseline_t_s <= SECTOR_MAX_AGE_TC * t->config.time_constant_s;
}

static void baselines_clear(struct hard_iron_tracker *t)
{
	for (int i = 0; i < HARD_IRON_SECTORS; i++)
		t->sector[i].baseline_weight_s = 0.0;
	t->detector_ready = false;
}

/* A fit has decided (the calibration's offset confirmed, or changed): from now on the
 * detector judges against the sectors' baselines. */
static void proven(struct hard_iron_tracker *t)
{
	if (t->unproven)
		t->detector_ready = false;
	t->unproven = false;
}

/* While unproven: the one level of the residuals for all headings. With the calibration
 * right, |h| is the same at every heading and so is m . u (what it leaves of soft iron, a
 * percent or two of |h|, is well inside detect_ut); an offset makes |h| swing by its
 * horizontal part with the heading and moves m . u. A level, not the reference itself: the
 * field where the robot starts may differ from the calibration's (a building's steel, a
 * planar fit's WMM vertical) without any change of the robot's own iron. It stops learning
 * while the detector's fast mean has left it, so that a step does not pull it along. */
static void level_add(struct hard_iron_tracker *t, double dt_s, const double r[2])
{
	double a;

	if (t->detector_ready && hypot(t->fast_ut[0], t->fast_ut[1]) > t->config.detect_ut)
		return;
	t->level_weight_s = t->level_weight_s * exp(-dt_s / t->config.time_constant_s) + dt_s;
	a = dt_s / t->level_weight_s;
	for (int i = 0; i < 2; i++)
		t->level_ut[i] += a * (r[i] - t->level_ut[i]);
}

/* The residuals' departure from what the detector judges them against (while unproven the
 * one level, else the sector's baseline); false when there is nothing to judge against yet. */
static bool departure(const struct hard_iron_tracker *t, const struct hard_iron_sector *s, double t_s,
		      const double r[2], double shift[2])
{
	const double *ref;

	if (t->unproven) {
		if (t->level_weight_s < SECTOR_MIN_WEIGHT_S)
			return false;
		ref = t->level_ut;
	} else if (baseline_ready(t, s, t_s)) {
		ref = s->baseline_ut;
	} else {
		return false;
	}
	for (int i = 0; i < 2; i++)
		shift[i] = r[i] - ref[i];
	return true;
}

/* A fast mean of the residuals' departure from their sector's baseline; true when it has
 * exceeded detect_ut for detect_persist_s (net, of trusted samples). */
static bool detector_step(struct hard_iron_tracker *t, double dt_s, const double shift[2])
{
	const struct hard_iron_tracker_config *cfg = &t->config;
	double a = 1.0 - exp(-dt_s / DETECT_FAST_S);

	if (!t->detector_ready) {
		memcpy(t->fast_ut, shift, sizeof(t->fast_ut));
		t->persist_s = 0.0;
		t->detector_ready = true;
		return false;
	}
	for (int i = 0; i < 2; i++)
		t->fast_ut[i] += a * (shift[i] - t->fast_ut[i]);
	if (hypot(t->fast_ut[0], t->fast_ut[1]) > cfg->detect_ut)
		t->persist_s += dt_s;
	else
		t->persist_s = fmax(0.0, t->persist_s - dt_s);
	return t->persist_s >= cfg->detect_persist_s;
}

/* While suspect: the fast mean of the departure from the old baselines goes on; true once it
 * has stayed within detect_ut for detect_persist_s over at least a quarter turn of sectors (a
 * step's horizontal part vanishes only near two headings, across the field's direction). */
static bool suspicion_lifted(struct hard_iron_tracker *t, double dt_s, int sector, const double shift[2])
{
	const struct hard_iron_tracker_config *cfg = &t->config;
	double a = 1.0 - exp(-dt_s / DETECT_FAST_S);
	int seen = 0;

	for (int i = 0; i < 2; i++)
		t->fast_ut[i] += a * (shift[i] - t->fast_ut[i]);
	if (hypot(t->fast_ut[0], t->fast_ut[1]) > cfg->detect_ut) {
		t->back_s = 0.0;
		t->back_sectors = 0;
		return false;
	}
	t->back_s += dt_s;
	t->back_sectors |= 1u << sector;
	for (int i = 0; i < HARD_IRON_SECTORS; i++)
		seen += (t->back_sectors >> i) & 1u;
	return t->back_s >= cfg->detect_persist_s && seen >= HARD_IRON_SECTORS / 4 + 1;
}

void hard_iron_tracker_update(struct hard_iron_tracker *t, const struct hard_iron_input *in)
{
	const struct hard_iron_tracker_config *cfg = &t->config;
	double dt_s, up[3], up_ut, horizontal_ut, r[2], shift[2];
	struct hard_iron_sector *s;
	bool differs;
	int sector;

	if (t->state == HARD_IRON_OFF)
		return;
	dt_s = isfinite(t->last_t_s) ? fmin(fmax(in->t_s - t->last_t_s, 0.0), MAX_STEP_S) : 0.0;
	t->last_t_s = in->t_s;
	slew(t, dt_s);
	if (!in->trusted || !(in->field_ut > 0.0) || !isfinite(in->dip_deg) || !isfinite(in->heading_deg) ||
	    vec3_normalize(in->accel_mps2, up) <= 0.0)
		return;

	reference_components(in, &up_ut, &horizontal_ut);
	residuals(in->mag_ut, t->applied_ut, up, up_ut, horizontal_ut, r);
	sector = (int)floor(angle_wrap_360_deg(in->heading_deg) / (360.0 / HARD_IRON_SECTORS)) % HARD_IRON_SECTORS;
	s = &t->sector[sector];
	dt_s = dt_s > 0.0 ? dt_s : 1e-3;
	if (t->state == HARD_IRON_SUSPECT && !t->fast_slew && departure(t, s, in->t_s, r, shift)) {
		if (suspicion_lifted(t, dt_s, sector, shift)) {
			/* the field is back to what the correction in force says, over a quarter
			 * turn: the iron has gone (the robot drove past it); what the fresh sectors
			 * hold is partly its field */
			t->dismissed++;
			t->state = settled_state(t);
			sectors_clear(t);
			t->detector_ready = false;
			proven(t);
			return;
		}
	}
	if (t->state != HARD_IRON_SUSPECT && !t->fast_slew) {
		if (departure(t, s, in->t_s, r, shift)) {
			if (detector_step(t, dt_s, shift)) {
				t->state = HARD_IRON_SUSPECT;
				t->suspect_since_s = in->t_s;
				t->hold_changed = false;
				t->detections++;
				t->back_s = 0.0;
				t->back_sectors = 0;
				/* the baselines stay: they say what the correction in force gives, which
				 * tells a step from a visit (suspicion_lifted) */
				sectors_clear(t);
				return;
			}
		}
		/* robust weighting: a sample far from what this heading showed so far (a
		 * disturbance the gates let through, or a step before it is seen) teaches
		 * nothing */
		if (baseline_ready(t, s, in->t_s) &&
		    hypot(r[0] - s->baseline_ut[0], r[1] - s->baseline_ut[1]) > cfg->reject_ut)
			return;
		if (t->unproven)
			level_add(t, dt_s, r);
		baseline_add(s, cfg->time_constant_s, in->t_s, dt_s, r);
	}
	sector_add(s, cfg->time_constant_s, in->t_s, dt_s, in->mag_ut, up);
	/* near a magnetic pole the horizontal field is lost anyway: keep the scale sane */
	fit(t, in->t_s, fmax(horizontal_ut, 1.0), up_ut);
	/* the whole turn after a step decided on half a turn: its fit is the step's, to the last
	 * sigma (the half turn's can be off by a few tenths at 25 uT) */
	if (t->fast_slew ||
	    !fit_decides(t, t->refining && t->coverage_deg + 1e-9 >= 360.0 ? 0.0 : cfg->min_change_ut, &differs))
		return;
	if (t->state == HARD_IRON_SUSPECT) {
		if (differs) {
			memcpy(t->target_ut, t->estimate_ut, sizeof(t->target_ut));
			t->fast_slew = true;
			t->refining = true;
			t->refine_since_s = in->t_s;
			t->accepted++;
		} else {
			t->dismissed++;
			t->state = settled_state(t);
			baselines_clear(t);
		}
		proven(t);
		return;
	}
	proven(t);
	/* until every sector's data is from after the step (their age limit) */
	if (t->coverage_deg + 1e-9 >= 360.0 &&
	    in->t_s - t->refine_since_s > SECTOR_MAX_AGE_TC * cfg->time_constant_s)
		t->refining = false;
	if (differs) {
		/* a drift: follow it slowly, published all the while (one acceptance per episode:
		 * the target moves on with the estimate until the correction has caught up) */
		double lag[3];

		vec3_sub(t->target_ut, t->applied_ut, lag);
		if (vec3_norm(lag) < SLEW_DONE_UT)
			t->accepted++;
		memcpy(t->target_ut, t->estimate_ut, sizeof(t->target_ut));
		t->state = HARD_IRON_APPLIED;
	}
}

bool hard_iron_tracker_holding(const struct hard_iron_tracker *t, double t_s)
{
	if (t->fast_slew)
		return true;
	return t->state == HARD_IRON_SUSPECT && t_s - t->suspect_since_s < t->config.hold_max_s;
}
