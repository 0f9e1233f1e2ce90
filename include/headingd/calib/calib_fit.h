/* calib_fit: hard/soft-iron (and accelerometer) calibration fits over arrays of samples.
 *
 * Model (calib_model.h): corrected = W * (raw - b), W symmetric but for planar. Every fit returns b, W,
 * the fitted radius and the field the output is scaled to: the expected field when one is
 * given (WMM total field for the magnetometer, 9.80665 m/s^2 for the accelerometer), or the
 * fitted radius when it is 0 (unknown).
 *
 * Methods, from most to fewest parameters:
 *   ellipsoid  9: offset + full symmetric W (rotated soft iron). Algebraic least-squares
 *                 quadric fit (LAPACKE dgels, dsyev), then Levenberg-Marquardt on the
 *                 geometric residual |W (m - b)| - R with robust (Huber, then Tukey) weights.
 *   diagonal   6: offset + per-axis scale (axis-aligned soft iron).
 *   sphere     4: offset + one scale (hard iron only).
 *   planar     5: samples near one plane (a ground robot that only yaws): in-plane offset and
 *                 2x2 scale; the out-of-plane offset is not in the ring and is left at 0, the
 *                 out-of-plane axis unscaled. The pipeline then takes that offset from the
 *                 WMM's vertical field (calib_fit_planar_set_vertical) and fits the horizontal
 *                 field's coupling into the vertical with the accelerometer's help
 *                 (calib_fit_planar_couple), which makes W non-symmetric.
 *   minmax     6: the classic baseline: offsets (max+min)/2, gains from (max-min).
 *   auto         the ladder (calib_ladder.c): decide from the sample distribution what can be
 *                 identified, try the richest model and step down, saying which and why.
 *
 * Pure functions: no I/O, no globals. Inputs are plain double[n][3] rows. The refinement
 * the fits share works in their private normalised units and stays in src/calib/
 * (calib_refine.h). */
#ifndef HEADINGD_CALIB_FIT_H
#define HEADINGD_CALIB_FIT_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/engine/calib_model.h"
#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"

enum calib_method {
	CALIB_METHOD_AUTO,
	CALIB_METHOD_ELLIPSOID,
	CALIB_METHOD_DIAGONAL,
	CALIB_METHOD_SPHERE,
	CALIB_METHOD_PLANAR,
	CALIB_METHOD_MINMAX,
};

/* "auto", "ellipsoid", "diagonal", "sphere", "planar", "minmax" (calib_method.c); parse
 * returns 0 or -EINVAL. */
const char *calib_method_name(enum calib_method method);
int calib_method_parse(const char *name, enum calib_method *out);

enum calib_robust {
	CALIB_ROBUST_NONE,   /* plain least squares */
	CALIB_ROBUST_HUBER,  /* Huber weights (k = 1.345 sigma) throughout */
	CALIB_ROBUST_TUKEY,  /* Huber to converge, then Tukey biweight (c = 4.685 sigma): spikes get weight 0 */
};

struct calib_fit_options {
	double expected_field;   /* output |corrected| (uT or m/s^2); 0 = use the fitted radius */
	enum calib_robust robust;
	int max_iterations;      /* LM iterations per robust phase */
	size_t max_samples;      /* LM works on at most this many rows (evenly strided); 0 = all */
};

/* expected_field 0, Tukey, 30 iterations, max_samples 0. */
void calib_fit_options_defaults(struct calib_fit_options *opt);

/* How long a fit's reason can be, from its parts, each quoted whole: the identifiability
 * verdict (struct calib_identifiability's reason); one entry per rung the ladder tries, at
 * most CALIB_LADDER_RUNGS (calib_fit_rung_next's chain), each "; METHOD rejected: " and an
 * error text or a quality verdict of at most CALIB_REASON_STEP_MAX bytes; the closing
 * "; used METHOD" or "; no rung accepted, kept METHOD"; and what a planar fit adds after it
 * (calib_pipeline.c: the offset along the plane normal, the horizontal-to-vertical coupling,
 * the recording's references: a sentence each, quoting at most one step). A text beyond
 * that (a number hundreds of digits long) is cut visibly by calib_fit_reason_append. */
#define CALIB_LADDER_RUNGS 4                /* ellipsoid, diagonal, sphere, planar */
#define CALIB_REASON_ID_MAX 256             /* the identifiability verdict */
#define CALIB_REASON_STEP_MAX 512           /* an error_info text, a quality verdict */
#define CALIB_REASON_RUNG_MAX (32 + CALIB_REASON_STEP_MAX)
#define CALIB_REASON_PLANAR_MAX (3 * (192 + CALIB_REASON_STEP_MAX))
#define CALIB_FIT_REASON_SIZE (CALIB_REASON_ID_MAX + CALIB_LADDER_RUNGS * CALIB_REASON_RUNG_MAX + 64 + \
			       CALIB_REASON_PLANAR_MAX)
/* The end of a reason that calib_fit_reason_append had to cut. */
#define CALIB_REASON_CUT "..."

struct calib_fit_result {
	enum calib_method method;      /* the method actually used (never AUTO) */
	struct calib_model model;      /* b in input units, W scaled to field_reference */
	double radius;                 /* fitted radius in input units: geometric mean of the
	                                  semi-axes (planar: of the in-plane semi-axes) */
	double field_reference;        /* the |corrected| the model aims at */
	double residual_rms;           /* RMS of |corrected| - field_reference over inliers
	                                  (planar: of the in-plane magnitude vs its radius) */
	double residual_rms_pct;       /* residual_rms as % of field_reference (planar: of the
	                                  expected total field when given, else of the radius) */
	size_t sample_count;           /* rows given */
	size_t outlier_count;          /* rows given zero weight by the robust fit */
	int iterations;                /* LM iterations used (0 for minmax) */
	bool converged;
	double condition_number;       /* of the LM normal matrix at the solution (normalised
	                                  units); large = poorly identified. 0 for minmax */
	bool has_plane;                /* planar: plane_normal holds the unscaled axis */
	double plane_normal[3];
	char reason[CALIB_FIT_REASON_SIZE];  /* which method and why: each rung tried and why it
	                                        was left */
};

/* The individual fits. Each returns 0 or a negative errno (-EINVAL too few rows or
 * non-finite values, -EDOM the data do not determine the model, e.g. the algebraic
 * quadric is not an ellipsoid) with err saying why and what to do. */
int calib_fit_minmax(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err);
int calib_fit_ellipsoid(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
			struct calib_fit_result *res, struct error_info *err);
int calib_fit_diagonal(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		       struct calib_fit_result *res, struct error_info *err);
int calib_fit_sphere(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err);
int calib_fit_planar(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err);

/* After a planar fit of a level robot turning: set the offset along the plane normal so the
 * field's mean component along up is the site's vertical field (-field sin(inclination)),
 * and scale the in-plane part to the horizontal field (field cos(inclination)); the reason
 * says so. up_mps2: mean specific force while turning (sensor frame, up positive). Returns
 * 0, -EINVAL (not planar, no field, no accelerometer) or -EDOM (gravity more than 15 deg
 * from the turning axis), with err saying which; res is unchanged on error. */
int calib_fit_planar_set_vertical(struct calib_fit_result *res, const double (*raw)[3], size_t n,
				  const double up_mps2[3], double field_ut, double inclination_deg,
				  struct error_info *err);

/* After a planar fit (and calib_fit_planar_set_vertical when the site is known): the share
 * of the horizontal field that soft iron puts into the vertical axis (calib_planar_couple.c).
 * The vertical component of each calibrated sample, along its own gravity, is regressed on
 * the calibrated horizontal field; W becomes (I - up k') W, so the vertical no longer swings
 * with the heading, and the offset moves (along W'^-1 up) so its mean is vertical_up_ut (the
 * WMM's, up positive) or, when that is NAN, stays the recording's. mag and acc are paired
 * rows (raw uT, m/s^2). This W is no longer symmetric: the level turn tells the vertical's
 * coupling apart from a rotation, because gravity fixes the vertical (a small tilt of the
 * magnetometer against the accelerometer is removed with it). Returns 0, -EINVAL (not planar,
 * no accelerometer) or -EDOM (no turn, or a coupling over 0.25: a wrong axis mapping; not
 * applied), with err saying which (and out->verdict on 0 and for the coupling refused); res
 * changes only on 0. */
struct calib_planar_coupling {
	bool applied;
	double coupling[3];        /* k in the sensor frame (perpendicular to up): the vertical
	                              reads k . B_horizontal too */
	double sigma[2];           /* 1-sigma of k along axis[0] and axis[1] */
	double axis[2][3];         /* the horizontal basis (x and y for a level z-up sensor) */
	double up[3];              /* mean gravity direction, up */
	double magnitude;          /* |k| */
	double vertical_std_before_ut, vertical_std_after_ut;
	size_t used;
	char verdict[256];
};
int calib_fit_planar_couple(struct calib_fit_result *res, const double (*mag)[3], const double (*acc)[3], size_t n,
			    double vertical_up_ut, struct calib_planar_coupling *out, struct error_info *err);

/* How well the sample distribution identifies each model (calib_ladder.c). */
struct calib_identifiability {
	double spread_ratio;        /* sqrt(smallest / largest eigenvalue) of the raw covariance:
	                               ~0 when the samples lie in a plane */
	double plane_normal[3];     /* eigenvector of the smallest raw-covariance eigenvalue */
	double direction_eig[3];    /* eigenvalues (ascending) of the covariance of the unit
	                               directions from the sphere-fit centre (or after the
	                               ellipsoid's correction: corrected): 1/3 each for a
	                               full sphere, ~0 for the smallest when planar */
	double coverage;            /* share of equal-area cells holding a direction, 0..1 */
	double largest_gap_deg;
	bool corrected;             /* direction_eig, coverage and the gap are of the directions
	                               after the ellipsoid fit's correction (which saw a richer
	                               model than the sphere's centre: strong soft iron) */
	enum calib_method richest;  /* the richest model these numbers support */
	char reason[CALIB_REASON_ID_MAX];
};
void calib_fit_identifiability(const double (*raw)[3], size_t n, struct calib_identifiability *id);

/* method AUTO runs the ladder: the richest identifiable model, stepping down
 * (ellipsoid -> diagonal -> sphere -> planar) when a fit fails or is implausible, with the
 * reason in res->reason. Other methods run that fit only. */
int calib_fit_run(enum calib_method method, const double (*raw)[3], size_t n,
		  const struct calib_fit_options *opt, struct calib_fit_result *res,
		  struct error_info *err);
int calib_fit_auto(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		   struct calib_fit_result *res, struct error_info *err);

/* One rung of the ladder: that method's fit, then (ellipsoid, diagonal, sphere) the
 * plausibility check (soft-iron axis ratio at most 4, condition below 1e9); -EDOM with err
 * saying which number failed. */
int calib_fit_rung(enum calib_method method, const double (*raw)[3], size_t n,
		   const struct calib_fit_options *opt, struct calib_fit_result *res, struct error_info *err);
/* The rung below method (ellipsoid -> diagonal -> sphere -> planar, planar only when the
 * directions are near a ring), or CALIB_METHOD_AUTO when the ladder ends. */
enum calib_method calib_fit_rung_next(const struct calib_identifiability *id, enum calib_method method);
/* printf-append to a reason text of size bytes. What does not fit is cut, and the text then
 * ends in CALIB_REASON_CUT, so that a cut reason says so (a full text takes no more). */
void calib_fit_reason_append(char *why, size_t size, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* Copy the mag (or accel) columns of samples into rows; returns how many were copied
 * (samples without that sensor, or with it saturated, are skipped). */
size_t calib_fit_rows_mag(const struct sample *samples, size_t n, double (*rows)[3]);
size_t calib_fit_rows_accel(const struct sample *samples, size_t n, double (*rows)[3]);

/* Accelerometer calibration (calib_accel.c): the same model with output radius
 * 9.80665 m/s^2, from a tumble or six-position data (few distinct orientations give an
 * offset + per-axis scale, a tumble the ladder's richest model). */
int calib_accel_fit(const double (*raw_mps2)[3], size_t n, const struct calib_fit_options *opt,
		    struct calib_fit_result *res, struct error_info *err);

/* ---- quality report (calib_quality.c) ---- */

enum calib_reject {
	CALIB_REJECT_FIELD = 1u << 0,       /* fitted field outside [field_min, field_max] */
	CALIB_REJECT_EXPECTED = 1u << 1,    /* fitted field too far from the expected (WMM) field */
	CALIB_REJECT_OFFSET = 1u << 2,      /* an offset beyond the sensor's range */
	CALIB_REJECT_MATRIX = 1u << 3,      /* an eigenvalue of W outside [w_eig_min, w_eig_max] */
	CALIB_REJECT_RESIDUAL = 1u << 4,    /* residual RMS above the bound */
	CALIB_REJECT_COVERAGE = 1u << 5,    /* coverage below min_coverage (when set) */
	CALIB_REJECT_CONDITION = 1u << 6,   /* normal matrix too ill-conditioned */
};

struct calib_quality_limits {
	double expected_field;       /* WMM total field (uT) or 0 = unknown */
	double max_field_error_pct;  /* |fitted - expected| / expected, default 25 */
	double field_min, field_max; /* default 10, 90 (uT); both 0 = no absolute check */
	double range;                /* sensor full scale (uT); |offset| must stay below; 0 = unchecked */
	double w_eig_min, w_eig_max; /* default 0.2, 5 */
	double max_residual_pct;     /* default 5 */
	double min_coverage;         /* 0..1, default 0 (reported, not enforced) */
	double min_turn_coverage;    /* planar fits: share of a full turn (36 sectors of 10 deg
	                                about the plane normal) the samples must cover, default 0.75 */
	double max_condition;        /* default 1e9 */
};
/* Magnetometer defaults (field 10-90 uT, W eigenvalues 0.2-5, residual 5 %, range unchecked). */
void calib_quality_limits_defaults(struct calib_quality_limits *lim);

struct calib_quality {
	enum calib_method method;
	size_t sample_count, outlier_count;
	double residual_rms_pct;       /* of |corrected| vs field_reference, % */
	double coverage;               /* share of equal-area cells with a corrected direction, 0..1 */
	double turn_coverage;          /* planar: share of 10-degree sectors of a turn, 0..1 */
	double largest_gap_deg;
	double condition_number;
	double fitted_field;           /* fit radius, input units */
	double expected_field;         /* 0 = unknown */
	double field_error_pct;        /* (fitted - expected)/expected*100, 0 when unknown */
	double w_eigenvalues[3];       /* ascending (planar: singular values, W is not symmetric) */
	double max_abs_offset;
	bool has_alignment;
	double alignment_deg;          /* mag-to-accel rotation angle (calib_align) */
	double dip_std_before_deg, dip_std_after_deg;
	bool accepted;
	unsigned reject;               /* enum calib_reject bits */
	char reasons[512];             /* "accepted" or each failed check with its numbers, whole
	                                  sentences joined by "; "; CALIB_QUALITY_REASONS_CUT at
	                                  the end when not all fitted (the reject bits hold all) */
};
#define CALIB_QUALITY_REASONS_CUT " [...]"

/* Evaluate a fit on its samples against the limits. Pure. */
void calib_quality_evaluate(const double (*raw)[3], size_t n, const struct calib_fit_result *fit,
			    const struct calib_quality_limits *lim, struct calib_quality *q);

/* ---- magnetometer-to-accelerometer alignment (calib_align.c) ---- */

struct calib_align_options {
	double gravity_tolerance_mps2; /* use rows with | |a| - 9.80665 | below this; default 0.5 */
	double steady_std_mps2;        /* ... and std of |a| over the 5 rows around below this; 0.1 */
	double max_step_deg;           /* ... and a turning less than this between the rows either
	                                  side; default 10 */
	double max_angle_deg;          /* larger estimates are not applied; default 10 */
	double min_improvement_pct;    /* apply only when the held-out dip spread drops by at
	                                  least this much; default 5 */
	int max_iterations;            /* Gauss-Newton iterations, default 10 */
};
void calib_align_options_defaults(struct calib_align_options *opt);

struct calib_alignment {
	double matrix[3][3];           /* A: the estimated rotation (mag frame -> accel frame) */
	double rotation_vector_rad[3]; /* axis * angle of A */
	double angle_deg;
	double uncertainty_deg;        /* 1 sigma of the angle (jackknife over 5 contiguous folds) */
	double dip_reference_deg;      /* mean dip of the applied rotation (identity if not), down + */
	double dip_std_before_deg, dip_std_after_deg;       /* on the samples A was fitted to */
	double cv_dip_std_before_deg, cv_dip_std_after_deg; /* on held-out samples (the verdict's) */
	bool apply;                    /* A lowers the held-out dip spread by the margin */
	char verdict[256];             /* applied or why not, with the numbers */
	size_t used;                   /* quasi-static rows */
	int iterations;
};

/* m_corr: calibrated magnetometer rows (W (m - b)); a: accelerometer rows (specific force,
 * up positive), sampled together, in time order. Finds the small rotation A that makes the
 * dip angle between A m and a most constant over the quasi-static rows, its uncertainty,
 * and whether it is worth applying (out->apply, out->verdict). Returns 0 (estimated, applied
 * or not), -EINVAL (too few quasi-static rows) or -EDOM (no stable solution). */
int calib_align_estimate(const double (*m_corr)[3], const double (*a)[3], size_t n,
			 const struct calib_align_options *opt, struct calib_alignment *out,
			 struct error_info *err);

/* Dip (deg, down positive) of m relative to the plane normal to the specific force a. */
double calib_dip_deg(const double m[3], const double a[3]);

#endif
