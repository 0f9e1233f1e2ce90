/* gates: per-sample trust checks and the hold-off after them (gates.h). */
#include "headingd/gates.h"

#include <math.h>
#include <string.h>

#include "headingd/heading_engine.h"
#include "headingd/vec3.h"

/* Slack on time comparisons, so that "0.5 s of samples at 100 Hz" is not lost to rounding
 * of 0.01 steps. */
#define GATE_TIME_EPS_S 1e-9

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
	cfg->holdoff_s = 0.5;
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

unsigned gate_evaluate_all(const struct gate_config *cfg, const struct gate_inputs *in)
{
	unsigned fired = 0;

	if (gate_field_fires(cfg, in->field_ut, in->expected_field_ut))
		fired |= HEADING_REJECT_FIELD;
	if (gate_dip_fires(cfg, in->dip_deg, in->has_expected_dip, in->expected_dip_deg))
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
	return fired;
}

void gate_holdoff_reset(struct gate_holdoff *h)
{
	memset(h, 0, sizeof(*h));
}

bool gate_holdoff_update(struct gate_holdoff *h, double holdoff_s, double t_s, unsigned fired)
{
	if (fired) {
		h->pending = true;
		h->have_clean = false;
		return false;
	}
	if (!h->pending)
		return true;
	if (!h->have_clean || t_s < h->clean_since_s) {
		h->have_clean = true;
		h->clean_since_s = t_s;
	}
	if (t_s - h->clean_since_s + GATE_TIME_EPS_S >= holdoff_s) {
		h->pending = false;
		h->have_clean = false;
		return true;
	}
	return false;
}
