/* heading_filter: the two filters of the pipeline.
 *
 * A first-order low-pass on the accelerometer, time-step aware (alpha = 1 - exp(-2 pi fc
 * dt)), because accelerometer noise and vibration leak into heading as tilt error times
 * tan(inclination): about 2.2x at mid latitudes.
 * An output smoother on the unit circle (averages sin and cos, so 359 and 1 give 0, not
 * 180), time-step aware with time constant tau: alpha = 1 - exp(-dt / tau).
 * Plain state structs owned by the caller; no globals. */
#ifndef HEADINGD_HEADING_FILTER_H
#define HEADINGD_HEADING_FILTER_H

#include <stdbool.h>

/* Weight of the new sample for a corner fc_hz after dt_s: 1 - exp(-2 pi fc dt).
 * Returns 1 (pass through) when the filter is off (corner <= 0) and 0 for dt <= 0. */
double heading_filter_lowpass_alpha(double corner_hz, double dt_s);

struct heading_filter_lowpass {
	bool primed;
	double t_s;
	double value[3];
};

void heading_filter_lowpass_reset(struct heading_filter_lowpass *f);

/* Feed one vector at t_s; out = filtered value. The first sample (or one after a gap over
 * max_gap_s, or with time going backwards) restarts the filter at that sample. */
void heading_filter_lowpass_step(struct heading_filter_lowpass *f, double corner_hz, double max_gap_s,
				 double t_s, const double in[3], double out[3]);

struct heading_filter_smoother {
	bool primed;
	double t_s;
	double sin_avg, cos_avg;
};

void heading_filter_smoother_reset(struct heading_filter_smoother *s);

/* Feed one heading (degrees) at t_s; returns the smoothed heading in [0, 360).
 * tau_s <= 0 passes the heading through (still tracking it). */
double heading_filter_smoother_step(struct heading_filter_smoother *s, double tau_s, double t_s,
				    double heading_deg);

#endif
