/* gate_step: a step of the field in the body frame, and the episode it opens (part of the
 * field and dip gates, named by them).
 *
 * A motor or a magnet on the robot adds a field d fixed in the body frame. Across the
 * horizontal field it moves the heading by up to atan(|d| / H) and leaves |m| and the dip
 * unchanged (gates.h, gate_heading_effect_deg): to the per-sample gates it is a turn, and a
 * 5 uT one at 42 uT / -13 deg (7 deg) is inside the rate gate's allowance at twice datasheet
 * noise. Its onset is still a step of the body-frame vector, 5 uT in 3-D against 0.6 uT of
 * noise per axis, where the robot's rotation moves the vector smoothly (at 31 deg/s and
 * 100 Hz by 0.2 uT a reading, and predictably). So:
 *
 *   predictor  a double exponential average (level and trend per axis, GATE_STEP_TREND_S)
 *              of the clean body field c = m - d, d = 0 until a step: its prediction follows
 *              the rotation; the residual r = c - prediction is the noise, or a step;
 *   scatter    the residual's variance per axis, learnt from the readings that open nothing;
 *   onset      |r|^2 > GATE_STEP_ONSET_SIGMAS^2 variances: the reading is held, and the
 *              next ones are collected for GATE_STEP_CONFIRM_S (at least 2 readings; the
 *              predictor only extrapolates meanwhile; a reading the clean prediction explains
 *              is not held);
 *   confirm    d' = d + the mean residual of those readings (not the onset's: a spike is
 *              one reading). Not significant (under
 *              GATE_STEP_CONFIRM_SIGMAS of the mean's noise): d = 0, the field is clean (a false
 *              onset, or the disturbance went). Significant, but its horizontal part could
 *              move the heading by no more than GATE_STEP_EFFECT_DEG at any heading: taken in
 *              as the field, d = 0 (the other gates judge it). Else the episode holds with
 *              d = d', and the predictor follows c = m - d: the robot's rotation under the
 *              disturbance;
 *   release    a new step is confirmed the same way, so a step of about -d (the disturbance
 *              switched off, wherever the robot turned meanwhile) ends the episode; so does
 *              the fit: when m fits the reference |B| and dip clearly better than m - d for
 *              a while (a CUSUM), "the step" took a disturbance away (one on from the start,
 *              before the predictor knew the clean field); and step_hold_s after its onset
 *              the field is taken as it is (one that has come to stay is the hard-iron
 *              tracker's, hard_iron_tracker.h).
 *
 * The hold-off in proportion to the firing follows (gates.h). Only fresh readings count; a
 * repeat gets the last verdict. A gap over GATE_STEP_MAX_GAP_S starts afresh. Quiet for the
 * first GATE_STEP_WARMUP_S of readings (the scatter is not known), and with step_hold_s 0
 * or the field gate off. Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_GATE_STEP_H
#define HEADINGD_GATE_STEP_H

#include <stdbool.h>

#include "headingd/engine/gates.h"

enum gate_step_state {
	GATE_STEP_IDLE,     /* no step: d = 0 */
	GATE_STEP_EPISODE,  /* a step d holds */
};

struct gate_step {
	bool have;                 /* the predictor has a level */
	double level_ut[3];        /* the clean field now (at last_t_s) */
	double trend_ut_per_s[3];  /* and its rate of change */
	double last_t_s;
	double variance_ut2;       /* the residual's variance per axis */
	double learnt_s;           /* readings seen since the start, seconds */
	enum gate_step_state state;
	double step_ut[3];         /* d, body frame */
	double since_s;            /* the episode's onset */
	double fit_sum_ut;         /* the fit test's sum (gate_step.c) */
	double step_sigma_ut;      /* d's own error per axis, 1 sigma */
	bool confirming;           /* collecting readings after an onset */
	double confirm_since_s;
	unsigned confirm_n;
	double confirm_sum_ut[3];  /* sum of their residuals */
	unsigned bit;              /* the episode's: HEADING_REJECT_FIELD or _DIP (step_bit) */
	bool known_active;         /* a known disruptor was active at the last reading */
	unsigned last_fired;       /* the verdict of the last fresh reading */
};

void gate_step_reset(struct gate_step *g);

/* One sample at t_s: mag_ut the body field the tilt uses, accel_mps2 the vertical it uses,
 * the reference field and dip (the local averages', else the site's; non-finite or <= 0:
 * none, and the fit release is off); known_active = a known disruptor (flagged, or a
 * [disruptors] line) is active: whenever that changes, the gate starts afresh (its own gate
 * holds, or its learnt field is taken out); fresh = a new magnetometer reading. Returns
 * HEADING_REJECT_FIELD or _DIP (the one that sees more of the step) while an onset is being
 * confirmed (but not for a reading the clean prediction explains) or an episode holds, else 0. */
unsigned gate_step_update(struct gate_step *g, const struct gate_config *cfg, double t_s, const double mag_ut[3],
			  const double accel_mps2[3], double ref_field_ut, double ref_dip_deg, bool known_active,
			  bool fresh);

/* The heading d could move at most, at any heading, for the clean field c and vertical up:
 * asin(|d_h| / |c_h|), the horizontal parts (90 deg when |d_h| >= |c_h|), degrees. */
double gate_step_effect_max_deg(const double step_ut[3], const double clean_ut[3], const double accel_mps2[3]);

#endif
