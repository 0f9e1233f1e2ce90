/* calib_quality: the report every fit gets, and the accept/reject decision (calib_fit.h).
 *
 * A bad fit must be rejected, never accepted silently: each check that fails adds a bit and
 * a sentence with the numbers, so `headingd fit` can say what to do about it. */
#include "headingd/calib/calib_fit.h"

#include <lapacke.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "headingd/calib/sphere_coverage.h"
#include "headingd/base/vec3.h"

void calib_quality_limits_defaults(struct calib_quality_limits *lim)
{
	memset(lim, 0, sizeof(*lim));
	lim->max_field_error_pct = 25.0;
	lim->field_min = 10.0;
	lim->field_max = 90.0;
	lim->w_eig_min = 0.2;
	lim->w_eig_max = 5.0;
	lim->max_residual_pct = 5.0;
	lim->max_condition = 1e9;
	lim->min_turn_coverage = 0.75;
}

static void reject(struct calib_quality *q, unsigned bit, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static void reject(struct calib_quality *q, unsigned bit, const char *fmt, ...)
{
	char sentence[sizeof(q->reasons)];
	size_t len = strlen(q->reasons), mark = strlen(CALIB_QUALITY_REASONS_CUT);
	const char *sep = len ? "; " : "";
	va_list args;

	q->reject |= bit;
	q->accepted = false;
	/* cut already: the bits hold the rest */
	if (len >= mark && strcmp(q->reasons + len - mark, CALIB_QUALITY_REASONS_CUT) == 0)
		return;
	va_start(args, fmt);
	vsnprintf(sentence, sizeof(sentence), fmt, args);
	va_end(args);
	/* whole sentences only, with room left for the mark: a reason cut mid-word, or left out
	 * unsaid, reads as all there is */
	if (len + strlen(sep) + strlen(sentence) + mark < sizeof(q->reasons))
		snprintf(q->reasons + len, sizeof(q->reasons) - len, "%s%s", sep, sentence);
	else
		snprintf(q->reasons + len, sizeof(q->reasons) - len, "%s", CALIB_QUALITY_REASONS_CUT);
}

/* Planar: how much of a full turn the corrected samples span, as the share of 36 sectors of
 * 10 degrees of azimuth about the plane normal that hold a sample. A ground robot that turned
 * a quarter circle fits a perfectly good arc, and extrapolates it badly. */
static double turn_coverage(const double (*raw)[3], size_t n, const struct calib_fit_result *fit)
{
	double normal[3] = { 0.0, 0.0, 1.0 }, u[3], v[3], helper[3] = { 1.0, 0.0, 0.0 };
	bool hit[36] = { false };
	unsigned filled = 0;

	vec3_normalize(fit->plane_normal, normal);
	if (fabs(normal[0]) > 0.9) {
		helper[0] = 0.0;
		helper[1] = 1.0;
	}
	vec3_cross(normal, helper, u);
	vec3_normalize(u, u);
	vec3_cross(normal, u, v);
	for (size_t i = 0; i < n; i++) {
		double c[3], az;

		calib_model_apply(&fit->model, raw[i], c);
		az = atan2(vec3_dot(c, v), vec3_dot(c, u)) * DEG_PER_RAD;
		hit[(unsigned)(angle_wrap_360_deg(az) / 10.0) % 36u] = true;
	}
	for (int k = 0; k < 36; k++)
		filled += hit[k];
	return filled / 36.0;
}

void calib_quality_evaluate(const double (*raw)[3], size_t n, const struct calib_fit_result *fit,
			    const struct calib_quality_limits *lim, struct calib_quality *q)
{
	struct sphere_coverage cov;
	double copy[9];
	bool planar;

	memset(q, 0, sizeof(*q));
	q->accepted = true;
	q->method = fit->method;
	q->sample_count = n;
	q->outlier_count = fit->outlier_count;
	q->residual_rms_pct = fit->residual_rms_pct;
	q->condition_number = fit->condition_number;
	q->fitted_field = fit->radius;
	q->expected_field = lim->expected_field;

	sphere_coverage_init(&cov, SPHERE_COVERAGE_DEFAULT_CELLS);
	for (size_t i = 0; i < n; i++) {
		double c[3];

		calib_model_apply(&fit->model, raw[i], c);
		sphere_coverage_add(&cov, c);
	}
	q->coverage = sphere_coverage_fraction(&cov, 1);
	q->largest_gap_deg = sphere_coverage_largest_gap_deg(&cov);

	if (fit->method == CALIB_METHOD_PLANAR && fit->has_plane)
		q->turn_coverage = turn_coverage(raw, n, fit);

	memcpy(copy, fit->model.matrix, sizeof(copy));
	if (fit->method == CALIB_METHOD_PLANAR) {
		/* The planar W carries the vertical's coupling and is not symmetric: its singular
		 * values are its scales (the same numbers for a symmetric positive W). */
		double sv[3], superb[2];

		if (LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'N', 'N', 3, 3, copy, 3, sv, NULL, 3, NULL, 3, superb) != 0)
			sv[0] = sv[1] = sv[2] = NAN;
		for (int a = 0; a < 3; a++)
			q->w_eigenvalues[a] = sv[2 - a];
	} else if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', 3, copy, 3, q->w_eigenvalues) != 0) {
		q->w_eigenvalues[0] = q->w_eigenvalues[1] = q->w_eigenvalues[2] = NAN;
	}
	for (int a = 0; a < 3; a++)
		q->max_abs_offset = fmax(q->max_abs_offset, fabs(fit->model.offset[a]));

	/* Planar fits see only the horizontal component: it may be anything below the total
	 * field, so only the upper limits apply to it. */
	planar = fit->method == CALIB_METHOD_PLANAR;
	if ((lim->field_min > 0.0 || lim->field_max > 0.0) &&
	    !((planar || q->fitted_field >= lim->field_min) && q->fitted_field <= lim->field_max))
		reject(q, CALIB_REJECT_FIELD,
		       "fitted field %.1f is outside %.0f-%.0f uT: wrong units, a magnet nearby, or a broken sensor",
		       q->fitted_field, lim->field_min, lim->field_max);
	if (lim->expected_field > 0.0) {
		q->field_error_pct = 100.0 * (q->fitted_field - lim->expected_field) / lim->expected_field;
		if (!(planar ? q->field_error_pct <= lim->max_field_error_pct
			     : fabs(q->field_error_pct) <= lim->max_field_error_pct))
			reject(q, CALIB_REJECT_EXPECTED,
			       "fitted field %.1f differs from the expected %.1f uT by %.0f %% (limit %.0f %%): "
			       "check the configured location, or move away from iron while calibrating",
			       q->fitted_field, lim->expected_field, q->field_error_pct, lim->max_field_error_pct);
	}
	if (lim->range > 0.0 && !(q->max_abs_offset <= lim->range))
		reject(q, CALIB_REJECT_OFFSET,
		       "offset %.1f exceeds the sensor range %.1f: the sensor saturates; mount it away from "
		       "magnets or choose a larger full scale", q->max_abs_offset, lim->range);
	if (!(q->w_eigenvalues[0] >= lim->w_eig_min && q->w_eigenvalues[2] <= lim->w_eig_max))
		reject(q, CALIB_REJECT_MATRIX,
		       "soft-iron matrix eigenvalues %.3f..%.3f are outside [%.1f, %.1f]: the fit is "
		       "implausible; record a fuller tumble", q->w_eigenvalues[0], q->w_eigenvalues[2],
		       lim->w_eig_min, lim->w_eig_max);
	if (!(q->residual_rms_pct <= lim->max_residual_pct))
		reject(q, CALIB_REJECT_RESIDUAL,
		       "residual %.2f %% of the field exceeds %.2f %%: disturbances during the recording "
		       "(motors, moving iron) or too much motion; record again", q->residual_rms_pct,
		       lim->max_residual_pct);
	if (lim->min_coverage > 0.0 && !(q->coverage >= lim->min_coverage))
		reject(q, CALIB_REJECT_COVERAGE,
		       "orientation coverage %.0f %% is below %.0f %% (largest gap %.0f deg): rotate through "
		       "the missing orientations", 100.0 * q->coverage, 100.0 * lim->min_coverage, q->largest_gap_deg);
	if (planar && lim->min_turn_coverage > 0.0 && !(q->turn_coverage >= lim->min_turn_coverage))
		reject(q, CALIB_REJECT_COVERAGE,
		       "the samples cover %.0f %% of a full turn (need %.0f %%): turn the robot slowly on the "
		       "spot through at least one full circle", 100.0 * q->turn_coverage,
		       100.0 * lim->min_turn_coverage);
	if (lim->max_condition > 0.0 && !(q->condition_number <= lim->max_condition))
		reject(q, CALIB_REJECT_CONDITION,
		       "the fit is ill-conditioned (condition number %.3g > %.3g): the samples do not "
		       "determine all parameters; record a fuller tumble", q->condition_number, lim->max_condition);
	if (q->accepted)
		snprintf(q->reasons, sizeof(q->reasons), "accepted");
}
