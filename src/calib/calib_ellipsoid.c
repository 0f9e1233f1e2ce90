/* calib_ellipsoid: the least-squares fits with an offset and a symmetric W (ellipsoid,
 * diagonal, sphere): the algebraic start here, the geometric Levenberg-Marquardt refinement
 * they share with the planar fit in calib_refine.c (see calib_refine.h).
 *
 * Why two stages: the algebraic quadric fit is linear (one dgels call) and needs no start,
 * but it minimises an algebraic distance that weights samples by where they sit on the
 * ellipsoid and has no notion of outliers. The geometric residual |W (m - b)| - R is what
 * the heading pipeline actually feels, so LM refines on it, started from the algebraic
 * answer, with IRLS robust weights (Huber to converge, then Tukey so spikes drop out).
 *
 * All work happens in normalised units (samples centred on their mean and divided by their
 * RMS distance from it, R = 1) so the normal matrix is well scaled for any input unit. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

#include "calib_refine.h"

/* The algebraic start runs on about this many rows (evenly strided). */
#define COARSE_ROWS 1500

void calib_fit_options_defaults(struct calib_fit_options *opt)
{
	memset(opt, 0, sizeof(*opt));
	opt->expected_field = 0.0;
	opt->robust = CALIB_ROBUST_TUKEY;
	opt->max_iterations = 30;
	opt->max_samples = 0;
}

/* ---- normalisation and the algebraic starts ---- */

struct normalisation {
	double mean[3];
	double scale;     /* RMS distance from the mean */
};

static int normalise(const double (*raw)[3], size_t n, struct normalisation *nz, double (**out)[3],
		     struct error_info *err)
{
	double (*x)[3];
	double s2 = 0.0;

	memset(nz, 0, sizeof(*nz));
	for (size_t i = 0; i < n; i++) {
		for (int a = 0; a < 3; a++) {
			if (!isfinite(raw[i][a]))
				return error_info_set(err, -EINVAL,
						      "sample %zu has a non-finite value: drop or repair that row", i);
			nz->mean[a] += raw[i][a] / (double)n;
		}
	}
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(raw[i], nz->mean, d);
		s2 += vec3_dot(d, d) / (double)n;
	}
	nz->scale = sqrt(s2);
	/* Relative to the values themselves: summing n equal numbers need not give them back
	 * exactly (rounding differs between x86-64 and arm64 FMA), so "identical" is a spread
	 * far below any sensor's resolution, not exactly zero. */
	if (!(nz->scale > 1e-9 * (1.0 + vec3_norm(nz->mean))))
		return error_info_set(err, -EDOM,
				      "all %zu samples are identical: rotate the sensor through many orientations", n);
	x = malloc(n * sizeof(*x));
	if (!x)
		return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
	for (size_t i = 0; i < n; i++)
		for (int a = 0; a < 3; a++)
			x[i][a] = (raw[i][a] - nz->mean[a]) / nz->scale;
	*out = x;
	return 0;
}

/* Symmetric square root of a positive definite 3x3 (dsyev); -EDOM unless all eigenvalues > 0. */
static int sym_sqrt_pd(const double a[3][3], double out[3][3])
{
	double v[9], eig[3];

	memcpy(v, a, sizeof(v));
	if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 3, v, 3, eig) != 0)
		return -EDOM;
	for (int i = 0; i < 3; i++)
		if (!(eig[i] > 0.0))
			return -EDOM;
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++) {
			out[r][c] = 0.0;
			for (int e = 0; e < 3; e++)
				out[r][c] += v[r * 3 + e] * sqrt(eig[e]) * v[c * 3 + e];
		}
	return 0;
}

/* Linear least squares on the rows with keep[i] (or all when keep is NULL); p has cols
 * entries. Row layouts: ELLIPSOID x^2 y^2 z^2 2xy 2xz 2yz 2x 2y 2z = 1; DIAGONAL the
 * same without cross terms; SPHERE 2x 2y 2z 1 = |x|^2. */
static int algebraic_solve(const double (*x)[3], size_t n, const unsigned char *keep,
			   enum calib_method model, double *p)
{
	int cols = model == CALIB_METHOD_ELLIPSOID ? 9 : model == CALIB_METHOD_DIAGONAL ? 6 : 4;
	size_t rows = 0;
	double *a, *rhs;
	int rc;

	for (size_t i = 0; i < n; i++)
		rows += !keep || keep[i];
	if (rows < (size_t)cols + 1)
		return -EDOM;
	a = malloc(rows * (size_t)(cols + 1) * sizeof(double));
	if (!a)
		return -ENOMEM;
	rhs = a + rows * (size_t)cols;
	for (size_t i = 0, r = 0; i < n; i++) {
		const double *v = x[i];
		double *row = a + r * (size_t)cols;

		if (keep && !keep[i])
			continue;
		if (model == CALIB_METHOD_SPHERE) {
			row[0] = 2 * v[0], row[1] = 2 * v[1], row[2] = 2 * v[2], row[3] = 1.0;
			rhs[r] = vec3_dot(v, v);
		} else if (model == CALIB_METHOD_DIAGONAL) {
			row[0] = v[0] * v[0], row[1] = v[1] * v[1], row[2] = v[2] * v[2];
			row[3] = 2 * v[0], row[4] = 2 * v[1], row[5] = 2 * v[2];
			rhs[r] = 1.0;
		} else {
			row[0] = v[0] * v[0], row[1] = v[1] * v[1], row[2] = v[2] * v[2];
			row[3] = 2 * v[0] * v[1], row[4] = 2 * v[0] * v[2], row[5] = 2 * v[1] * v[2];
			row[6] = 2 * v[0], row[7] = 2 * v[1], row[8] = 2 * v[2];
			rhs[r] = 1.0;
		}
		r++;
	}
	rc = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)rows, cols, 1, a, cols, rhs, 1);
	if (rc == 0)
		memcpy(p, rhs, (size_t)cols * sizeof(double));
	free(a);
	return rc == 0 ? 0 : -EDOM;
}

/* Algebraic coefficients -> centre b and W mapping the quadric onto the unit sphere. */
static int algebraic_to_model(enum calib_method model, const double *p, double b[3], double w[3][3])
{
	memset(w, 0, 9 * sizeof(double));
	if (model == CALIB_METHOD_SPHERE) {
		double r2 = p[3] + p[0] * p[0] + p[1] * p[1] + p[2] * p[2];

		if (!(r2 > 0.0))
			return -EDOM;
		b[0] = p[0], b[1] = p[1], b[2] = p[2];
		w[0][0] = w[1][1] = w[2][2] = 1.0 / sqrt(r2);
		return 0;
	}
	if (model == CALIB_METHOD_DIAGONAL) {
		double k = 1.0;

		for (int i = 0; i < 3; i++) {
			if (!(fabs(p[i]) > 0.0))
				return -EDOM;
			b[i] = -p[3 + i] / p[i];
			k += p[i] * b[i] * b[i];
		}
		for (int i = 0; i < 3; i++) {
			if (!(p[i] / k > 0.0))
				return -EDOM;
			w[i][i] = sqrt(p[i] / k);
		}
		return 0;
	}
	{
		double a[3][3] = {{p[0], p[3], p[4]}, {p[3], p[1], p[5]}, {p[4], p[5], p[2]}};
		double v[9], eig[3], vt[3], k;

		memcpy(v, a, sizeof(v));
		if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 3, v, 3, eig) != 0)
			return -EDOM;
		for (int e = 0; e < 3; e++)
			if (!(fabs(eig[e]) > 1e-12 * fabs(eig[2])))
				return -EDOM;
		/* b = -A^-1 v through the eigen decomposition already at hand. */
		for (int e = 0; e < 3; e++)
			vt[e] = (v[0 * 3 + e] * p[6] + v[1 * 3 + e] * p[7] + v[2 * 3 + e] * p[8]) / eig[e];
		for (int r = 0; r < 3; r++)
			b[r] = -(v[r * 3 + 0] * vt[0] + v[r * 3 + 1] * vt[1] + v[r * 3 + 2] * vt[2]);
		k = 1.0;
		for (int r = 0; r < 3; r++)
			for (int c = 0; c < 3; c++)
				k += b[r] * a[r][c] * b[c];
		for (int r = 0; r < 3; r++)
			for (int c = 0; c < 3; c++)
				a[r][c] /= k;
		return sym_sqrt_pd(a, w);
	}
}

/* Algebraic start; with robust options, refit once without rows whose geometric residual
 * exceeds 5 robust sigmas, so a few spikes cannot bend the start. */
static int algebraic_start(const double (*x)[3], size_t n, enum calib_method model,
			   const struct calib_fit_options *opt, double b[3], double w[3][3])
{
	double p[9], *r;
	unsigned char *keep;
	int rc = algebraic_solve(x, n, NULL, model, p);

	if (rc == 0)
		rc = algebraic_to_model(model, p, b, w);
	if (rc != 0 || opt->robust == CALIB_ROBUST_NONE)
		return rc;
	r = malloc(n * (sizeof(double) + 1));
	if (!r)
		return -ENOMEM;
	keep = (unsigned char *)(r + n);
	for (size_t i = 0; i < n; i++)
		r[i] = fabs(calib_fit_residual(model, b, w, x[i]));
	{
		double sigma = calib_fit_robust_sigma(r, n);

		if (isnan(sigma)) {
			free(r);
			return -ENOMEM;
		}
		for (size_t i = 0; i < n; i++)
			keep[i] = r[i] <= 5.0 * sigma;
	}
	if (algebraic_solve(x, n, keep, model, p) == 0) {
		double b2[3], w2[3][3];

		if (algebraic_to_model(model, p, b2, w2) == 0) {
			memcpy(b, b2, sizeof(b2));
			memcpy(w, w2, sizeof(w2));
		}
	}
	free(r);
	return 0;
}

static int fit_3d(enum calib_method model, const double (*raw)[3], size_t n,
		  const struct calib_fit_options *opt, struct calib_fit_result *res, struct error_info *err)
{
	struct normalisation nz;
	struct calib_refine_report rep;
	double (*x)[3] = NULL, b[3], w[3][3], det, field;
	int rc, need = calib_fit_parameter_count(model) + 1;

	memset(res, 0, sizeof(*res));
	res->method = model;
	res->sample_count = n;
	if (n < (size_t)need * 2)
		return error_info_set(err, -EINVAL,
				      "%s fit needs at least %d samples, got %zu: record longer while rotating the sensor",
				      calib_method_name(model), need * 2, n);
	rc = normalise(raw, n, &nz, &x, err);
	if (rc)
		return rc;
	{
		/* The algebraic answer is only a start: a strided subset is plenty. */
		size_t stride = n > 2 * COARSE_ROWS ? n / COARSE_ROWS : 1, m = (n + stride - 1) / stride;
		double (*xs)[3] = stride > 1 ? malloc(m * sizeof(*xs)) : x;

		if (!xs) {
			free(x);
			return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
		}
		for (size_t i = 0; stride > 1 && i < m; i++)
			memcpy(xs[i], x[i * stride], sizeof(xs[0]));
		rc = algebraic_start((const double (*)[3])xs, m, model, opt, b, w);
		if (rc == -EDOM && model != CALIB_METHOD_SPHERE) {
			/* Not an ellipsoid algebraically (sparse or noisy data): LM can still
			 * find one from the sphere start; the ladder judges the result. */
			rc = algebraic_start((const double (*)[3])xs, m, CALIB_METHOD_SPHERE, opt, b, w);
		}
		if (xs != x)
			free(xs);
	}
	if (rc) {
		free(x);
		return error_info_set(err, rc == -ENOMEM ? -ENOMEM : -EDOM,
				      "the %zu samples do not describe a closed surface (algebraic %s fit failed): "
				      "rotate the sensor through all orientations", n, calib_method_name(model));
	}
	rc = calib_fit_refine((const double (*)[3])x, n, model, opt, b, w, NULL, &rep);
	free(x);
	if (rc)
		return error_info_set(err, rc, "%s refinement diverged on %zu samples: the data do not "
				      "determine this model; try --method sphere or record a fuller tumble",
				      calib_method_name(model), n);
	/* Back to input units: x = (m - mean) / s, so W_raw = W / s, b_raw = mean + s b. */
	for (int r = 0; r < 3; r++) {
		res->model.offset[r] = nz.mean[r] + nz.scale * b[r];
		for (int c = 0; c < 3; c++)
			w[r][c] /= nz.scale;
	}
	det = mat3_determinant(w);
	{
		double check[3][3];

		if (!(det > 0.0) || sym_sqrt_pd(w, check) != 0)
			return error_info_set(err, -EDOM, "%s fit gave a matrix that is not positive definite: "
					      "the samples do not determine it; record a fuller tumble",
					      calib_method_name(model));
	}
	res->radius = 1.0 / cbrt(det);
	field = opt->expected_field > 0.0 ? opt->expected_field : res->radius;
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			res->model.matrix[r][c] = w[r][c] * field;
	res->field_reference = field;
	res->residual_rms = rep.rms * field;
	res->residual_rms_pct = rep.rms * 100.0;
	res->outlier_count = rep.outliers;
	res->iterations = rep.iterations;
	res->converged = rep.converged;
	res->condition_number = rep.condition_number;
	snprintf(res->reason, sizeof(res->reason), "%s fit requested", calib_method_name(model));
	return 0;
}

int calib_fit_ellipsoid(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
			struct calib_fit_result *res, struct error_info *err)
{
	return fit_3d(CALIB_METHOD_ELLIPSOID, raw, n, opt, res, err);
}

int calib_fit_diagonal(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		       struct calib_fit_result *res, struct error_info *err)
{
	return fit_3d(CALIB_METHOD_DIAGONAL, raw, n, opt, res, err);
}

int calib_fit_sphere(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err)
{
	return fit_3d(CALIB_METHOD_SPHERE, raw, n, opt, res, err);
}
