/* gate_odometry: the heading against the odometry's yaw rate (gate_odometry.h). */
#include "headingd/engine/gate_odometry.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

/* The reference follows the trusted headings with this time constant: its own noise is then
 * sigma_h sqrt(dt / 2 tau) (0.16 sigma_h at 100 Hz), and the odometry's error enters it as
 * about error x tau (1 deg/s + 5 % of 30 deg/s: 0.5 deg). Shorter lets a disturbance that grows
 * slowly pull the reference along; longer lets the odometry's error in. */
#define GATE_ODOMETRY_TIME_CONSTANT_S 0.2
/* The noise part of the allowance is at least this: the heading's error is not all white
 * noise (the lag of the accelerometer's low-pass and of the odometry's own dv/dt correction
 * on a manoeuvre: up to 1 deg in test_motion's noise-free drive, which a noise estimate of
 * ~0 would gate). 2 deg is what the gate is there to catch. */
#define GATE_ODOMETRY_MIN_NOISE_DEG 1.5
/* One trusted sample weighs at most this much time (a gap is one sample, as in gate_local). */
#define GATE_ODOMETRY_MAX_STEP_S 0.1

void gate_odometry_config_defaults(struct gate_odometry_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->enabled = true;
	/* Wheel odometry's yaw rate is the difference of two wheel speeds over the track: a 1 %
	 * mismatch of the wheels' radii on a 0.3 m track at 1 m/s is 1.9 deg/s of bias, slip in a
	 * turn a few percent of the rate. bench_gates' odometry with 1 deg/s of bias, 1 deg/s of
	 * noise and 3 % of scale error rejects no clean sample at these values. */
	cfg->yaw_rate_error_dps = 1.0;
	cfg->yaw_scale_error_pct = 5.0;
	/* bench_gates' hold table, 5 uT across the field for 3 s in 10: 2 s caught 94-96 % of
	 * the moved samples mid-run, 4 s 98-99.9 %, and held fewer clean ones (a reference
	 * re-anchored on a disturbed heading holds the clean ones after it); 1 s pulses are
	 * caught alike from 0.5 s on. A disturbance that stays is held 4 s, plus the hold-off. */
	cfg->hold_s = 4.0;
}

void gate_odometry_reset(struct gate_odometry *g)
{
	memset(g, 0, sizeof(*g));
}

void gate_odometry_propagate(struct gate_odometry *g, const struct gate_odometry_config *cfg, double t_s,
			     double yaw_rate_ccw_dps)
{
	double dt;

	if (!g->have)
		return;
	if (!cfg->enabled || !isfinite(yaw_rate_ccw_dps) || !isfinite(t_s) || t_s < g->last_t_s) {
		gate_odometry_reset(g);
		return;
	}
	dt = t_s - g->last_t_s;
	g->last_t_s = t_s;
	/* heading is clockwise, the yaw rate counterclockwise (motion_input.h) */
	g->reference_deg = angle_wrap_360_deg(g->reference_deg - yaw_rate_ccw_dps * dt);
	g->budget_deg += (cfg->yaw_rate_error_dps + cfg->yaw_scale_error_pct / 100.0 * fabs(yaw_rate_ccw_dps)) * dt;
}

static bool judging(const struct gate_odometry *g, const struct gate_odometry_config *cfg, double t_s)
{
	return cfg->enabled && g->have && t_s - g->trusted_t_s <= cfg->hold_s;
}

double gate_odometry_allowance_deg(const struct gate_odometry *g, const struct gate_odometry_config *cfg,
				   double t_s, double heading_sigma_deg, double k)
{
	if (!judging(g, cfg, t_s) || !isfinite(heading_sigma_deg) || !(k > 0.0))
		return NAN;
	return fmax(k * heading_sigma_deg * sqrt(1.0 + g->reference_var), GATE_ODOMETRY_MIN_NOISE_DEG) + g->budget_deg;
}

bool gate_odometry_fires(const struct gate_odometry *g, const struct gate_odometry_config *cfg,
			 const struct gate_config *gates, const struct gate_inputs *in, double t_s)
{
	double allowance_deg;

	/* the heading noise (a cos) only when the gate judges: without odometry it never does */
	if (!judging(g, cfg, t_s))
		return false;
	allowance_deg = gate_odometry_allowance_deg(g, cfg, t_s, gate_heading_sigma_deg(in), gates->noise_sigmas);
	if (isnan(allowance_deg))
		return false;
	if (!isfinite(in->heading_deg))
		return true;
	return fabs(angle_diff_deg(in->heading_deg, g->reference_deg)) > allowance_deg;
}

static void seed(struct gate_odometry *g, double t_s, double heading_deg)
{
	gate_odometry_reset(g);
	g->have = true;
	g->reference_deg = heading_deg;
	g->reference_var = 1.0;
	g->last_t_s = t_s;
	g->trusted_t_s = t_s;
}

void gate_odometry_update(struct gate_odometry *g, const struct gate_odometry_config *cfg, double t_s,
			  double heading_deg, bool trusted)
{
	double dt, alpha;

	if (!cfg->enabled || !trusted || !isfinite(heading_deg))
		return;
	if (!g->have || !judging(g, cfg, t_s)) {
		/* the next gate_odometry_propagate carries it on (or, without odometry, forgets it) */
		seed(g, t_s, heading_deg);
		return;
	}
	dt = t_s - g->trusted_t_s;
	g->trusted_t_s = t_s;
	if (!(dt > 0.0) || dt > GATE_ODOMETRY_MAX_STEP_S)
		dt = GATE_ODOMETRY_MAX_STEP_S;
	if (g->weight_s <= 0.0)
		g->weight_s = dt;  /* the seed counts as one sample */
	g->weight_s = fmin(g->weight_s + dt, GATE_ODOMETRY_TIME_CONSTANT_S);
	alpha = fmin(dt / g->weight_s, 1.0);
	g->reference_deg = angle_wrap_360_deg(g->reference_deg + alpha * angle_diff_deg(heading_deg, g->reference_deg));
	g->reference_var = (1.0 - alpha) * (1.0 - alpha) * g->reference_var + alpha * alpha;
	g->budget_deg *= 1.0 - alpha;
}
