/* heading_filter: accelerometer low-pass and circular output smoother (heading_filter.h). */
#include "headingd/engine/heading_filter.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

double heading_filter_lowpass_alpha(double corner_hz, double dt_s)
{
	if (!(corner_hz > 0.0))
		return 1.0;
	if (!(dt_s > 0.0))
		return 0.0;
	/* exact discretisation of a first-order lag: stays right when the sample rate wanders */
	return 1.0 - exp(-2.0 * M_PI * corner_hz * dt_s);
}

void heading_filter_lowpass_reset(struct heading_filter_lowpass *f)
{
	memset(f, 0, sizeof(*f));
}

void heading_filter_lowpass_step(struct heading_filter_lowpass *f, double corner_hz, double max_gap_s,
				 double t_s, const double in[3], double out[3])
{
	double dt = t_s - f->t_s;

	if (!f->primed || dt < 0.0 || (max_gap_s > 0.0 && dt > max_gap_s)) {
		/* a stale state would drag old tilt into new headings: restart at the sample */
		memcpy(f->value, in, sizeof(f->value));
		f->primed = true;
	} else {
		double alpha = heading_filter_lowpass_alpha(corner_hz, dt);

		for (int i = 0; i < 3; i++)
			f->value[i] += alpha * (in[i] - f->value[i]);
	}
	f->t_s = t_s;
	memmove(out, f->value, sizeof(f->value));
}

void heading_filter_smoother_reset(struct heading_filter_smoother *s)
{
	memset(s, 0, sizeof(*s));
}

double heading_filter_smoother_step(struct heading_filter_smoother *s, double tau_s, double t_s,
				    double heading_deg)
{
	double h = heading_deg * RAD_PER_DEG;
	double dt = t_s - s->t_s;

	if (!s->primed || !(tau_s > 0.0) || dt < 0.0) {
		s->sin_avg = sin(h);
		s->cos_avg = cos(h);
		s->primed = true;
	} else {
		double alpha = dt > 0.0 ? 1.0 - exp(-dt / tau_s) : 0.0;

		/* average on the unit circle: 359 and 1 meet at 0, not at 180 */
		s->sin_avg += alpha * (sin(h) - s->sin_avg);
		s->cos_avg += alpha * (cos(h) - s->cos_avg);
	}
	s->t_s = t_s;
	if (s->sin_avg == 0.0 && s->cos_avg == 0.0)
		return angle_wrap_360_deg(heading_deg);   /* exactly opposite inputs cancelled */
	return angle_wrap_360_deg(atan2(s->sin_avg, s->cos_avg) * DEG_PER_RAD);
}
