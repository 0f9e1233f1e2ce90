/* motion: the robot's linear acceleration from its odometry (include/headingd/motion.h). */
#include "headingd/motion.h"

#include <math.h>
#include <string.h>

#include "headingd/vec3.h"

void motion_state_reset(struct motion_state *m)
{
	memset(m, 0, sizeof(*m));
}

int motion_state_update(struct motion_state *m, const struct motion_input *in)
{
	double dt;

	if (!isfinite(in->t_s) || !isfinite(in->speed_mps) || isinf(in->yaw_rate_dps) ||
	    (m->have && in->t_s < m->last.t_s)) {
		m->refused++;
		return -1;
	}
	m->reports++;
	if (!m->have) {
		m->have = true;
		m->last = *in;
		m->have_accel = false;
		return 0;
	}
	dt = in->t_s - m->last.t_s;
	if (dt < MOTION_DIFF_MIN_GAP_S) {
		/* too close to difference: keep the older speed as the reference, take the
		 * newer yaw rate (it needs no differencing) */
		m->last.yaw_rate_dps = in->yaw_rate_dps;
		return 0;
	}
	if (dt <= MOTION_DIFF_MAX_GAP_S) {
		m->forward_accel_mps2 = (in->speed_mps - m->last.speed_mps) / dt;
		m->have_accel = true;
	} else {
		m->have_accel = false;
	}
	m->last = *in;
	return 0;
}

int motion_state_body_accel(const struct motion_state *m, double t_s, double max_age_s, double accel_mps2[3])
{
	double age = t_s - m->last.t_s;

	accel_mps2[0] = accel_mps2[1] = accel_mps2[2] = 0.0;
	if (!m->have || !(age >= -MOTION_DIFF_MIN_GAP_S) || !(age <= max_age_s))
		return -1;
	if (m->have_accel)
		accel_mps2[0] = m->forward_accel_mps2;
	if (isfinite(m->last.yaw_rate_dps))
		accel_mps2[1] = m->last.speed_mps * m->last.yaw_rate_dps * RAD_PER_DEG;
	return 0;
}
