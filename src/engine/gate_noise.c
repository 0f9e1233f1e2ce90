/* gate_noise: online |m| and dip noise for the gates (gate_noise.h). */
#include "headingd/engine/gate_noise.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

/* one sample adds at most this much time (as gate_local's averages) */
#define GATE_NOISE_MAX_STEP_S 0.1
#define GATE_NOISE_TIME_EPS_S 1e-9
#define GATE_NOISE_CLAMP_SIGMAS 4.0

static bool gate_noise_ready(const struct gate_noise *n)
{
	return n->have && (n->weight_s + GATE_NOISE_TIME_EPS_S >= GATE_NOISE_WARMUP_S || n->pairs >= GATE_NOISE_WARMUP_PAIRS);
}

void gate_noise_reset(struct gate_noise *n)
{
	memset(n, 0, sizeof(*n));
}

void gate_noise_update(struct gate_noise *n, double time_constant_s, double t_s, double field_ut, double dip_deg,
		       bool usable)
{
	double dt = t_s - n->last_t_s, df, dd, alpha;
	bool pair = n->have_previous && dt > 0.0 && dt <= GATE_NOISE_MAX_STEP_S;

	usable = usable && isfinite(field_ut) && isfinite(dip_deg);
	if (pair && usable) {
		/* half the squared step: the variance of one reading */
		df = (field_ut - n->previous_field_ut) / M_SQRT2;
		dd = angle_diff_deg(dip_deg, n->previous_dip_deg) / M_SQRT2;
		n->pairs++;
		if (!n->have) {
			n->have = true;
			n->var_field_ut2 = df * df;
			n->var_dip_deg2 = dd * dd;
			n->weight_s = dt;
		} else {
			if (gate_noise_ready(n)) {
				/* once it judges, one pair moves it by at most a 4-sigma step: a jump
				 * just inside the tolerances must not talk the tolerances up */
				double f_max = GATE_NOISE_CLAMP_SIGMAS * sqrt(n->var_field_ut2);
				double d_max = GATE_NOISE_CLAMP_SIGMAS * sqrt(n->var_dip_deg2);

				df = fmax(-f_max, fmin(f_max, df));
				dd = fmax(-d_max, fmin(d_max, dd));
			}
			n->weight_s += dt;
			if (time_constant_s > 0.0 && n->weight_s > time_constant_s)
				n->weight_s = time_constant_s;
			alpha = dt / n->weight_s;
			n->var_field_ut2 += alpha * (df * df - n->var_field_ut2);
			n->var_dip_deg2 += alpha * (dd * dd - n->var_dip_deg2);
		}
	}
	n->have_previous = usable;
	n->previous_field_ut = field_ut;
	n->previous_dip_deg = dip_deg;
	n->last_t_s = t_s;
}

bool gate_noise_sigma(const struct gate_noise *n, double *field_sigma_ut, double *dip_sigma_deg)
{
	if (!gate_noise_ready(n))
		return false;
	*field_sigma_ut = sqrt(n->var_field_ut2);
	*dip_sigma_deg = sqrt(n->var_dip_deg2);
	return true;
}

bool gate_noise_provisional(const struct gate_noise *n)
{
	return gate_noise_ready(n) && n->weight_s + GATE_NOISE_TIME_EPS_S < GATE_NOISE_WARMUP_S;
}

double gate_noise_heading_sigma_deg(double dip_sigma_deg, double inclination_deg)
{
	double inc = fmin(fabs(inclination_deg), GATE_NOISE_MAX_INCLINATION_DEG);

	if (!isfinite(dip_sigma_deg) || !isfinite(inclination_deg))
		return NAN;
	return dip_sigma_deg / cos(inc * RAD_PER_DEG);
}
