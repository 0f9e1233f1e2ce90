/* calib_align: the magnetometer-to-accelerometer rotation the ellipsoid cannot see
 * (calib_fit.h).
 *
 * W is symmetric, so any rotation of the magnetometer frame relative to the accelerometer
 * (mounting, die placement, non-orthogonality's antisymmetric part) survives the ellipsoid
 * fit untouched, and tilt compensation turns it straight into heading error. The Earth
 * field and gravity keep a fixed angle between them wherever the sensor points, so over a
 * tumble the dip between A m and a must be constant: we pick the small rotation A that
 * minimises the variance of cos(angle(A m_i, a_i)) about its mean (Gauss-Newton over a
 * rotation vector, left-multiplied updates, dgels for each step). Only quasi-static rows
 * count: a moving sensor reports a wrong vertical. A rotation fitted to the dip spread
 * always lowers it on its own samples, so whether to apply it is judged on samples it was
 * not fitted to (cross-validation): a rotation that does not lower their dip spread by a
 * clear margin is reported and left out, so the estimator never makes things worse. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

void calib_align_options_defaults(struct calib_align_options *opt)
{
	opt->gravity_tolerance_mps2 = 0.5;
	opt->steady_std_mps2 = 0.1;
	opt->max_step_deg = 10.0;
	opt->max_angle_deg = 10.0;
	opt->min_improvement_pct = 5.0;
	opt->max_iterations = 10;
}

double calib_dip_deg(const double m[3], const double a[3])
{
	double nm = vec3_norm(m), na = vec3_norm(a);

	if (!(nm > 0.0 && na > 0.0))
		return NAN;
	/* a points up (specific force), so a downward field has m.a < 0: dip = +. */
	return asin(fmax(-1.0, fmin(1.0, -vec3_dot(m, a) / (nm * na)))) * DEG_PER_RAD;
}

static void rotation_from_vector(const double v[3], double r[3][3])
{
	double angle = vec3_norm(v), k[3], s, c;

	mat3_identity(r);
	if (!(angle > 0.0))
		return;
	vec3_scale(v, 1.0 / angle, k);
	s = sin(angle);
	c = 1.0 - cos(angle);
	r[0][0] += c * (k[0] * k[0] - 1.0);
	r[1][1] += c * (k[1] * k[1] - 1.0);
	r[2][2] += c * (k[2] * k[2] - 1.0);
	r[0][1] += -s * k[2] + c * k[0] * k[1];
	r[1][0] += s * k[2] + c * k[0] * k[1];
	r[0][2] += s * k[1] + c * k[0] * k[2];
	r[2][0] += -s * k[1] + c * k[0] * k[2];
	r[1][2] += -s * k[0] + c * k[1] * k[2];
	r[2][1] += s * k[0] + c * k[1] * k[2];
}

static void vector_from_rotation(const double r[3][3], double v[3])
{
	double c = fmax(-1.0, fmin(1.0, (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0));
	double angle = acos(c), s = sin(angle);
	double axis[3] = {r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]};

	if (s < 1e-12) {
		vec3_scale(axis, 0.5, v); /* small angle: the skew part is the vector */
		return;
	}
	vec3_scale(axis, angle / (2.0 * s), v);
}

/* Dip cosines under A and their spread (population std, degrees of dip). */
static double dip_std_deg(const double (*m)[3], const double (*a)[3], const size_t *rows, size_t used,
			  const double rot[3][3], double *mean_deg)
{
	double sum = 0.0, sum2 = 0.0;

	for (size_t k = 0; k < used; k++) {
		double v[3], d;

		mat3_mul_vec(rot, m[rows[k]], v);
		d = calib_dip_deg(v, a[rows[k]]);
		sum += d;
		sum2 += d * d;
	}
	sum /= (double)used;
	if (mean_deg)
		*mean_deg = sum;
	return sqrt(fmax(0.0, sum2 / (double)used - sum * sum));
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* Compact rows with |res| <= 3.5 robust sigmas to the front; returns how many. */
static size_t trim_outliers(double *res, double *jac, size_t used, double *scratch)
{
	double sigma;
	size_t kept = 0;

	for (size_t k = 0; k < used; k++)
		scratch[k] = fabs(res[k]);
	qsort(scratch, used, sizeof(double), compare_double);
	sigma = fmax(1e-12, 1.4826 * scratch[used / 2]);
	for (size_t k = 0; k < used; k++) {
		if (fabs(res[k]) > 3.5 * sigma)
			continue;
		res[kept] = res[k];
		memmove(jac + kept * 3, jac + k * 3, 3 * sizeof(double));
		kept++;
	}
	return kept;
}

/* Gauss-Newton on the rows listed, from rot: the rotation that makes the dip most constant. */
static int fit_rotation(const double (*m)[3], const double (*a)[3], const size_t *rows, size_t used,
			int max_iterations, double *jac, double rot[3][3], int *iterations, struct error_info *err)
{
	double *res = jac + 3 * used, *scratch = res + used;
	size_t kept;
	int it;

	for (it = 0; it < max_iterations; it++) {
		double mean_r = 0.0, mean_j[3] = {0, 0, 0}, step[3], delta[3][3];

		for (size_t k = 0; k < used; k++) {
			const double *mi = m[rows[k]], *ai = a[rows[k]];
			double v[3], cr[3], scale = 1.0 / (vec3_norm(mi) * vec3_norm(ai));

			mat3_mul_vec(rot, mi, v);
			/* d/d delta of (I + [delta]x) v . a = delta . (v x a) */
			vec3_cross(v, ai, cr);
			res[k] = vec3_dot(v, ai) * scale;
			for (int c = 0; c < 3; c++)
				jac[k * 3 + c] = cr[c] * scale;
			mean_r += res[k] / (double)used;
			for (int c = 0; c < 3; c++)
				mean_j[c] += jac[k * 3 + c] / (double)used;
		}
		/* Variance about the mean: centre residuals and Jacobian, solve J step = -r. */
		for (size_t k = 0; k < used; k++) {
			res[k] = -(res[k] - mean_r);
			for (int c = 0; c < 3; c++)
				jac[k * 3 + c] -= mean_j[c];
		}
		/* Rows still accelerating with |a| near 1 g (a sideways jolt) tilt the
		 * vertical: trim dip outliers beyond 3.5 robust sigmas, then solve on the rest. */
		kept = trim_outliers(res, jac, used, scratch);
		if (kept < 20 || LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)kept, 3, 1, jac, 3, res, 1) != 0)
			return error_info_set(err, -EDOM, "alignment is not determined by these samples: the "
					      "tumble must cover many orientations");
		memcpy(step, res, sizeof(step));
		if (!(isfinite(step[0]) && isfinite(step[1]) && isfinite(step[2])))
			return error_info_set(err, -EDOM, "alignment step diverged: record a fuller tumble");
		rotation_from_vector(step, delta);
		mat3_mul(delta, rot, rot);
		if (vec3_norm(step) < 1e-10)
			break;
	}
	*iterations = it + 1;
	return 0;
}

/* Quasi-static rows: |a| near 1 g, |a| steady over the rows either side (a hand that
 * accelerates changes |a| unless it pushes exactly sideways) and the direction of a turning
 * little from one row to the next (a slow turn, not a swing whose centripetal and tangential
 * accelerations tilt the apparent vertical). Rows are in time order. */
#define STEADY_HALF_WINDOW 2
static size_t select_quasi_static(const double (*m)[3], const double (*a)[3], size_t n,
				  const struct calib_align_options *opt, size_t *rows, size_t *near_g)
{
	size_t used = 0;

	*near_g = 0;
	for (size_t i = 0; i < n; i++) {
		double na = vec3_norm(a[i]), nm = vec3_norm(m[i]), sum = 0.0, sum2 = 0.0, cos_step;
		size_t lo, hi, w;

		if (!(fabs(na - STANDARD_GRAVITY_MPS2) <= opt->gravity_tolerance_mps2 && nm > 0.0 && isfinite(nm)))
			continue;
		(*near_g)++;
		if (i < STEADY_HALF_WINDOW || i + STEADY_HALF_WINDOW >= n)
			continue;
		lo = i - STEADY_HALF_WINDOW;
		hi = i + STEADY_HALF_WINDOW;
		w = hi - lo + 1;
		for (size_t j = lo; j <= hi; j++) {
			double nj = vec3_norm(a[j]);

			sum += nj;
			sum2 += nj * nj;
		}
		sum /= (double)w;
		if (!(sqrt(fmax(0.0, sum2 / (double)w - sum * sum)) <= opt->steady_std_mps2))
			continue;
		cos_step = vec3_dot(a[i - 1], a[i + 1]) / (vec3_norm(a[i - 1]) * vec3_norm(a[i + 1]));
		if (!(cos_step >= cos(opt->max_step_deg * RAD_PER_DEG)))
			continue;
		rows[used++] = i;
	}
	return used;
}

/* Spread of the dip about its own mean over rows[lo, hi): the sum of squares and the count. */
static double dip_sum_squares(const double (*m)[3], const double (*a)[3], const size_t *rows, size_t lo,
			      size_t hi, const double rot[3][3])
{
	double sum = 0.0, sum2 = 0.0;

	for (size_t k = lo; k < hi; k++) {
		double v[3], d;

		mat3_mul_vec(rot, m[rows[k]], v);
		d = calib_dip_deg(v, a[rows[k]]);
		sum += d;
		sum2 += d * d;
	}
	return hi > lo ? fmax(0.0, sum2 - sum * sum / (double)(hi - lo)) : 0.0;
}

#define ALIGN_FOLDS 5
#define FOLD_ITERATIONS 3
#define ALIGN_MAX_ROWS 1500
int calib_align_estimate(const double (*m)[3], const double (*a)[3], size_t n,
			 const struct calib_align_options *opt, struct calib_alignment *out,
			 struct error_info *err)
{
	size_t *rows, *train, used, near_g;
	double *jac, rot[3][3], fold_vec[ALIGN_FOLDS][3], mean_vec[3] = {0, 0, 0}, ss_before = 0.0, ss_after = 0.0;
	double spread = 0.0, identity[3][3];
	int rc = 0, iterations = 0;

	memset(out, 0, sizeof(*out));
	mat3_identity(out->matrix);
	mat3_identity(identity);
	rows = malloc(2 * n * sizeof(*rows) + 1);
	jac = malloc(5 * n * sizeof(double) + 1); /* separate: doubles need their own alignment */
	if (!rows || !jac) {
		free(rows);
		free(jac);
		return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
	}
	train = rows + n;
	used = select_quasi_static(m, a, n, opt, rows, &near_g);
	out->used = used;
	if (used < 50 * ALIGN_FOLDS / 2) {
		free(rows);
		free(jac);
		return error_info_set(err, -EINVAL,
				      "only %zu quasi-static samples (of %zu with |a| within %.2f m/s^2 of 1 g): "
				      "alignment needs a slow tumble with the accelerometer recorded; hold still "
				      "between turns", used, near_g, opt->gravity_tolerance_mps2);
	}
	/* Beyond ALIGN_MAX_ROWS (evenly strided) three parameters gain nothing but time. */
	if (used > ALIGN_MAX_ROWS) {
		for (size_t k = 0; k < ALIGN_MAX_ROWS; k++)
			rows[k] = rows[k * used / ALIGN_MAX_ROWS];
		used = ALIGN_MAX_ROWS;
	}
	out->dip_std_before_deg = dip_std_deg(m, a, rows, used, identity, NULL);
	mat3_identity(rot);
	rc = fit_rotation(m, a, rows, used, opt->max_iterations, jac, rot, &iterations, err);
	/* Cross-validation over contiguous folds (neighbouring rows are not independent): each
	 * fold's dip spread without a rotation and with the one fitted on the other folds says
	 * whether the rotation helps data it has not seen; the spread of the fold estimates
	 * (jackknife) is the uncertainty. */
	for (int f = 0; rc == 0 && f < ALIGN_FOLDS; f++) {
		size_t lo = used * (size_t)f / ALIGN_FOLDS, hi = used * (size_t)(f + 1) / ALIGN_FOLDS, nt = 0;
		double fold_rot[3][3];
		int fold_it;

		for (size_t k = 0; k < used; k++)
			if (k < lo || k >= hi)
				train[nt++] = rows[k];
		/* From the full solution a fold converges in a step or two. */
		memcpy(fold_rot, rot, sizeof(rot));
		rc = fit_rotation(m, a, train, nt, FOLD_ITERATIONS, jac, fold_rot, &fold_it, err);
		if (rc)
			break;
		vector_from_rotation(fold_rot, fold_vec[f]);
		for (int c = 0; c < 3; c++)
			mean_vec[c] += fold_vec[f][c] / ALIGN_FOLDS;
		ss_before += dip_sum_squares(m, a, rows, lo, hi, identity);
		ss_after += dip_sum_squares(m, a, rows, lo, hi, fold_rot);
	}
	if (rc == 0) {
		for (int f = 0; f < ALIGN_FOLDS; f++) {
			double d[3];

			vec3_sub(fold_vec[f], mean_vec, d);
			spread += vec3_dot(d, d);
		}
		out->uncertainty_deg = sqrt(spread * (ALIGN_FOLDS - 1) / ALIGN_FOLDS) * DEG_PER_RAD;
		out->cv_dip_std_before_deg = sqrt(ss_before / (double)used);
		out->cv_dip_std_after_deg = sqrt(ss_after / (double)used);
		vector_from_rotation(rot, out->rotation_vector_rad);
		out->angle_deg = vec3_norm(out->rotation_vector_rad) * DEG_PER_RAD;
		memcpy(out->matrix, rot, sizeof(rot));
		out->dip_std_after_deg = dip_std_deg(m, a, rows, used, rot, NULL);
		out->iterations = iterations;
		if (!(out->angle_deg <= opt->max_angle_deg)) {
			snprintf(out->verdict, sizeof(out->verdict),
				 "estimate %.2f +- %.2f deg exceeds %.1f deg: not applied (a real mounting rotation "
				 "that large is rare; motion during the tumble is the likelier cause)",
				 out->angle_deg, out->uncertainty_deg, opt->max_angle_deg);
		} else if (!(out->cv_dip_std_after_deg <= (1.0 - opt->min_improvement_pct / 100.0) *
							  out->cv_dip_std_before_deg)) {
			snprintf(out->verdict, sizeof(out->verdict),
				 "estimate %.2f +- %.2f deg not applied: on held-out samples it moves the dip spread "
				 "%.3f -> %.3f deg, less than the %.0f %% drop required", out->angle_deg,
				 out->uncertainty_deg, out->cv_dip_std_before_deg, out->cv_dip_std_after_deg,
				 opt->min_improvement_pct);
		} else {
			out->apply = true;
			snprintf(out->verdict, sizeof(out->verdict),
				 "%.2f +- %.2f deg applied: held-out dip spread %.3f -> %.3f deg", out->angle_deg,
				 out->uncertainty_deg, out->cv_dip_std_before_deg, out->cv_dip_std_after_deg);
		}
		/* The dip reference is of whatever is applied. */
		dip_std_deg(m, a, rows, used, out->apply ? rot : identity, &out->dip_reference_deg);
	}
	free(rows);
	free(jac);
	return rc;
}
