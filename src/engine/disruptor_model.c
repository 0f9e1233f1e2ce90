/* disruptor_model: learnt fields of known disruptors (disruptor_model.h). */
#include "headingd/engine/disruptor_model.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

/* the residual RMS is taken no smaller than this: a noiseless fit (the simulator without
 * noise) would otherwise call any rounding a misfit */
#define DISRUPTOR_MODEL_SIGMA_FLOOR_UT 0.05
/* the horizontal field is taken no weaker than this fraction of |B| in the learnt test (near
 * the poles the heading is lost anyway) */
#define DISRUPTOR_MODEL_MIN_COS_DIP 0.17

void disruptor_model_config_defaults(struct disruptor_model_config *cfg)
{
	cfg->learn = true;
	cfg->learnt_sigma_deg = 0.25;
	cfg->min_active_s = 5.0;
	cfg->drop_sigmas = 3.0;
	cfg->drop_after_s = 0.3;
	cfg->edge_floor_ut = 1.0;
}

void disruptor_model_reset(struct disruptor_model *m)
{
	memset(m, 0, sizeof(*m));
	m->state = DISRUPTOR_MODEL_LEARNING;
	m->last_t_s = NAN;
	m->misfit_last_t_s = NAN;
	m->dropped_t_s = NAN;
}

const char *disruptor_model_state_name(enum disruptor_model_state state)
{
	switch (state) {
	case DISRUPTOR_MODEL_LEARNING: return "learning";
	case DISRUPTOR_MODEL_LEARNT: return "learnt";
	case DISRUPTOR_MODEL_DROPPED: return "dropped";
	}
	return "?";
}

static void add_row(struct disruptor_model *m, const double row[4], double y)
{
	for (int i = 0; i < 4; i++) {
		for (int j = 0; j < 4; j++)
			m->ata[i][j] += row[i] * row[j];
		m->atb[i] += row[i] * y;
	}
	m->btb += y * y;
}

/* Invert the 4x4 symmetric positive matrix a by Gauss-Jordan with partial pivoting;
 * -1 when it is singular (relative to its scale). */
static int invert4(const double a[4][4], double inv[4][4])
{
	double w[4][8], scale = 0.0;

	for (int i = 0; i < 4; i++) {
		for (int j = 0; j < 4; j++) {
			w[i][j] = a[i][j];
			w[i][j + 4] = i == j;
			scale = fmax(scale, fabs(a[i][j]));
		}
	}
	if (!(scale > 0.0))
		return -1;
	for (int c = 0; c < 4; c++) {
		int p = c;

		for (int r = c + 1; r < 4; r++)
			if (fabs(w[r][c]) > fabs(w[p][c]))
				p = r;
		if (fabs(w[p][c]) < 1e-13 * scale)
			return -1;
		if (p != c)
			for (int j = 0; j < 8; j++) {
				double t = w[c][j];

				w[c][j] = w[p][j];
				w[p][j] = t;
			}
		for (int j = 0; j < 8; j++)
			if (j != c)
				w[c][j] /= w[c][c];
		w[c][c] = 1.0;
		for (int r = 0; r < 4; r++) {
			double f = w[r][c];

			if (r == c || f == 0.0)
				continue;
			for (int j = 0; j < 8; j++)
				w[r][j] -= f * w[c][j];
		}
	}
	for (int i = 0; i < 4; i++)
		for (int j = 0; j < 4; j++)
			inv[i][j] = w[i][j + 4];
	return 0;
}

/* Largest eigenvalue of a symmetric positive semi-definite 3x3 matrix (power iteration:
 * from a start with a part along every axis it converges to it). */
static double max_eigenvalue3(const double c[3][3])
{
	double v[3] = { 1.0, 0.7, 0.4 }, lambda = 0.0;

	for (int k = 0; k < 50; k++) {
		double w[3], n;

		mat3_mul_vec(c, v, w);
		n = vec3_norm(w);
		if (!(n > 0.0))
			return 0.0;
		lambda = n / vec3_norm(v);
		vec3_scale(w, 1.0 / n, v);
	}
	return lambda;
}

int disruptor_model_refit(struct disruptor_model *m)
{
	double inv[4][4], x[4], rss, s2;
	long rows = 2 * m->samples;

	m->have_fit = false;
	if (rows <= 4 || invert4(m->ata, inv) < 0)
		return -1;
	for (int i = 0; i < 4; i++) {
		x[i] = 0.0;
		for (int j = 0; j < 4; j++)
			x[i] += inv[i][j] * m->atb[j];
	}
	/* RSS = y^T y - x^T A^T y at the least-squares solution */
	rss = m->btb;
	for (int i = 0; i < 4; i++)
		rss -= x[i] * m->atb[i];
	s2 = rss > 0.0 ? rss / (double)(rows - 4) : 0.0;
	m->sigma_ut = fmax(sqrt(s2), DISRUPTOR_MODEL_SIGMA_FLOOR_UT);
	for (int i = 0; i < 3; i++) {
		m->field_ut[i] = x[i];
		for (int j = 0; j < 3; j++)
			m->cov_ut2[i][j] = m->sigma_ut * m->sigma_ut * inv[i][j];
	}
	m->worst_sigma_ut = sqrt(max_eigenvalue3(m->cov_ut2));
	m->have_fit = isfinite(m->worst_sigma_ut) && isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]);
	return m->have_fit ? 0 : -1;
}

static bool enough_data(const struct disruptor_model *m, const struct disruptor_model_config *cfg,
			double field_ut, double dip_deg)
{
	double horizontal_ut = field_ut * fmax(cos(dip_deg * RAD_PER_DEG), DISRUPTOR_MODEL_MIN_COS_DIP);

	double allowed_ut = fmax(horizontal_ut * tan(cfg->learnt_sigma_deg * RAD_PER_DEG),
				 DISRUPTOR_MODEL_NOISE_FRACTION * m->sigma_ut);

	return m->have_fit && m->samples >= DISRUPTOR_MODEL_MIN_SAMPLES && m->active_s >= cfg->min_active_s &&
	       m->worst_sigma_ut <= allowed_ut;
}

static bool observation_usable(const struct disruptor_observation *obs)
{
	return isfinite(obs->t_s) && obs->field_ut > 0.0 && isfinite(obs->dip_deg) && isfinite(obs->mag_body_ut[0]) &&
	       isfinite(obs->mag_body_ut[1]) && isfinite(obs->mag_body_ut[2]) && isfinite(obs->up[0]) &&
	       isfinite(obs->up[1]) && isfinite(obs->up[2]);
}

void disruptor_model_learn(struct disruptor_model *m, const struct disruptor_model_config *cfg,
			   const struct disruptor_observation *obs)
{
	const double *b = obs->mag_body_ut;
	double w = 1.0 / (2.0 * obs->field_ut);
	double sphere[4], vertical[4];

	if (!cfg->learn || !observation_usable(obs))
		return;
	/* sphere: (2 m.d - c) / 2F = |m|^2 / 2F */
	for (int i = 0; i < 3; i++)
		sphere[i] = 2.0 * b[i] * w;
	sphere[3] = -w;
	add_row(m, sphere, vec3_dot(b, b) * w);
	/* vertical: u.d = u.m + F sin I */
	for (int i = 0; i < 3; i++)
		vertical[i] = obs->up[i];
	vertical[3] = 0.0;
	add_row(m, vertical, vec3_dot(obs->up, b) + obs->field_ut * sin(obs->dip_deg * RAD_PER_DEG));
	/* time: the gap to the last sample, counted up to 0.1 s (a line off for a while does
	 * not count its off time) */
	if (isfinite(m->last_t_s) && obs->t_s > m->last_t_s)
		m->active_s += fmin(obs->t_s - m->last_t_s, 0.1);
	m->last_t_s = obs->t_s;
	m->samples++;
	disruptor_model_refit(m);
	if (m->state != DISRUPTOR_MODEL_LEARNT && enough_data(m, cfg, obs->field_ut, obs->dip_deg)) {
		m->state = DISRUPTOR_MODEL_LEARNT;
		m->misfit = false;
		m->misfit_z2 = 0.0;
		m->misfit_last_t_s = NAN;
	}
}

static void model_drop(struct disruptor_model *m, double t_s)
{
	unsigned long drops = m->drops + 1;

	disruptor_model_reset(m);
	m->state = DISRUPTOR_MODEL_DROPPED;
	m->drops = drops;
	m->dropped_t_s = t_s;
}

bool disruptor_model_check(struct disruptor_model *m, const struct disruptor_model_config *cfg,
			   const struct disruptor_observation *obs)
{
	double corrected[3], e_field, e_vertical, z2, dt, k, limit;

	if (m->state != DISRUPTOR_MODEL_LEARNT || !m->have_fit || !observation_usable(obs))
		return false;
	vec3_sub(obs->mag_body_ut, m->field_ut, corrected);
	e_field = vec3_norm(corrected) - obs->field_ut;
	e_vertical = vec3_dot(obs->up, corrected) + obs->field_ut * sin(obs->dip_deg * RAD_PER_DEG);
	limit = cfg->drop_sigmas * cfg->drop_sigmas;
	z2 = fmin((e_field * e_field + e_vertical * e_vertical) / (2.0 * m->sigma_ut * m->sigma_ut), 4.0 * limit);
	/* exponential average over DISRUPTOR_MODEL_MISFIT_TAU_S of active time: a gap (the
	 * line was off) restarts it from this sample */
	dt = isfinite(m->misfit_last_t_s) ? obs->t_s - m->misfit_last_t_s : INFINITY;
	if (!(dt >= 0.0) || dt > 0.5) {
		m->misfit_z2 = z2;
		m->misfit = false;
	} else {
		k = 1.0 - exp(-dt / DISRUPTOR_MODEL_MISFIT_TAU_S);
		m->misfit_z2 += k * (z2 - m->misfit_z2);
	}
	m->misfit_last_t_s = obs->t_s;
	if (m->misfit_z2 <= limit) {
		m->misfit = false;
		return false;
	}
	if (!m->misfit) {
		m->misfit = true;
		m->misfit_since_s = obs->t_s;
	}
	if (obs->t_s - m->misfit_since_s < cfg->drop_after_s)
		return false;
	model_drop(m, obs->t_s);
	return true;
}

bool disruptor_model_check_edge(struct disruptor_model *m, const struct disruptor_model_config *cfg, double t_s,
				const double jump_ut[3], double dt_s, double field_ut)
{
	double diff[3], allowance;

	if (m->state != DISRUPTOR_MODEL_LEARNT || !m->have_fit || !(dt_s >= 0.0) ||
	    dt_s > DISRUPTOR_MODEL_EDGE_MAX_GAP_S)
		return false;
	vec3_sub(jump_ut, m->field_ut, diff);
	allowance = cfg->edge_floor_ut + 5.0 * sqrt(2.0) * m->sigma_ut +
		    (field_ut > 0.0 ? field_ut : 0.0) * DISRUPTOR_MODEL_EDGE_TURN_RAD_PER_S * dt_s;
	if (!(vec3_norm(diff) > allowance))
		return false;
	model_drop(m, t_s);
	return true;
}

void disruptor_set_reset(struct disruptor_set *set)
{
	memset(set, 0, sizeof(*set));
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++)
		disruptor_model_reset(&set->lines[i]);
}

static bool line_learnt(const struct disruptor_set *set, const struct disruptor_model_config *cfg, int i)
{
	return cfg->learn && set->lines[i].state == DISRUPTOR_MODEL_LEARNT && set->lines[i].have_fit;
}

/* mag minus the fields of the learnt lines in active, except line skip (-1: none). */
static void subtract_learnt(const struct disruptor_set *set, const struct disruptor_model_config *cfg,
			    unsigned active, int skip, const double mag_ut[3], double out_ut[3])
{
	memcpy(out_ut, mag_ut, 3 * sizeof(double));
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++)
		if ((active & (1u << i)) && i != skip && line_learnt(set, cfg, i))
			vec3_sub(out_ut, set->lines[i].field_ut, out_ut);
}

/* Track switchings: returns whether this sample is skipped. */
static bool switching_step(struct disruptor_set *set, const struct disruptor_model_config *cfg, double t_s,
			   unsigned active, const double mag_body_ut[3], bool fresh)
{
	unsigned switched = set->have_active ? set->last_active ^ active : 0u;
	unsigned learnt_switched = 0;

	set->have_active = true;
	set->last_active = active;
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++)
		if ((switched & (1u << i)) && line_learnt(set, cfg, i))
			learnt_switched |= 1u << i;
	if (switched) {
		set->skipping = learnt_switched != 0;
		set->edge_pending = false;
		/* one learnt line alone, with a clean reading before it not long ago */
		if (learnt_switched == switched && (switched & (switched - 1)) == 0 && set->have_previous &&
		    set->previous_active == (active ^ switched) && t_s - set->previous_t_s <= DISRUPTOR_MODEL_EDGE_MAX_GAP_S) {
			set->edge_pending = true;
			set->edge_line = __builtin_ctz(switched);
			set->edge_on = (active & switched) != 0;
			set->edge_t_s = set->previous_t_s;
			memcpy(set->edge_before_ut, set->previous_mag_body_ut, sizeof(set->edge_before_ut));
		}
		return set->skipping;
	}
	if (set->skipping && !fresh)
		return true;
	set->skipping = false;
	if (!fresh)
		return false;
	if (set->edge_pending) {
		double jump[3];

		set->edge_pending = false;
		vec3_sub(mag_body_ut, set->edge_before_ut, jump);
		if (!set->edge_on)
			vec3_scale(jump, -1.0, jump);
		/* the other lines did not switch: their fields cancel in the difference */
		disruptor_model_check_edge(&set->lines[set->edge_line], cfg, t_s, jump, t_s - set->edge_t_s,
					   vec3_norm(mag_body_ut));
	}
	set->have_previous = true;
	set->previous_t_s = t_s;
	set->previous_active = active;
	memcpy(set->previous_mag_body_ut, mag_body_ut, sizeof(set->previous_mag_body_ut));
	return false;
}

enum disruptor_set_verdict disruptor_set_correct(struct disruptor_set *set, const struct disruptor_model_config *cfg,
						 double t_s, unsigned active, const double mag_body_ut[3], bool fresh,
						 double corrected_ut[3])
{
	bool skip = cfg->learn && switching_step(set, cfg, t_s, active, mag_body_ut, fresh);

	subtract_learnt(set, cfg, active, -1, mag_body_ut, corrected_ut);
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++)
		if ((active & (1u << i)) && !line_learnt(set, cfg, i))
			return DISRUPTOR_SET_HOLD;
	return skip ? DISRUPTOR_SET_SKIP : DISRUPTOR_SET_CLEAR;
}

void disruptor_set_observe(struct disruptor_set *set, const struct disruptor_model_config *cfg, unsigned active,
			   const struct disruptor_observation *obs_uncorrected, bool attitude_ok, bool published)
{
	struct disruptor_observation obs = *obs_uncorrected;
	int unlearnt = -1, unlearnt_count = 0, learnt_count = 0;

	if (!cfg->learn || !attitude_ok || !active)
		return;
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++) {
		if (!(active & (1u << i)))
			continue;
		if (line_learnt(set, cfg, i)) {
			learnt_count++;
		} else {
			unlearnt = i;
			unlearnt_count++;
		}
	}
	if (unlearnt_count == 1) {
		/* the field with the learnt lines out is this line's alone */
		subtract_learnt(set, cfg, active, unlearnt, obs_uncorrected->mag_body_ut, obs.mag_body_ut);
		disruptor_model_learn(&set->lines[unlearnt], cfg, &obs);
		return;
	}
	if (unlearnt_count > 1)
		return;  /* two unknown fields at once: neither can be told */
	for (int i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++) {
		if (!(active & (1u << i)))
			continue;
		/* judged on the field with the other learnt lines out; a sum that misfits drops all */
		subtract_learnt(set, cfg, active, i, obs_uncorrected->mag_body_ut, obs.mag_body_ut);
		if (disruptor_model_check(&set->lines[i], cfg, &obs))
			continue;
		if (published && learnt_count == 1)
			disruptor_model_learn(&set->lines[i], cfg, &obs);
	}
}
