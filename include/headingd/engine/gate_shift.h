/* gate_shift: a sustained shift of |m| or of the dip from their recent values, too small for
 * one sample to show (part of the field and dip gates, named by them).
 *
 * At twice datasheet noise a 5 uT motor moves |m| and the dip by 3-4 sigma of one sample, under
 * the per-sample tolerances (5 sigma, gates.h), while it turns the heading by 5-25 deg for as
 * long as it runs. A shift that lasts adds up where the noise averages out, so each residual
 * against the recent field (|m| and the dip averaged over the last second of clean readings;
 * gate_shift.c says why not the 20-s local averages) feeds two one-sided CUSUMs:
 *
 *   S+ = max(0, S+ + r - drift),  S- = max(0, S- - r - drift),  fires while S > shift_sigmas sigma
 *
 *   drift     max(GATE_SHIFT_DRIFT_SIGMAS sigma, GATE_SHIFT_DRIFT_SHARE of the configured local
 *             tolerance): what a clean residual may hold for a while without being a
 *             disturbance, so that it does not add up. A shift of 4 sigma fires on its third
 *             reading; one over drift + shift_sigmas sigma on its first (the per-sample gates
 *             at 5 sigma mostly do that already).
 *   the cap   each sum is kept at most 2 x shift_sigmas sigma, so that after a disturbance it
 *             clears in a few readings, not for as long as it lasted.
 *
 * The recent field learns only from readings no gate fired on, so a disturbance the sums
 * caught stays caught for as long as it lasts. One that comes to stay is for the local
 * averages: the engine counts these firings as theirs, and after 10 s of them (gates.h)
 * the averages start afresh, and with them this detector.
 *
 * Only fresh magnetometer readings count (a repeated reading is no new evidence, and the
 * CUSUM would count its residual twice); a repeat gets the last verdict. Quiet until the local
 * averages judge and the noise is known, and with shift_sigmas 0.
 *
 * The warm-up sums: before the local averages judge (their first 3 s), the recent field has
 * only what it saw, and a motor running from the start is what it saw. The same two CUSUMs
 * then run against the site's field and dip (WMM, or the calibration's; as the warm-up gate,
 * gates.h), both residuals in uT (the dip's as the field's turn, |B| x the dip's change), with
 * the drift at least half the warm-up tolerance as a field (H tan 4 deg: 2.9 uT at 42 uT /
 * -13 deg, so a site field off the WMM by under 1.4 uT there adds nothing up). A per-sample
 * check at 4 deg of heading effect passes a 5 uT motor that moves |m| by 2.6 uT and the
 * heading by 5 deg, at 4.3 sigma of 0.6 uT; the sums fire on its third reading. Like the
 * warm-up gate they withhold from publication only (gate_warmup_evaluate says why).
 *
 * Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_GATE_SHIFT_H
#define HEADINGD_GATE_SHIFT_H

#include <stdbool.h>

#include "headingd/engine/gates.h"

struct gate_shift {
	double field_up_ut, field_down_ut; /* the two sums of |m|'s residual */
	double dip_up_deg, dip_down_deg;   /* and of the dip's */
	unsigned last_fired;               /* the verdict of the last fresh reading */
	double warm_field_up_ut, warm_field_down_ut; /* the warm-up sums: |m| against the site's */
	double warm_dip_up_ut, warm_dip_down_ut;     /* and the dip's turn, in uT */
	unsigned warm_last_fired;
	struct gate_local recent;          /* the recent field: |m| and the dip over the last second
	                                    * of clean readings (gate_local's averages, 1 s) */
};

void gate_shift_reset(struct gate_shift *g);

/* One sample (in: its |m| and dip, the noise); fresh = a new magnetometer reading.
 * Returns HEADING_REJECT_FIELD and/or _DIP while a sum is over its threshold, else 0. Until
 * the local averages judge (in->has_local), the noise is known and the recent field has a
 * second of data, or with cfg->shift_sigmas <= 0, local_enabled or the named gate off: 0,
 * and the sums start afresh. */
unsigned gate_shift_update(struct gate_shift *g, const struct gate_config *cfg, const struct gate_inputs *in,
			   bool fresh);
/* The warm-up sums (above) for one sample: HEADING_REJECT_FIELD and/or _DIP while one is over
 * its threshold, else 0. Until the noise is known (its provisional estimate counts), once the
 * local averages judge, without the site's field and dip, or with shift_sigmas or
 * warmup_heading_tolerance_deg 0, local_enabled or the named gate off: 0, and the sums start
 * afresh. For publication only, as gate_warmup_evaluate. */
unsigned gate_shift_warmup_update(struct gate_shift *g, const struct gate_config *cfg, const struct gate_inputs *in,
				  bool fresh);
/* After the gates: a fresh reading no gate fired on (clean) teaches the recent field, from the
 * start (withheld samples too, as the local averages learn: a motor running at start-up is
 * forgotten a second after it stops, not frozen in). */
void gate_shift_learn(struct gate_shift *g, const struct gate_config *cfg, double t_s, double field_ut,
		      double dip_deg, bool clean);

#endif
