/* gate_odometry: the heading against the robot's own yaw rate (its odometry, motion.h).
 *
 * A field change across the horizontal field is invisible to |m| and the dip (gates.h,
 * gate_heading_effect_deg): to a magnetometer and an accelerometer it is a turn of the robot,
 * and after its onset the rate gate lets it through as soon as max_turn_rate_dps could explain
 * it (5 deg: ~30 ms). The wheels know how far the robot really turned. So while the odometry
 * reports a yaw rate, a reference heading is carried forward by it (heading is clockwise, the
 * yaw rate counterclockwise: d heading = -yaw rate dt) and pulled towards each trusted
 * (published) heading with a short time constant; a sample whose heading leaves that reference
 * by more than the allowance is gated (HEADING_REJECT_YAW):
 *
 *   allowance = max(k sigma_h sqrt(1 + v), 1.5 deg) + budget
 *
 *   k sigma_h  the sample's heading noise (gate_heading_sigma_deg) at k = noise_sigmas; v:
 *              the reference's own noise variance as a share of sigma_h^2 (the average of the
 *              trusted headings in it). Until the noise is known (gate_noise.h: its first
 *              second) the gate does not judge: a fixed allowance small enough to matter (the
 *              rate gate's 5 deg) fired on the noise of a 25 uT site. At least 1.5 deg: the
 *              heading's error is not all white noise (the lag of the accelerometer's
 *              low-pass and of the motion correction's dv/dt on a manoeuvre).
 *   budget     what the odometry's error can have added to the reference: it grows by
 *              (yaw_rate_error_dps + yaw_scale_error_pct % x |yaw rate|) dt with every sample and
 *              shrinks with every trusted one by the share the reference takes from it. So it
 *              is about error x the time constant while the headings are trusted, and grows
 *              with the time since the last trusted one (the rate gate's elapsed time, with the
 *              odometry's error in place of max_turn_rate_dps).
 *
 * A disturbance that has come to stay: after hold_s without a trusted heading the gate stops
 * judging (the odometry's error has grown, and a permanent change must end in a published
 * heading, not a hold forever), and the next heading the other gates trust re-anchors the
 * reference. What then stays is for the field and dip gates (a change along the field) or the
 * hard-iron tracker (hard_iron_tracker.h).
 *
 * Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_GATE_ODOMETRY_H
#define HEADINGD_GATE_ODOMETRY_H

#include <stdbool.h>

#include "headingd/engine/gates.h"

struct gate_odometry_config {
	bool enabled;
	double yaw_rate_error_dps;  /* the odometry's yaw rate may be off by this much (bias) ... */
	double yaw_scale_error_pct; /* ... plus this share of itself (wheel slip, track width) */
	double hold_s;              /* re-anchor after this long without a trusted heading */
};

/* on; 1 deg/s + 5 %, 4 s (gate_odometry.c says why) */
void gate_odometry_config_defaults(struct gate_odometry_config *cfg);

struct gate_odometry {
	bool have;                 /* a reference exists (odometry fresh since a trusted heading) */
	double reference_deg;      /* the heading now, as the odometry carries the trusted ones on */
	double reference_var;      /* its noise variance, as a share of one sample's */
	double budget_deg;         /* what the odometry's error may have added to it */
	double weight_s;           /* trusted data in the reference (cumulative mean at first) */
	double last_t_s;           /* of the last propagation */
	double trusted_t_s;        /* of the last trusted heading */
};

void gate_odometry_reset(struct gate_odometry *g);

/* Carry the reference to t_s with the yaw rate (counterclockwise, deg/s) that held since the
 * last call. yaw_rate_ccw_dps NaN (no fresh odometry, or no yaw rate in it) forgets the
 * reference: the next trusted heading with fresh odometry starts it afresh. */
void gate_odometry_propagate(struct gate_odometry *g, const struct gate_odometry_config *cfg, double t_s,
			     double yaw_rate_ccw_dps);

/* The allowance at t_s for a sample whose heading noise is heading_sigma_deg, at k sigmas. NaN
 * when the gate does not judge: off, no reference, the last trusted heading older than hold_s,
 * or the noise unknown (heading_sigma_deg NaN, k <= 0). */
double gate_odometry_allowance_deg(const struct gate_odometry *g, const struct gate_odometry_config *cfg,
				   double t_s, double heading_sigma_deg, double k);

/* Whether in->heading_deg leaves the reference by more than that allowance (k: the gates'
 * noise_sigmas; the heading noise from in, gate_heading_sigma_deg). A non-finite heading fires
 * when the gate judges. */
bool gate_odometry_fires(const struct gate_odometry *g, const struct gate_odometry_config *cfg,
			 const struct gate_config *gates, const struct gate_inputs *in, double t_s);

/* Feed the sample after the gates: trusted = its heading is published. A trusted heading pulls
 * the reference towards itself; without a reference (odometry fresh again), or hold_s after the
 * last trusted one, it starts the reference afresh (the re-anchoring). */
void gate_odometry_update(struct gate_odometry *g, const struct gate_odometry_config *cfg, double t_s,
			  double heading_deg, bool trusted);

#endif
