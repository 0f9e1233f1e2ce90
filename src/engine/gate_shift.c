/* gate_shift: CUSUMs of the field and dip residuals (gate_shift.h). */
#include "headingd/engine/gate_shift.h"

#include <math.h>
#include <string.h>

#include "headingd/engine/gate_noise.h"
#include "headingd/engine/heading.h"
#include "headingd/base/vec3.h"

/* The drift, in sigma of one reading: white noise crosses 1.5 sigma on 13 % of the readings
 * and the sums fall by 1.5 sigma a reading on average, so at 4 sigma a clean sensor fires about
 * once in 10^6 readings per sum (Siegmund's approximation). */
#define GATE_SHIFT_DRIFT_SIGMAS 1.5
/* ... and at least this share of the configured local tolerance (4 % and 2 deg: 2 % and 1 deg),
 * what a clean residual can hold at datasheet noise without being a disturbance. */
#define GATE_SHIFT_DRIFT_SHARE 0.5
/* each sum is kept at most this many times its threshold (gate_shift.h: the cap) */
#define GATE_SHIFT_CAP 2.0
/* The recent field: an exponential average of the clean readings with this time constant.
 * Against the 20-s local averages the sums added up what a tumble calibration leaves at twice
 * datasheet noise (the dip 1.5-3 deg under its average for seconds in a tilted spin) and held
 * up to 2 % of bench_availability's spins; against the last second that swing is gone, and a
 * motor's step is not (the average does not learn while a gate fires). 0.3, 1, 3 and 10 s
 * caught bench_gates' 5 uT pulses alike. */
#define GATE_SHIFT_REFERENCE_S 1.0

void gate_shift_reset(struct gate_shift *g)
{
	memset(g, 0, sizeof(*g));
}

/* one sum's step: up accumulates r - drift, down -r - drift, each within [0, cap] */
static bool shift_step(double *up, double *down, double r, double drift, double threshold)
{
	double cap = GATE_SHIFT_CAP * threshold;

	*up = fmin(cap, fmax(0.0, *up + r - drift));
	*down = fmin(cap, fmax(0.0, *down - r - drift));
	return *up > threshold || *down > threshold;
}

unsigned gate_shift_update(struct gate_shift *g, const struct gate_config *cfg, const struct gate_inputs *in,
			   bool fresh)
{
	double h = cfg->shift_sigmas, drift, r;
	unsigned fired = 0;

	if (!(h > 0.0) || !cfg->local_enabled || !in->has_local || !in->has_noise || !g->recent.have ||
	    g->recent.weight_s + 1e-9 < GATE_SHIFT_REFERENCE_S) {
		/* the sums start afresh; the recent field keeps learning (gate_shift_learn) */
		g->field_up_ut = g->field_down_ut = g->dip_up_deg = g->dip_down_deg = 0.0;
		g->last_fired = 0;
		return 0;
	}
	if (!fresh)
		return g->last_fired;
	if (cfg->field_enabled && in->field_sigma_ut > 0.0) {
		r = isfinite(in->field_ut) ? in->field_ut - g->recent.field_ut : 0.0;
		drift = fmax(GATE_SHIFT_DRIFT_SIGMAS * in->field_sigma_ut,
			     GATE_SHIFT_DRIFT_SHARE * cfg->local_field_tolerance_pct / 100.0 * g->recent.field_ut);
		if (shift_step(&g->field_up_ut, &g->field_down_ut, r, drift, h * in->field_sigma_ut))
			fired |= HEADING_REJECT_FIELD;
	}
	if (cfg->dip_enabled && in->dip_sigma_deg > 0.0) {
		r = isfinite(in->dip_deg) ? angle_diff_deg(in->dip_deg, g->recent.dip_deg) : 0.0;
		drift = fmax(GATE_SHIFT_DRIFT_SIGMAS * in->dip_sigma_deg, GATE_SHIFT_DRIFT_SHARE * cfg->local_dip_tolerance_deg);
		if (shift_step(&g->dip_up_deg, &g->dip_down_deg, r, drift, h * in->dip_sigma_deg))
			fired |= HEADING_REJECT_DIP;
	}
	g->last_fired = fired;
	return fired;
}

unsigned gate_shift_warmup_update(struct gate_shift *g, const struct gate_config *cfg, const struct gate_inputs *in,
				  bool fresh)
{
	double h = cfg->shift_sigmas, field_ut = in->expected_field_ut, tol_ut, drift, sigma, r;
	unsigned fired = 0;

	if (!(h > 0.0) || !(cfg->warmup_heading_tolerance_deg > 0.0) || !cfg->local_enabled || in->has_local ||
	    !in->has_noise || !(field_ut > 0.0) || !isfinite(field_ut) || !in->has_expected_dip ||
	    !isfinite(in->expected_dip_deg)) {
		g->warm_field_up_ut = g->warm_field_down_ut = g->warm_dip_up_ut = g->warm_dip_down_ut = 0.0;
		g->warm_last_fired = 0;
		return 0;
	}
	if (!fresh)
		return g->warm_last_fired;
	/* the warm-up tolerance as a field deviation: what turns the heading by that much */
	tol_ut = field_ut * cos(fmin(fabs(in->expected_dip_deg), GATE_NOISE_MAX_INCLINATION_DEG) * RAD_PER_DEG) *
		 tan(cfg->warmup_heading_tolerance_deg * RAD_PER_DEG);
	if (cfg->field_enabled && in->field_sigma_ut > 0.0) {
		r = isfinite(in->field_ut) ? in->field_ut - field_ut : 0.0;
		drift = fmax(GATE_SHIFT_DRIFT_SIGMAS * in->field_sigma_ut, GATE_SHIFT_DRIFT_SHARE * tol_ut);
		if (shift_step(&g->warm_field_up_ut, &g->warm_field_down_ut, r, drift, h * in->field_sigma_ut))
			fired |= HEADING_REJECT_FIELD;
	}
	if (cfg->dip_enabled && in->dip_sigma_deg > 0.0) {
		r = isfinite(in->dip_deg) ? field_ut * angle_diff_deg(in->dip_deg, in->expected_dip_deg) * RAD_PER_DEG : 0.0;
		sigma = field_ut * in->dip_sigma_deg * RAD_PER_DEG;
		drift = fmax(GATE_SHIFT_DRIFT_SIGMAS * sigma, GATE_SHIFT_DRIFT_SHARE * tol_ut);
		if (shift_step(&g->warm_dip_up_ut, &g->warm_dip_down_ut, r, drift, h * sigma))
			fired |= HEADING_REJECT_DIP;
	}
	g->warm_last_fired = fired;
	return fired;
}

void gate_shift_learn(struct gate_shift *g, const struct gate_config *cfg, double t_s, double field_ut,
		      double dip_deg, bool clean)
{
	struct gate_config recent = *cfg;

	/* the local averages' own update, a cumulative mean until a second of data, then
	 * exponential with a second's time constant */
	recent.local_enabled = true;
	recent.local_time_constant_s = GATE_SHIFT_REFERENCE_S;
	gate_local_update(&g->recent, &recent, t_s, field_ut, dip_deg, clean, false);
}
