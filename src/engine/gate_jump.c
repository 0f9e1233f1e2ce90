/* gate_jump: the hold after an implausible jump of the heading (gate_jump.h). */
#include "headingd/engine/gate_jump.h"

#include <math.h>
#include <string.h>

#include "headingd/engine/heading.h"
#include "headingd/base/vec3.h"

void gate_jump_reset(struct gate_jump *g)
{
	memset(g, 0, sizeof(*g));
}

/* whether this sample ends the hold (gate_jump.h: back, reverse, timeout) */
static bool jump_released(const struct gate_jump *g, const struct gate_config *cfg, const struct gate_inputs *in,
			  bool fresh, double t_s, double allowance_deg)
{
	double step_deg;

	if (!(t_s - g->since_s < cfg->jump_hold_s) || t_s < g->since_s)
		return true;
	if (!isfinite(in->heading_deg))
		return false;
	if (!fresh || !g->have_last)
		return false;
	step_deg = angle_diff_deg(in->heading_deg, g->last_heading_deg);
	return fabs(step_deg) > allowance_deg && fabs(step_deg + g->jump_deg) <= allowance_deg;
}

unsigned gate_jump_update(struct gate_jump *g, const struct gate_config *cfg, const struct gate_inputs *in,
			  bool rate_fired, bool fresh, double t_s)
{
	bool hold = false;

	if (!(cfg->jump_hold_s > 0.0) || !cfg->rate_enabled) {
		gate_jump_reset(g);
		return 0;
	}
	if (g->holding) {
		hold = !jump_released(g, cfg, in, fresh, t_s, cfg->rate_allowance_deg);
		g->holding = hold;
	} else if (rate_fired && in->has_noise && in->has_previous_heading && isfinite(in->heading_deg) &&
		   isfinite(in->previous_heading_deg)) {
		g->holding = hold = true;
		g->since_s = t_s;
		g->jump_deg = angle_diff_deg(in->heading_deg, in->previous_heading_deg);
	}
	if (fresh) {
		g->have_last = isfinite(in->heading_deg);
		g->last_heading_deg = in->heading_deg;
	}
	return hold ? HEADING_REJECT_RATE : 0;
}
