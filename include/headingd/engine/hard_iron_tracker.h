/* hard_iron_tracker: learn a change of the hard-iron offset while the robot drives and turns
 * (a payload added, a bumped magnet, a battery swapped, the LSM303AGR's offset drifting with
 * temperature), from the samples the gates trust, and correct it gradually.
 *
 * Model: the calibrated field in the body frame is m = R^T f + delta + noise, with f the
 * Earth field, R the attitude and delta the offset change since the calibration. With the
 * vertical u known from the accelerometer (u = a/|a|, up) and h = m - (m . u) u the
 * horizontal part of m, m - delta has
 *   a constant horizontal magnitude H:  |h|^2 = 2 h . delta + c,   c = H^2 - |delta_h|^2
 *   a known vertical component:         m . u - U = u . delta,     U = -F_ref sin(I) (up +)
 * both linear in (delta, c) (the first with |delta_h|^2 taken as constant: tilts are small).
 * The horizontal part is what the heading is made of, so that is what the first rows fit: a
 * sphere fit of |m| instead would read what a calibration leaves of soft iron and
 * misalignment as an offset (soft-iron cross terms move |m| by twice the offset they make of
 * the vertical field, a misalignment moves it not at all), which in bench_hard_iron's
 * "residual" run doubled the heading error. The first rows cannot see the offset along the
 * vertical: the second pins it to the reference (the calibration's own field and dip, which
 * for a planar fit are the WMM's), as the planar calibration does; a robot that tilts (a
 * tumble calibration's) adds 3-D information through the first rows.
 *
 * The rows are means over heading sectors (12 of 30 deg, by the corrected heading), each an
 * exponential mean over time_constant_s of its samples: every heading counts once whatever
 * the time spent there, the coverage is the number of sectors with data, and one sector's
 * moment (a magnet that the gates missed) is one row among up to 12. The fit's covariance is
 * the normal matrix's inverse times the residual variance (at least a floor).
 *
 * States:
 *   TRACKING  the applied correction fits; the fit runs on; when it differs from the applied
 *             correction by more than decide_sigmas of its uncertainty (and min_change_ut)
 *             with min_coverage_deg of headings, the correction slews towards it at
 *             track_slew_ut_per_s (a temperature drift: no heading jump).
 *   SUSPECT   the residuals against the applied correction (|h| - H and m . u - U) left what
 *             the same heading sector showed before, persistently (a step: a 1-s mean of the
 *             departure above detect_ut for detect_persist_s of trusted samples; a magnet
 *             passing for 2 s is too short; what the calibration leaves, a heading-dependent
 *             residual, is in the sectors' baselines and no change). The sectors start afresh, the engine
 *             holds the heading (at most hold_max_s), and once the fresh fit has the coverage
 *             and precision it is either applied (slewed at step_slew_ut_per_s while still
 *             held) or, matching the old correction, dismissed. It is dismissed as well
 *             when the residuals return to the old sectors' baselines for detect_persist_s
 *             over a quarter turn (iron the robot drove past and left).
 *   APPLIED   like TRACKING, with a correction in force that the calibration does not hold
 *             (the daemon persists it as a new calibration generation).
 * Until a fit has first decided (a whole turn confirming the calibration, a step resolved or
 * dismissed), the detector judges against one level of the residuals for all headings instead
 * of the sectors' baselines, which form from the first visit to each heading and so would hold
 * a change made before it (iron added while the robot was off, a step in the first turn): with
 * the calibration right |h| and m . u are the same at every heading, an offset makes |h| swing
 * with the heading by its horizontal part. A calibration that leaves more than detect_ut of
 * |h|'s swing (5 % of soft iron at 42 uT) is taken for a step then, and dismissed.
 * Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_HARD_IRON_TRACKER_H
#define HEADINGD_HARD_IRON_TRACKER_H

#include <stdbool.h>

#define HARD_IRON_SECTORS 12

enum hard_iron_state {
	HARD_IRON_OFF,
	HARD_IRON_TRACKING,
	HARD_IRON_SUSPECT,
	HARD_IRON_APPLIED,
};

struct hard_iron_tracker_config {
	bool enabled;
	double time_constant_s;       /* of each heading sector's mean */
	double min_coverage_deg;      /* headings seen before a decision */
	double decide_sigmas;         /* a change needs this many sigma of the estimate... */
	double min_change_ut;         /* ...and this much */
	double max_sigma_ut;          /* an estimate less precise than this decides nothing */
	double detect_ut;             /* change detector: residual shift seen as a step */
	double detect_persist_s;      /* ...for this long (trusted samples) */
	double reject_ut;             /* tracking: samples further than this from the model are
	                               * left out of the sectors (robust weighting) */
	double track_slew_ut_per_s;   /* how fast the correction follows a slow drift */
	double step_slew_ut_per_s;    /* ...and a detected step (while the heading is held) */
	double hold_max_s;            /* a suspicion holds the heading at most this long */
};

struct hard_iron_sector {
	double weight_s;              /* data in the mean, exponentially forgotten */
	double t_s;                   /* its last sample */
	double h_ut[3];               /* mean horizontal part of the field */
	double h2_ut2;                /* mean |h|^2 */
	double up[3];                 /* mean vertical (unit vector, up) */
	double m_up_ut;               /* mean m . up */
	/* the residuals (vertical, horizontal) this sector showed under the correction in
	 * force: the change detector's reference */
	double baseline_weight_s, baseline_t_s, baseline_ut[2];
};

/* One sample as the engine sees it. */
struct hard_iron_input {
	double t_s;
	double mag_ut[3];             /* calibrated body field, BEFORE the tracker's correction */
	double accel_mps2[3];         /* the (filtered) specific force the tilt used */
	double heading_deg;           /* the corrected tilt heading (for the sector) */
	double field_ut;              /* expected |m| (calibration reference or WMM) */
	double dip_deg;               /* expected dip */
	bool trusted;                 /* the gates trusted it (fresh reading, no hold-off) */
};

struct hard_iron_tracker {
	struct hard_iron_tracker_config config;
	enum hard_iron_state state;
	struct hard_iron_sector sector[HARD_IRON_SECTORS];
	double applied_ut[3];         /* the correction subtracted now */
	double target_ut[3];          /* where it slews to */
	bool fast_slew;               /* towards a detected step */
	/* the last hold ended with a step slewed in (not dismissed, not timed out): what the
	 * engine learnt meanwhile of the field (its local averages) is of the old correction */
	bool hold_changed;
	/* a step was decided on half a turn (at refine_since_s): the fits that follow refine it
	 * (followed as a drift, published) from half a turn on, and over a whole turn without
	 * min_change_ut, until the sectors hold only data from after it and a whole turn decides */
	bool refining;
	double refine_since_s;
	/* the last fit */
	bool has_estimate;
	double estimate_ut[3];
	double sigma_ut[3];           /* 1-sigma per axis */
	double coverage_deg;
	double fit_horizontal_ut;     /* H of the fit */
	/* change detector: fast mean of the residuals' departure from their sector's baseline */
	bool detector_ready;
	double fast_ut[2];
	double persist_s;
	/* while suspect: how long, and over which sectors, the field has been back to what the
	 * correction in force says (a visit, not a step) */
	double back_s;
	unsigned back_sectors;
	/* until a fit has first decided (the calibration confirmed or corrected), the detector
	 * judges against one level for all headings, not the sectors' baselines: those form
	 * from the first visit to each heading, after a step in the first turn as well */
	bool unproven;
	double level_weight_s;
	double level_ut[2];           /* its residuals (vertical, horizontal), frozen while departed */
	double last_t_s;
	double suspect_since_s;
	unsigned long accepted;       /* corrections applied (a step resolved, a drift followed) */
	unsigned long detections;     /* steps seen */
	unsigned long dismissed;      /* suspicions the fresh fit did not confirm */
};

/* Defaults: enabled; 30 s sectors; 180 deg coverage; 4 sigma and 0.5 uT; 0.5 uT precision;
 * detector 1.5 uT over 3 s; reject 3 uT; slews 0.1 and 2 uT/s; hold at most 60 s. */
void hard_iron_tracker_config_defaults(struct hard_iron_tracker_config *cfg);

/* Start afresh (a new calibration): no correction, TRACKING (OFF when disabled). */
void hard_iron_tracker_init(struct hard_iron_tracker *t, const struct hard_iron_tracker_config *cfg);
/* A changed configuration: the state and correction carry over (OFF clears them). */
void hard_iron_tracker_set_config(struct hard_iron_tracker *t, const struct hard_iron_tracker_config *cfg);

/* out = mag - the correction in force (in place allowed). */
void hard_iron_tracker_correct(const struct hard_iron_tracker *t, const double mag_ut[3], double out_ut[3]);

/* One sample: feeds the detector and the sectors (trusted ones only), refits, decides, slews. */
void hard_iron_tracker_update(struct hard_iron_tracker *t, const struct hard_iron_input *in);

/* Whether the engine should hold the heading at t_s: a step was seen and is not resolved
 * yet (for at most hold_max_s), or the correction is still slewing towards one. */
bool hard_iron_tracker_holding(const struct hard_iron_tracker *t, double t_s);

/* "off", "tracking", "suspect", "applied". */
const char *hard_iron_state_name(enum hard_iron_state s);

#endif
