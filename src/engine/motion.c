/* motion: the robot's linear acceleration from its odometry (include/headingd/engine/motion.h). */
#include "headingd/engine/motion.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

void motion_state_reset(struct motion_state *m)
{
	memset(m, 0, sizeof(*m));
}

static void history_clear(struct motion_state *m)
{
	m->history_count = 0;
	m->have_accel = false;
}

static void history_drop_oldest(struct motion_state *m)
{
	memmove(m->history_t_s, m->history_t_s + 1, (m->history_count - 1) * sizeof(m->history_t_s[0]));
	memmove(m->history_speed_mps, m->history_speed_mps + 1,
		(m->history_count - 1) * sizeof(m->history_speed_mps[0]));
	m->history_count--;
}

/* Least-squares slope of speed over time across the history; false when the times span less
 * than the minimum (nothing to divide by). */
static bool history_slope(const struct motion_state *m, double *slope)
{
	unsigned n = m->history_count;
	double t0, mean_t = 0.0, mean_v = 0.0, stt = 0.0, stv = 0.0;

	if (n < 2 || m->history_t_s[n - 1] - m->history_t_s[0] < MOTION_DIFF_MIN_GAP_S)
		return false;
	t0 = m->history_t_s[0]; /* centred for precision: sender clocks count from 1970 */
	for (unsigned i = 0; i < n; i++) {
		mean_t += m->history_t_s[i] - t0;
		mean_v += m->history_speed_mps[i];
	}
	mean_t /= n;
	mean_v /= n;
	for (unsigned i = 0; i < n; i++) {
		double dt = m->history_t_s[i] - t0 - mean_t;

		stt += dt * dt;
		stv += dt * (m->history_speed_mps[i] - mean_v);
	}
	if (!(stt > 0.0))
		return false;
	*slope = stv / stt;
	return true;
}

int motion_state_update(struct motion_state *m, const struct motion_input *in, double window_s)
{
	bool sender = isfinite(in->sent_s);
	double t = sender ? in->sent_s : in->t_s, keep = fmax(window_s, MOTION_DIFF_MIN_GAP_S);
	double slope;

	if (!isfinite(in->t_s) || !isfinite(in->speed_mps) || isinf(in->yaw_rate_dps) ||
	    (m->have && in->t_s < m->last_arrival_s)) {
		m->refused++;
		return -1;
	}
	m->reports++;
	m->last_arrival_s = in->t_s;
	m->have = true;
	m->last = *in;
	/* a new clock, time going back on it, or a gap: the window starts again */
	if (m->history_count > 0 &&
	    (sender != m->history_sender_clock || t < m->history_t_s[m->history_count - 1] ||
	     t - m->history_t_s[m->history_count - 1] > MOTION_DIFF_MAX_GAP_S))
		history_clear(m);
	if (m->history_count > 0 && t - m->history_t_s[m->history_count - 1] < 1e-6)
		return 0; /* the same measurement again (a re-send): its speed is already in */
	if (m->history_count == MOTION_HISTORY)
		history_drop_oldest(m);
	m->history_sender_clock = sender;
	m->history_t_s[m->history_count] = t;
	m->history_speed_mps[m->history_count] = in->speed_mps;
	m->history_count++;
	/* older than the window goes, as long as what stays still spans the minimum */
	while (m->history_count > 2 && t - m->history_t_s[1] >= keep)
		history_drop_oldest(m);
	if (history_slope(m, &slope)) {
		m->forward_accel_mps2 = slope;
		m->have_accel = true;
	}
	return 0;
}

static bool fresh(const struct motion_state *m, double t_s, double max_age_s)
{
	double age = t_s - m->last_arrival_s;

	return m->have && age >= -MOTION_DIFF_MIN_GAP_S && age <= max_age_s;
}

double motion_state_yaw_rate_dps(const struct motion_state *m, double t_s, double max_age_s)
{
	return fresh(m, t_s, max_age_s) ? m->last.yaw_rate_dps : NAN;
}

int motion_state_body_accel(const struct motion_state *m, double t_s, double max_age_s, double accel_mps2[3])
{
	accel_mps2[0] = accel_mps2[1] = accel_mps2[2] = 0.0;
	if (!fresh(m, t_s, max_age_s))
		return -1;
	if (m->have_accel)
		accel_mps2[0] = m->forward_accel_mps2;
	if (isfinite(m->last.yaw_rate_dps))
		accel_mps2[1] = m->last.speed_mps * m->last.yaw_rate_dps * RAD_PER_DEG;
	return 0;
}
