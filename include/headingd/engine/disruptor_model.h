/* disruptor_model: the field each known disruptor (a [disruptors] GPIO line: a motor, a
 * solenoid) adds to the magnetometer, learnt while the robot runs, so that its headings can
 * be corrected and published instead of held.
 *
 * What is learnt: a constant vector d in the body frame (after the calibration and the
 * mount), per line. A motor bolted to the chassis adds the same body-frame field at every
 * attitude, so with the line active m = R^T B + d, where B is the Earth's field here.
 *
 * From what: the samples with the line active (and no other unlearnt line), whose
 * attitude the gates trust (gravity, saturation, tilt quiet), against the field expected at
 * that attitude. The heading is unknown while the line is active (that is the point), but
 * two things about m - d are known without it, from the local averages of the trusted
 * field (gate_local: its |B| = F and dip I) and the sample's own vertical u (the filtered
 * accelerometer):
 *   sphere     |m - d| = F:            2 m.d - c = |m|^2, c = |d|^2 - F^2 taken as free
 *   vertical   u.(m - d) = -F sin I:   u.d = u.m + F sin I
 * Both are linear in (d, c), so a least-squares fit accumulates its normal equations
 * (4x4, bounded memory) sample by sample. The sphere rows are weighted by 1/(2F) so that
 * both kinds carry the noise in uT. The vertical rows pin d along the vertical; the sphere
 * rows pin its horizontal part only as the robot turns through headings (at one heading they
 * see only its component along the field), which the covariance says: it stays large
 * across the field until the headings spread.
 *
 * Enough data: at least DISRUPTOR_MODEL_MIN_SAMPLES samples and min_active_s of active
 * data, and the 1-sigma of d in its worst direction (covariance = s^2 (A^T A)^-1, s the
 * fit's residual RMS) small enough that it moves the heading by at most learnt_sigma_deg
 * (sigma / (F cos I)), or is at most DISRUPTOR_MODEL_NOISE_FRACTION of s: where one
 * sample's heading scatters by several degrees (25 uT, twice the datasheet noise: 3.3 deg),
 * a bias of 0.15 of that adds 1 % to the RMS error, and 0.25 deg would take minutes. Then the model is learnt: the engine subtracts d while the line is
 * active and the gates judge the corrected field. It keeps refining from the samples it
 * publishes.
 *
 * When it stops fitting (the motor changed, a second one shares the line): the corrected
 * field's residuals (|m - d| - F and u.(m - d) + F sin I, in units of s) are averaged over
 * DISRUPTOR_MODEL_MISFIT_TAU_S; above drop_sigmas^2 for drop_after_s the model is dropped
 * (state DROPPED: learning afresh, the line holds again); one sample's squared residual
 * counts at most 4 drop_sigmas^2, so that a single wild reading cannot. And at each
 * switching of the line the jump of the field between the last fresh reading on one side
 * and the first on the other (0.1 s apart at most: the robot cannot turn much in between)
 * measures d directly, across the field too; a jump that differs from d by more than the
 * noise and the turn allow drops the model at once.
 *
 * Pure functions over caller-owned structs: no I/O, no globals. */
#ifndef HEADINGD_DISRUPTOR_MODEL_H
#define HEADINGD_DISRUPTOR_MODEL_H

#include <stdbool.h>

#define DISRUPTOR_MODEL_LINES_MAX 8
#define DISRUPTOR_MODEL_MIN_SAMPLES 200
#define DISRUPTOR_MODEL_MISFIT_TAU_S 0.1
#define DISRUPTOR_MODEL_NOISE_FRACTION 0.15
/* the jump across a switching is measured between readings at most this far apart */
#define DISRUPTOR_MODEL_EDGE_MAX_GAP_S 0.1
#define DISRUPTOR_MODEL_EDGE_TURN_RAD_PER_S 1.0

struct disruptor_model_config {
	bool learn;                  /* off: an active line only holds the heading */
	double learnt_sigma_deg;     /* learnt when d's 1-sigma moves the heading by at most this */
	double min_active_s;         /* and after at least this much active data */
	double drop_sigmas;          /* a corrected field this many sigma off ... */
	double drop_after_s;         /* ... for this long drops the model */
	double edge_floor_ut;        /* a switching's jump may differ from d by at least this */
};

enum disruptor_model_state {
	DISRUPTOR_MODEL_LEARNING,   /* not enough data yet: the line holds */
	DISRUPTOR_MODEL_LEARNT,     /* subtracted while the line is active */
	DISRUPTOR_MODEL_DROPPED,    /* stopped fitting: learning afresh, the line holds */
};

/* One line's model. The fit's normal equations are its whole memory of the data. */
struct disruptor_model {
	enum disruptor_model_state state;
	double ata[4][4], atb[4], btb;   /* sum of rows^T rows, rows^T y, y^2 */
	long samples;                    /* active samples learnt from */
	double active_s;                 /* their time */
	double last_t_s;                 /* last sample learnt from (NaN none) */
	/* the fit (valid once have_fit) */
	bool have_fit;
	double field_ut[3];              /* d, body frame */
	double cov_ut2[3][3];            /* its covariance */
	double sigma_ut;                 /* the residual RMS s */
	double worst_sigma_ut;           /* sqrt of cov's largest eigenvalue */
	/* drop detection */
	double misfit_z2;                /* average squared residual in units of s */
	double misfit_last_t_s;
	bool misfit;
	double misfit_since_s;
	unsigned long drops;
	double dropped_t_s;              /* NaN: never */
};

/* learn on, 0.25 deg, 5 s, 3 sigma for 0.3 s, edge floor 2 uT. */
void disruptor_model_config_defaults(struct disruptor_model_config *cfg);

void disruptor_model_reset(struct disruptor_model *m);
const char *disruptor_model_state_name(enum disruptor_model_state state); /* "learning", ... */

/* What one sample says about a line: the body field with the other learnt lines taken out
 * (uncorrected for this one), the unit vertical, the local field and dip. */
struct disruptor_observation {
	double t_s;
	double mag_body_ut[3];
	double up[3];
	double field_ut;     /* F, > 0 */
	double dip_deg;      /* I */
};

/* Add one active sample to the fit and update it (state LEARNING/DROPPED -> LEARNT when the
 * data are enough; a LEARNT model refines). cfg->learn off: nothing. */
void disruptor_model_learn(struct disruptor_model *m, const struct disruptor_model_config *cfg,
			   const struct disruptor_observation *obs);

/* A learnt model judged on one active sample: the residual of mag_body - d. Returns true
 * when this sample dropped the model. */
bool disruptor_model_check(struct disruptor_model *m, const struct disruptor_model_config *cfg,
			   const struct disruptor_observation *obs);

/* A switching: jump_ut = the field with the line active minus without, measured across
 * dt_s (<= DISRUPTOR_MODEL_EDGE_MAX_GAP_S) at field_ut. The allowance: edge_floor_ut, 5 x
 * sqrt(2) s of noise and a turn of up to DISRUPTOR_MODEL_EDGE_TURN_RAD_PER_S across dt_s.
 * A learnt model whose d it contradicts is dropped: returns true. */
bool disruptor_model_check_edge(struct disruptor_model *m, const struct disruptor_model_config *cfg, double t_s,
				const double jump_ut[3], double dt_s, double field_ut);

/* The fit recomputed from the normal equations (after they were restored from a saved
 * state); state as saved. Returns -1 when they hold no solvable fit (then reset). */
int disruptor_model_refit(struct disruptor_model *m);

/* All lines of one engine: which are active, and the fresh readings around a switching.
 * The magnetometer's reading may have been converted before the line switched (it is up to
 * one output period old; the line is read at the poll): the reading of the sample on which
 * a learnt line switched, and its repeats, are neither corrected nor judged but skipped
 * (held, no gate: one sample per switching, so no hold-off), and the jump is taken from the
 * last fresh reading before the switching to the first fresh one after it. */
struct disruptor_set {
	struct disruptor_model lines[DISRUPTOR_MODEL_LINES_MAX];
	bool have_active;
	unsigned last_active;            /* the previous sample's lines */
	bool skipping;                   /* until the first fresh reading after a switching */
	bool have_previous;              /* the last fresh reading not skipped */
	double previous_t_s;
	unsigned previous_active;
	double previous_mag_body_ut[3];  /* uncorrected */
	bool edge_pending;               /* a switching of one learnt line waits for its reading after */
	int edge_line;
	bool edge_on;                    /* it switched on (else off) */
	double edge_t_s;                 /* of the reading before */
	double edge_before_ut[3];
};

void disruptor_set_reset(struct disruptor_set *set);

enum disruptor_set_verdict {
	DISRUPTOR_SET_CLEAR,   /* corrected: the gates judge it */
	DISRUPTOR_SET_HOLD,    /* an active line has no learnt model (or learning is off): the
	                        * disruptor gate holds */
	DISRUPTOR_SET_SKIP,    /* the reading straddles a learnt line's switching: hold this
	                        * sample alone, no gate */
};

/* Before the gates: with active (bit i = line i), subtract the learnt lines' fields from
 * mag_body_ut into corrected_ut, and (fresh: a new magnetometer reading, not a repeat)
 * check the jump of a learnt line that switched alone. */
enum disruptor_set_verdict disruptor_set_correct(struct disruptor_set *set, const struct disruptor_model_config *cfg,
						 double t_s, unsigned active, const double mag_body_ut[3], bool fresh,
						 double corrected_ut[3]);

/* After the gates, for a sample whose attitude is trusted (attitude_ok: gravity, saturation,
 * tilt quiet and a heading exists): learn the one unlearnt active line, if exactly one, from
 * the field with the learnt ones taken out; judge the learnt active lines' residual;
 * published: the sample went out valid (a learnt model refines only from those). */
void disruptor_set_observe(struct disruptor_set *set, const struct disruptor_model_config *cfg, unsigned active,
			   const struct disruptor_observation *obs_uncorrected, bool attitude_ok, bool published);

#endif
