/* gates: per-sample trust checks and the hold-off after them (gates.h). */
#include "headingd/engine/gates.h"
#include "headingd/engine/gate_noise.h"
#include "headingd/engine/tilt.h"

#include <math.h>
#include <string.h>

#include "headingd/base/sample.h"
#include "headingd/engine/heading.h"
#include "headingd/base/vec3.h"

/* Slack on time comparisons, so that "0.5 s of samples at 100 Hz" is not lost to rounding
 * of 0.01 steps. */
#define GATE_TIME_EPS_S 1e-9

/* A gap longer than this restarts the tilt average (as it restarts the accel low-pass in
 * heading_engine.c): the old attitude says nothing about the one now. */
#define GATE_TILT_MAX_GAP_S 1.0
/* While the tilt gate fires, a vertical that holds still (within GATE_TILT_STEADY_DEG) this
 * long is a new slope, not an acceleration. Not tied to the time constant: a short average
 * follows hills, a long settle keeps held accelerations (the peaks of a manoeuvre hold
 * within 0.8 deg for ~0.5 s at 0.5 Hz) out. 0.8 deg is ~15 sigma of the filtered accel
 * noise, and ~2 deg of heading at 66 deg inclination were the tilt about the north axis. */
#define GATE_TILT_SETTLE_S 2.0
#define GATE_TILT_STEADY_DEG 0.8
/* The local averages judge after this much trusted data; they start afresh after the local
 * gates have fired this long without a break; one sample adds at most this much time. */
#define GATE_LOCAL_WARMUP_S 3.0
#define GATE_LOCAL_RELEARN_S 10.0
#define GATE_LOCAL_MAX_STEP_S 0.1

void gate_config_defaults(struct gate_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->field_enabled = true;
	cfg->field_tolerance_pct = 15.0;
	cfg->dip_enabled = true;
	cfg->dip_tolerance_deg = 5.0;
	cfg->gravity_enabled = true;
	cfg->gravity_tolerance_mps2 = 0.6;
	cfg->rate_enabled = true;
	cfg->max_turn_rate_dps = 180.0;
	/* per-sample heading noise at datasheet noise is ~1 deg; 5 deg keeps clean data quiet */
	cfg->rate_allowance_deg = 5.0;
	/* gate_jump.h. bench_gates, 5 uT pulses across the field (1 s in 5) without odometry:
	 * 82.9 -> 86.5 % caught at 51 uT / 0.6 uT, 79.3 -> 87.5 % at 42 uT / 0.3 uT, 87.7 -> 91.2 %
	 * at 25 uT / 0.6 uT; 2 s and 4 s caught no more, and no clean cell of bench_availability
	 * lost more than 0.14 % (25 uT, 0.6 uT, spins). */
	cfg->jump_hold_s = 1.0;
	/* gate_step.h: long enough for bench_gates' 3-s pulses to step back inside it */
	cfg->step_hold_s = 4.0;
	/* A firing of a sample or two (a blip of noise, a spike) costs 0.1 s; a disturbance
	 * costs twice its own length, up to 0.5 s: after a magnet passed, the field settles
	 * (eddy currents, a motor spinning down) for about as long as it was there. */
	cfg->holdoff_s = 0.5;
	cfg->holdoff_floor_s = 0.1;
	cfg->holdoff_ratio = 2.0;
	/* 5 sigma: a Gaussian sample passes with probability 1 - 6e-7, so four gates at 400 Hz
	 * fire on noise about once an hour. Below 5 sigma the configured tolerances stand. */
	cfg->noise_sigmas = 5.0;
	/* The ceiling: in the noisiest clean cells bench_availability runs (25 uT, 0.6 uT of
	 * noise) the noise raises the rate allowance up to ~5 x (the local dip 3.5 x, the local
	 * field 3 x); at 6 x the ceiling never binds there, and a vibrating or failing sensor
	 * cannot talk the local tolerances up past 24 % and 12 deg, the rate allowance past 30 deg. */
	cfg->noise_max_factor = 6.0;
	/* Against the local averages, datasheet noise (0.3 uT, 0.35 deg of dip per sample) leaves
	 * 4 % and 2 deg at about 7 and 6 sigma; a 5 uT disturbance is 10 % at most, and across
	 * the field it turns the dip by ~0.6 deg only where it also turns the heading little
	 * (bench_gates: 61 % -> 99 % of its samples moved > 2 deg caught, none rejected clean).
	 * 20 s follows a robot driving through a building's slowly changing field. */
	cfg->local_enabled = true;
	cfg->local_field_tolerance_pct = 4.0;
	cfg->local_dip_tolerance_deg = 2.0;
	cfg->local_time_constant_s = 20.0;
	/* gate_shift.h */
	cfg->shift_sigmas = 4.0;
	/* Before the local averages judge: 4 deg of heading effect is 1.45 uT at 51 uT / 66 deg
	 * (2.8 % or 1.6 deg of dip; the local gates' 4 % and 2 deg weigh 5.5 and 4.8 deg there),
	 * 2.9 uT at 42 uT / -13 deg, 0.74 uT at 25 uT / -65 deg, where the noise raises it.
	 * bench_gates, 5 uT pulses from the first sample on at 42 uT / -13 deg: 5 deg caught
	 * 97.0 %, 4 deg 99.9 %, 3 deg 100 %; 3 deg also rejected 0.16-0.17 % of clean drives
	 * (51 uT at 0.6 uT, 25 uT at 0.3 uT: the first second, before the noise is known),
	 * 4 deg 0-0.06 %, 5 deg 0-0.02 %. */
	cfg->warmup_heading_tolerance_deg = 4.0;
	/* Off by default: a tumbling or hand-held sensor tilts fast on purpose. For a ground
	 * robot the gate judges what a fast tilt does to the heading, not the tilt itself: a
	 * tilt about the east axis (an acceleration along the meridian, pitching while heading
	 * north) moves no heading, one about the north axis moves it tan(inclination) times.
	 * 2 deg is the heading error the gates are there to catch. Against a limit of 0.8 deg
	 * on the tilt angle itself (bench_gates): clean drive rocking 1 deg rejected 42 -> 5 %,
	 * ramps 18 -> 12 %, board rolled 1 deg 6.5 -> 0.4 %, while E-W accelerations are still
	 * caught at 99.95 % (fore-aft 0.5 m/s^2: 99.8 -> 98.4 %). 1 s follows hills at up to
	 * 0.8 deg/s without firing (lag = rate x tau); longer averages caught more of the
	 * centripetal acceleration of turns but rejected 2-3x more on slopes. */
	cfg->tilt_enabled = false;
	cfg->tilt_heading_tolerance_deg = 2.0;
	cfg->tilt_time_constant_s = 1.0;
}

bool gate_field_fires(const struct gate_config *cfg, double field_ut, double expected_ut)
{
	if (!cfg->field_enabled || !(expected_ut > 0.0) || !isfinite(expected_ut))
		return false;
	if (!isfinite(field_ut))
		return true;
	return fabs(field_ut - expected_ut) > expected_ut * cfg->field_tolerance_pct / 100.0;
}

bool gate_dip_fires(const struct gate_config *cfg, double dip_deg, bool has_expected, double expected_deg)
{
	if (!cfg->dip_enabled || !has_expected || !isfinite(expected_deg))
		return false;
	if (!isfinite(dip_deg))
		return true;
	return fabs(dip_deg - expected_deg) > cfg->dip_tolerance_deg;
}

bool gate_local_field_fires(const struct gate_config *cfg, double field_ut, bool has_local, double local_ut)
{
	if (!cfg->field_enabled || !cfg->local_enabled || !has_local || !(local_ut > 0.0))
		return false;
	if (!isfinite(field_ut))
		return true;
	return fabs(field_ut - local_ut) > local_ut * cfg->local_field_tolerance_pct / 100.0;
}

bool gate_local_dip_fires(const struct gate_config *cfg, double dip_deg, bool has_local, double local_deg)
{
	if (!cfg->dip_enabled || !cfg->local_enabled || !has_local || !isfinite(local_deg))
		return false;
	if (!isfinite(dip_deg))
		return true;
	return fabs(dip_deg - local_deg) > cfg->local_dip_tolerance_deg;
}

bool gate_gravity_fires(const struct gate_config *cfg, double gravity_mps2)
{
	if (!cfg->gravity_enabled)
		return false;
	if (!isfinite(gravity_mps2))
		return true;
	return fabs(gravity_mps2 - STANDARD_GRAVITY_MPS2) > cfg->gravity_tolerance_mps2;
}

bool gate_rate_fires(const struct gate_config *cfg, double heading_deg, bool has_previous,
		     double previous_deg, double elapsed_s)
{
	double reachable_deg;

	if (!cfg->rate_enabled || !has_previous || !isfinite(previous_deg))
		return false;
	if (!isfinite(heading_deg))
		return true;
	/* Compared with the last trusted heading rather than the previous sample: sample to
	 * sample at 100 Hz the noise alone looks like 100 deg/s, and a disturbance that
	 * persists would pass after its first sample. Against the last trusted heading the
	 * gate releases by itself once the robot could really have turned that far. */
	reachable_deg = cfg->max_turn_rate_dps * (elapsed_s > 0.0 ? elapsed_s : 0.0) + cfg->rate_allowance_deg;
	return fabs(angle_diff_deg(heading_deg, previous_deg)) > reachable_deg;
}

bool gate_disruptor_fires(bool disruptor_active)
{
	return disruptor_active;
}

bool gate_saturation_fires(unsigned saturated_bits)
{
	return (saturated_bits & (SAMPLE_SAT_ACCEL_ANY | SAMPLE_SAT_MAG_ANY)) != 0;
}

bool gate_tilt_fires(const struct gate_config *cfg, double shift_deg)
{
	if (!cfg->tilt_enabled || isnan(shift_deg))
		return false;
	return !(shift_deg <= cfg->tilt_heading_tolerance_deg);
}

/* tolerance raised to k sigma, never lowered, and (factor > 0) never beyond factor times
 * itself; *capped is set when that ceiling bound */
static double at_least(double tolerance, double k_sigma, double factor, bool *capped)
{
	double ceiling = factor > 0.0 ? factor * tolerance : INFINITY;

	if (!isfinite(k_sigma))
		return tolerance;
	if (k_sigma > ceiling) {
		*capped = true;
		return ceiling > tolerance ? ceiling : tolerance;
	}
	return k_sigma > tolerance ? k_sigma : tolerance;
}

double gate_heading_sigma_deg(const struct gate_inputs *in)
{
	double dip_deg = in->has_local ? in->local_dip_deg : in->has_expected_dip ? in->expected_dip_deg : NAN;

	return in->has_noise ? gate_noise_heading_sigma_deg(in->dip_sigma_deg, dip_deg) : NAN;
}

bool gate_config_for_noise(const struct gate_config *cfg, const struct gate_inputs *in, struct gate_config *out)
{
	double k = cfg->noise_sigmas, f = cfg->noise_max_factor, field_ut;
	bool capped = false;

	*out = *cfg;
	if (!in->has_noise || !(k > 0.0))
		return false;
	field_ut = in->has_local && in->local_field_ut > 0.0 ? in->local_field_ut : in->expected_field_ut;
	if (field_ut > 0.0) {
		double pct = 100.0 * k * in->field_sigma_ut / field_ut;

		out->field_tolerance_pct = at_least(cfg->field_tolerance_pct, pct, f, &capped);
		out->local_field_tolerance_pct = at_least(cfg->local_field_tolerance_pct, pct, f, &capped);
	}
	out->dip_tolerance_deg = at_least(cfg->dip_tolerance_deg, k * in->dip_sigma_deg, f, &capped);
	out->local_dip_tolerance_deg = at_least(cfg->local_dip_tolerance_deg, k * in->dip_sigma_deg, f, &capped);
	out->rate_allowance_deg = at_least(cfg->rate_allowance_deg, k * M_SQRT2 * gate_heading_sigma_deg(in), f, &capped);
	if (!in->has_local && !in->noise_provisional && cfg->warmup_heading_tolerance_deg > 0.0 &&
	    in->expected_field_ut > 0.0 && in->has_expected_dip) {
		/* the deviation's noise: the larger of |m|'s and the dip's (as a field rotation) */
		double sigma_ut = fmax(in->field_sigma_ut, in->expected_field_ut * in->dip_sigma_deg * RAD_PER_DEG);
		double h_ut = in->expected_field_ut *
			      cos(fmin(fabs(in->expected_dip_deg), GATE_NOISE_MAX_INCLINATION_DEG) * RAD_PER_DEG);
		double effect_deg = atan(k * sigma_ut / h_ut) * DEG_PER_RAD;

		out->warmup_heading_tolerance_deg =
			at_least(cfg->warmup_heading_tolerance_deg, effect_deg, f, &capped);
	}
	return capped;
}

double gate_heading_effect_deg(double field_ut, double dip_deg, double ref_field_ut, double ref_dip_deg)
{
	double ref_dip = fmin(fabs(ref_dip_deg), GATE_NOISE_MAX_INCLINATION_DEG) * RAD_PER_DEG, h_ref, dx, dz;

	if (!isfinite(field_ut) || !isfinite(dip_deg) || !isfinite(ref_field_ut) || !isfinite(ref_dip_deg) ||
	    !(ref_field_ut > 0.0))
		return NAN;
	h_ref = ref_field_ut * cos(ref_dip);
	/* both vectors in the meridian's vertical plane: (horizontal, vertical) */
	dx = field_ut * cos(dip_deg * RAD_PER_DEG) - ref_field_ut * cos(ref_dip_deg * RAD_PER_DEG);
	dz = field_ut * sin(dip_deg * RAD_PER_DEG) - ref_field_ut * sin(ref_dip_deg * RAD_PER_DEG);
	return atan(hypot(dx, dz) / h_ref) * DEG_PER_RAD;
}

unsigned gate_warmup_evaluate(const struct gate_config *configured, const struct gate_config *effective,
			      const struct gate_inputs *in)
{
	double effect_deg, along_ut, across_ut;

	if (!(configured->warmup_heading_tolerance_deg > 0.0) || !configured->local_enabled || in->has_local ||
	    !(in->expected_field_ut > 0.0) || !in->has_expected_dip || !isfinite(in->expected_dip_deg))
		return 0;
	effect_deg = gate_heading_effect_deg(in->field_ut, in->dip_deg, in->expected_field_ut, in->expected_dip_deg);
	if (isnan(effect_deg) || effect_deg <= effective->warmup_heading_tolerance_deg)
		return 0;
	/* name the gate that sees the larger part: |m| (along the field) or the dip (across it) */
	along_ut = fabs(in->field_ut - in->expected_field_ut);
	across_ut = fabs(in->expected_field_ut * angle_diff_deg(in->dip_deg, in->expected_dip_deg) * RAD_PER_DEG);
	if (along_ut >= across_ut)
		return configured->field_enabled ? HEADING_REJECT_FIELD : 0;
	return configured->dip_enabled ? HEADING_REJECT_DIP : 0;
}

unsigned gate_evaluate_all(const struct gate_config *configured, const struct gate_inputs *in)
{
	struct gate_config eff;

	gate_config_for_noise(configured, in, &eff);
	return gate_evaluate_effective(&eff, in);
}

unsigned gate_evaluate_effective(const struct gate_config *cfg, const struct gate_inputs *in)
{
	unsigned fired = 0;

	if (gate_field_fires(cfg, in->field_ut, in->expected_field_ut) ||
	    gate_local_field_fires(cfg, in->field_ut, in->has_local, in->local_field_ut))
		fired |= HEADING_REJECT_FIELD;
	if (gate_dip_fires(cfg, in->dip_deg, in->has_expected_dip, in->expected_dip_deg) ||
	    gate_local_dip_fires(cfg, in->dip_deg, in->has_local, in->local_dip_deg))
		fired |= HEADING_REJECT_DIP;
	if (gate_gravity_fires(cfg, in->gravity_mps2))
		fired |= HEADING_REJECT_GRAVITY;
	if (gate_rate_fires(cfg, in->heading_deg, in->has_previous_heading, in->previous_heading_deg,
			    in->elapsed_s))
		fired |= HEADING_REJECT_RATE;
	if (gate_disruptor_fires(in->disruptor_active))
		fired |= HEADING_REJECT_DISRUPTOR;
	if (gate_saturation_fires(in->saturated_bits))
		fired |= HEADING_REJECT_SATURATED;
	if (gate_tilt_fires(cfg, in->tilt_heading_shift_deg))
		fired |= HEADING_REJECT_TILT;
	return fired;
}

void gate_holdoff_reset(struct gate_holdoff *h)
{
	memset(h, 0, sizeof(*h));
}

double gate_holdoff_required_s(const struct gate_config *cfg, double duration_s)
{
	double d = duration_s > 0.0 ? cfg->holdoff_ratio * duration_s : 0.0;

	if (d < cfg->holdoff_floor_s)
		d = cfg->holdoff_floor_s;
	return d < cfg->holdoff_s ? d : cfg->holdoff_s;
}

bool gate_holdoff_update(struct gate_holdoff *h, const struct gate_config *cfg, double t_s, unsigned fired)
{
	if (fired) {
		/* A firing soon after the last hold-off ran out (within holdoff_s) continues that
		 * firing: a disturbance that flickers across the tolerances is one disturbance. */
		if ((!h->pending && !(h->have_released && t_s >= h->released_s &&
				      t_s - h->released_s <= cfg->holdoff_s + GATE_TIME_EPS_S)) ||
		    t_s < h->fired_since_s)
			h->fired_since_s = t_s;
		h->pending = true;
		h->have_clean = false;
		return false;
	}
	if (!h->pending)
		return true;
	if (!h->have_clean || t_s < h->clean_since_s) {
		/* the firing lasted from its first sample to this first clean one: one sample's
		 * period for a blip, whatever the rate */
		h->have_clean = true;
		h->clean_since_s = t_s;
		h->required_s = gate_holdoff_required_s(cfg, t_s - h->fired_since_s);
	}
	if (t_s - h->clean_since_s + GATE_TIME_EPS_S >= h->required_s) {
		h->pending = false;
		h->have_clean = false;
		h->have_released = true;
		h->released_s = t_s;
		return true;
	}
	return false;
}

void gate_local_reset(struct gate_local *g)
{
	memset(g, 0, sizeof(*g));
}

bool gate_local_judging(const struct gate_local *g, double *field_ut, double *dip_deg)
{
	if (!g->have || g->weight_s + GATE_TIME_EPS_S < GATE_LOCAL_WARMUP_S)
		return false;
	*field_ut = g->field_ut;
	*dip_deg = g->dip_deg;
	return true;
}

void gate_local_update(struct gate_local *g, const struct gate_config *cfg, double t_s, double field_ut,
		       double dip_deg, bool trusted, bool local_fired)
{
	double dt, alpha;

	if (!cfg->local_enabled || !isfinite(field_ut) || !isfinite(dip_deg))
		return;
	if (local_fired) {
		if (!g->firing) {
			g->firing = true;
			g->firing_since_s = t_s;
		} else if (t_s - g->firing_since_s + GATE_TIME_EPS_S >= GATE_LOCAL_RELEARN_S) {
			gate_local_reset(g);
		}
		return;
	}
	g->firing = false;
	if (!trusted)
		return;  /* suspect: it teaches nothing */
	if (!g->have) {
		g->have = true;
		g->field_ut = field_ut;
		g->dip_deg = dip_deg;
		g->weight_s = 0.0;
		g->last_t_s = t_s;
		return;
	}
	/* Time since the last trusted sample, but a gap counts as one sample period: the
	 * average is of the place, and a long gap must not let one sample replace it. */
	dt = t_s - g->last_t_s;
	g->last_t_s = t_s;
	if (!(dt > 0.0) || dt > GATE_LOCAL_MAX_STEP_S)
		dt = GATE_LOCAL_MAX_STEP_S;
	g->weight_s += dt;
	if (g->weight_s > cfg->local_time_constant_s)
		g->weight_s = cfg->local_time_constant_s;
	alpha = g->weight_s > 0.0 ? dt / g->weight_s : 1.0;
	if (alpha > 1.0)
		alpha = 1.0;
	g->field_ut += alpha * (field_ut - g->field_ut);
	g->dip_deg += alpha * (dip_deg - g->dip_deg);
}

void gate_tilt_reset(struct gate_tilt *g)
{
	memset(g, 0, sizeof(*g));
}

int gate_tilt_frame_up(const double accel_mps2[3], const double mag_ut[3], double up[3])
{
	double norm = vec3_norm(accel_mps2), h = hypot(mag_ut[0], mag_ut[1]), c, s;

	if (!(norm > 0.0) || !isfinite(norm) || !(h > 0.0) || !isfinite(h))
		return -1;
	/* rotate by -azimuth(m_xy): the field's body-xy component then lies on +x */
	c = mag_ut[0] / h;
	s = mag_ut[1] / h;
	up[0] = (c * accel_mps2[0] + s * accel_mps2[1]) / norm;
	up[1] = (-s * accel_mps2[0] + c * accel_mps2[1]) / norm;
	up[2] = accel_mps2[2] / norm;
	return 0;
}

/* Angle between two unit vectors, radians; atan2 keeps small angles exact. */
static double unit_angle_rad(const double a[3], const double b[3])
{
	double c[3];

	vec3_cross(a, b, c);
	return atan2(vec3_norm(c), vec3_dot(a, b));
}

static bool tilt_gap(const struct gate_tilt *g, double t_s)
{
	return !(t_s - g->last_t_s <= GATE_TILT_MAX_GAP_S) || t_s < g->last_t_s;
}

double gate_tilt_deviation_deg(const struct gate_tilt *g, double t_s, const double up[3])
{
	if (!g->have_average || tilt_gap(g, t_s))
		return NAN;
	return unit_angle_rad(up, g->average) * DEG_PER_RAD;
}

double gate_tilt_heading_shift_deg(const struct gate_tilt *g, double t_s, const double mag_ut[3],
				   double heading_deg)
{
	double h = hypot(mag_ut[0], mag_ut[1]), c, s, avg_body[3];
	struct tilt_solution avg;

	if (!g->have_average || tilt_gap(g, t_s) || !(h > 0.0) || !isfinite(heading_deg))
		return NAN;
	c = mag_ut[0] / h;
	s = mag_ut[1] / h;
	/* the average back from the field-referenced frame (gate_tilt_frame_up) to the body's */
	avg_body[0] = c * g->average[0] - s * g->average[1];
	avg_body[1] = s * g->average[0] + c * g->average[1];
	avg_body[2] = g->average[2];
	if (tilt_compensate(mag_ut, avg_body, &avg) != 0)
		return NAN;
	return fabs(angle_diff_deg(heading_deg, avg.heading_deg));
}

static void tilt_seed(struct gate_tilt *g, double t_s, const double up[3])
{
	gate_tilt_reset(g);
	g->have_average = true;
	memcpy(g->average, up, sizeof(g->average));
	g->last_t_s = t_s;
}

void gate_tilt_update(struct gate_tilt *g, const struct gate_config *cfg, double t_s, bool has_up,
		      const double up[3], bool rejected, bool tilt_fired)
{
	double dt, tau, alpha, n;

	if (!has_up)
		return;
	if (!g->have_average || tilt_gap(g, t_s)) {
		/* Start-up (or restart): trust the first vertical. Were the robot accelerating
		 * right then, the gate fires once it stops, and the settle rule below lets the
		 * true vertical in after half a time constant. */
		tilt_seed(g, t_s, up);
		return;
	}
	dt = t_s - g->last_t_s;
	g->last_t_s = t_s;
	tau = cfg->tilt_time_constant_s > 0.0 ? cfg->tilt_time_constant_s : 0.0;

	if (tilt_fired) {
		if (!g->have_steady || unit_angle_rad(up, g->steady_up) * DEG_PER_RAD > GATE_TILT_STEADY_DEG) {
			g->have_steady = true;
			memcpy(g->steady_up, up, sizeof(g->steady_up));
			g->steady_since_s = t_s;
		} else if (t_s - g->steady_since_s + GATE_TIME_EPS_S >= GATE_TILT_SETTLE_S) {
			/* held still: a slope. Jump to it rather than creep (creeping would leave the
			 * gate firing for another time constant). */
			memcpy(g->average, up, sizeof(g->average));
			g->weight_s = tau;
			g->have_steady = false;
		}
		return;
	}
	g->have_steady = false;
	if (rejected)
		return;  /* another gate: the sample is suspect, it teaches nothing */

	/* Exponential average with time constant tau; during warm-up (less than tau of data)
	 * a cumulative mean, so that the first seconds are not dominated by the first sample. */
	if (g->weight_s <= 0.0)
		g->weight_s = dt;  /* the seed sample counts as one */
	g->weight_s += dt;
	if (g->weight_s > tau)
		g->weight_s = tau;
	alpha = g->weight_s > 0.0 ? dt / g->weight_s : 1.0;
	if (alpha > 1.0)
		alpha = 1.0;
	for (int i = 0; i < 3; i++)
		g->average[i] += alpha * (up[i] - g->average[i]);
	n = vec3_norm(g->average);
	if (n > 0.0)
		for (int i = 0; i < 3; i++)
			g->average[i] /= n;
	else
		memcpy(g->average, up, sizeof(g->average));
}
