/* calib_refine: the geometric Levenberg-Marquardt refinement every fit with an offset and a
 * symmetric W shares (ellipsoid, diagonal, sphere, planar): the residual |W (x - b)| - 1 in
 * normalised units, IRLS robust weights (Huber to converge, then Tukey so that spikes drop
 * out), coarse-to-fine over the rows (see calib_refine.h). */
#include "calib_refine.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

#define LM_MAX_PARAMS 9
#define HUBER_K 1.345
#define TUKEY_C 4.685
#define MAD_TO_SIGMA 1.4826
/* Residuals below this (normalised units, ~1e-6 of the radius) are noise-free data:
 * keep the robust scale from collapsing to zero. */
#define SIGMA_FLOOR 1e-6
/* LM iterations run on about this many rows; the rest only join the final polish. */
#define COARSE_ROWS 1500
#define FINE_ITERATIONS 4

/* ---- parameter vectors: q (free) <-> b, W ---- */

int calib_fit_parameter_count(enum calib_method model)
{
	switch (model) {
	case CALIB_METHOD_ELLIPSOID: return 9;
	case CALIB_METHOD_DIAGONAL: return 6;
	case CALIB_METHOD_SPHERE: return 4;
	case CALIB_METHOD_PLANAR: return 5;
	default: return 0;
	}
}

static void params_pack(enum calib_method model, const double b[3], const double w[3][3], double *q)
{
	switch (model) {
	case CALIB_METHOD_ELLIPSOID:
		q[0] = b[0], q[1] = b[1], q[2] = b[2];
		q[3] = w[0][0], q[4] = w[1][1], q[5] = w[2][2];
		q[6] = w[0][1], q[7] = w[0][2], q[8] = w[1][2];
		break;
	case CALIB_METHOD_DIAGONAL:
		q[0] = b[0], q[1] = b[1], q[2] = b[2];
		q[3] = w[0][0], q[4] = w[1][1], q[5] = w[2][2];
		break;
	case CALIB_METHOD_SPHERE:
		q[0] = b[0], q[1] = b[1], q[2] = b[2];
		q[3] = (w[0][0] + w[1][1] + w[2][2]) / 3.0;
		break;
	case CALIB_METHOD_PLANAR:
		q[0] = b[0], q[1] = b[1];
		q[2] = w[0][0], q[3] = w[1][1], q[4] = w[0][1];
		break;
	default:
		break;
	}
}

static void params_unpack(enum calib_method model, const double *q, double b[3], double w[3][3])
{
	memset(w, 0, 9 * sizeof(double));
	switch (model) {
	case CALIB_METHOD_ELLIPSOID:
		b[0] = q[0], b[1] = q[1], b[2] = q[2];
		w[0][0] = q[3], w[1][1] = q[4], w[2][2] = q[5];
		w[0][1] = w[1][0] = q[6];
		w[0][2] = w[2][0] = q[7];
		w[1][2] = w[2][1] = q[8];
		break;
	case CALIB_METHOD_DIAGONAL:
		b[0] = q[0], b[1] = q[1], b[2] = q[2];
		w[0][0] = q[3], w[1][1] = q[4], w[2][2] = q[5];
		break;
	case CALIB_METHOD_SPHERE:
		b[0] = q[0], b[1] = q[1], b[2] = q[2];
		w[0][0] = w[1][1] = w[2][2] = q[3];
		break;
	case CALIB_METHOD_PLANAR:
		b[0] = q[0], b[1] = q[1], b[2] = 0.0;
		w[0][0] = q[2], w[1][1] = q[3], w[2][2] = 1.0;
		w[0][1] = w[1][0] = q[4];
		break;
	default:
		break;
	}
}

/* Residual |W (x - b)| - 1 and, when jac is non-NULL, its gradient in the model's q. */
static double residual_jacobian(enum calib_method model, const double b[3], const double w[3][3],
				const double x[3], double *jac)
{
	double d[3], u[3], wu[3], norm, full[9];

	vec3_sub(x, b, d);
	if (model == CALIB_METHOD_PLANAR)
		d[2] = 0.0;
	mat3_mul_vec(w, d, u);
	if (model == CALIB_METHOD_PLANAR)
		u[2] = 0.0;
	norm = vec3_norm(u);
	if (!jac)
		return norm - 1.0;
	if (norm <= 0.0)
		norm = 1e-300;
	mat3_mul_vec(w, u, wu);
	for (int i = 0; i < 3; i++)
		full[i] = -wu[i] / norm;          /* d r / d b */
	full[3] = u[0] * d[0] / norm;             /* d r / d W00, W11, W22 */
	full[4] = u[1] * d[1] / norm;
	full[5] = u[2] * d[2] / norm;
	full[6] = (u[0] * d[1] + u[1] * d[0]) / norm; /* W01, W02, W12 (each appears twice) */
	full[7] = (u[0] * d[2] + u[2] * d[0]) / norm;
	full[8] = (u[1] * d[2] + u[2] * d[1]) / norm;
	switch (model) {
	case CALIB_METHOD_ELLIPSOID:
		memcpy(jac, full, sizeof(full));
		break;
	case CALIB_METHOD_DIAGONAL:
		memcpy(jac, full, 6 * sizeof(double));
		break;
	case CALIB_METHOD_SPHERE:
		memcpy(jac, full, 3 * sizeof(double));
		jac[3] = full[3] + full[4] + full[5];
		break;
	case CALIB_METHOD_PLANAR:
		jac[0] = full[0], jac[1] = full[1];
		jac[2] = full[3], jac[3] = full[4], jac[4] = full[6];
		break;
	default:
		break;
	}
	return norm - 1.0;
}

/* k-th smallest of v[0..n-1] (reorders v): Hoare selection, expected O(n). */
static double select_kth(double *v, size_t n, size_t k)
{
	ptrdiff_t lo = 0, hi = (ptrdiff_t)n - 1, kk = (ptrdiff_t)k;

	while (lo < hi) {
		double pivot = v[lo + (hi - lo) / 2];
		ptrdiff_t i = lo, j = hi;

		while (i <= j) {
			while (v[i] < pivot)
				i++;
			while (v[j] > pivot)
				j--;
			if (i <= j) {
				double t = v[i];

				v[i++] = v[j];
				v[j--] = t;
			}
		}
		if (kk <= j)
			hi = j;
		else if (kk >= i)
			lo = i;
		else
			break;
	}
	return v[kk];
}

enum weight_kind { WEIGHT_NONE, WEIGHT_HUBER, WEIGHT_TUKEY };

static double robust_weight(enum weight_kind kind, double r, double sigma)
{
	double a = fabs(r), t;

	switch (kind) {
	case WEIGHT_HUBER:
		return a <= HUBER_K * sigma ? 1.0 : HUBER_K * sigma / a;
	case WEIGHT_TUKEY:
		if (a >= TUKEY_C * sigma)
			return 0.0;
		t = a / (TUKEY_C * sigma);
		return (1.0 - t * t) * (1.0 - t * t);
	default:
		return 1.0;
	}
}

struct lm_work {
	const double (*x)[3];
	size_t n, stride, used;
	enum calib_method model;
	int k;
	double *resid;    /* used entries */
	double *weight;   /* used entries */
	double *scratch;  /* used entries */
};

static double robust_sigma(struct lm_work *lw)
{
	for (size_t i = 0; i < lw->used; i++)
		lw->scratch[i] = fabs(lw->resid[i]);
	return fmax(SIGMA_FLOOR, MAD_TO_SIGMA * select_kth(lw->scratch, lw->used, lw->used / 2));
}

static double weighted_cost(const struct lm_work *lw, const double *q)
{
	double b[3], w[3][3], cost = 0.0;

	params_unpack(lw->model, q, b, w);
	for (size_t i = 0, row = 0; i < lw->used; i++, row += lw->stride) {
		double r = residual_jacobian(lw->model, b, w, lw->x[row], NULL);

		cost += lw->weight[i] * r * r;
	}
	return cost;
}

/* Normal equations H = sum w J J^T, g = sum w J r at q (weights already set). */
static double build_normal(const struct lm_work *lw, const double *q, double *h, double *g)
{
	double b[3], w[3][3], cost = 0.0;
	int k = lw->k;

	params_unpack(lw->model, q, b, w);
	memset(h, 0, (size_t)(k * k) * sizeof(double));
	memset(g, 0, (size_t)k * sizeof(double));
	for (size_t i = 0, row = 0; i < lw->used; i++, row += lw->stride) {
		double jac[LM_MAX_PARAMS], wt = lw->weight[i], r;

		if (wt <= 0.0)
			continue;
		r = residual_jacobian(lw->model, b, w, lw->x[row], jac);
		cost += wt * r * r;
		for (int a = 0; a < k; a++) {
			double wj = wt * jac[a];

			g[a] += wj * r;
			for (int c = a; c < k; c++)
				h[a * k + c] += wj * jac[c];
		}
	}
	for (int a = 0; a < k; a++)
		for (int c = 0; c < a; c++)
			h[a * k + c] = h[c * k + a];
	return cost;
}

static void update_residuals(struct lm_work *lw, const double *q)
{
	double b[3], w[3][3];

	params_unpack(lw->model, q, b, w);
	for (size_t i = 0, row = 0; i < lw->used; i++, row += lw->stride)
		lw->resid[i] = residual_jacobian(lw->model, b, w, lw->x[row], NULL);
}

static double condition_of(const double *h, int k)
{
	double copy[LM_MAX_PARAMS * LM_MAX_PARAMS], eig[LM_MAX_PARAMS];

	memcpy(copy, h, (size_t)(k * k) * sizeof(double));
	if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', k, copy, k, eig) != 0)
		return INFINITY;
	if (eig[0] <= 0.0)
		return INFINITY;
	return eig[k - 1] / eig[0];
}

/* One robust phase of IRLS-LM. Returns iterations used, or -EDOM. */
/* freeze: weights from the start only (plain weighted LM, converges quadratically);
 * otherwise IRLS, re-weighting every iteration. */
static int lm_phase(struct lm_work *lw, enum weight_kind kind, int max_iter, bool freeze, double *q,
		    bool *converged)
{
	double h[LM_MAX_PARAMS * LM_MAX_PARAMS], g[LM_MAX_PARAMS], lambda = 1e-3;
	int k = lw->k, it;

	*converged = false;
	for (it = 0; it < max_iter; it++) {
		double cost, sigma = 1.0;
		bool accepted = false, tiny = false;

		if (it == 0 || !freeze) {
			update_residuals(lw, q);
			if (kind != WEIGHT_NONE)
				sigma = robust_sigma(lw);
			for (size_t i = 0; i < lw->used; i++)
				lw->weight[i] = robust_weight(kind, lw->resid[i], sigma);
		}
		cost = build_normal(lw, q, h, g);
		for (int tries = 0; tries < 12 && !accepted; tries++) {
			double a[LM_MAX_PARAMS * LM_MAX_PARAMS], step[LM_MAX_PARAMS], trial[LM_MAX_PARAMS];
			double step_max = 0.0, q_max = 0.0, trial_cost;

			memcpy(a, h, sizeof(a));
			for (int d = 0; d < k; d++) {
				a[d * k + d] += lambda * h[d * k + d] + 1e-15;
				step[d] = -g[d];
			}
			if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', k, 1, a, k, step, 1) != 0) {
				lambda *= 10.0;
				continue;
			}
			for (int d = 0; d < k; d++) {
				if (!isfinite(step[d]))
					return -EDOM;
				trial[d] = q[d] + step[d];
				step_max = fmax(step_max, fabs(step[d]));
				q_max = fmax(q_max, fabs(q[d]));
			}
			trial_cost = weighted_cost(lw, trial);
			if (trial_cost <= cost) {
				accepted = true;
				tiny = step_max < 1e-6 * (1.0 + q_max) || cost - trial_cost <= 1e-10 * cost;
				memcpy(q, trial, (size_t)k * sizeof(double));
				lambda = fmax(lambda / 10.0, 1e-12);
			} else {
				lambda *= 10.0;
			}
		}
		if (!accepted || tiny) {
			*converged = true;
			return it + 1;
		}
	}
	return it;
}

int calib_fit_refine(const double (*x)[3], size_t n, enum calib_method model,
		     const struct calib_fit_options *opt, double b[3], double w[3][3],
		     double *weights_out, struct calib_refine_report *rep)
{
	struct lm_work lw = {.x = x, .n = n, .model = model, .k = calib_fit_parameter_count(model)};
	double q[LM_MAX_PARAMS], h[LM_MAX_PARAMS * LM_MAX_PARAMS], g[LM_MAX_PARAMS];
	double sigma = 1.0, sum2 = 0.0;
	enum weight_kind final_kind = WEIGHT_NONE;
	size_t inliers = 0;
	bool converged = false, fine_pass;
	int used_iterations = 0, rc = 0, max_iter = opt->max_iterations > 0 ? opt->max_iterations : 30;

	memset(rep, 0, sizeof(*rep));
	if (lw.k == 0 || n < (size_t)lw.k + 1)
		return -EINVAL;
	/* Coarse to fine: the robust phases run on an evenly strided subset (the answer is
	 * statistically the same, the cost is not), then one short polish over every row. */
	if (opt->max_samples > 0)
		lw.stride = n > opt->max_samples ? n / opt->max_samples : 1;
	else
		lw.stride = n > 2 * COARSE_ROWS ? n / COARSE_ROWS : 1;
	fine_pass = opt->max_samples == 0 && lw.stride > 1;
	lw.used = (n + lw.stride - 1) / lw.stride;
	lw.resid = malloc(3 * n * sizeof(double));
	if (!lw.resid)
		return -ENOMEM;
	lw.weight = lw.resid + n;
	lw.scratch = lw.weight + n;
	params_pack(model, b, w, q);

	if (opt->robust == CALIB_ROBUST_NONE) {
		rc = lm_phase(&lw, WEIGHT_NONE, max_iter, false, q, &converged);
	} else {
		rc = lm_phase(&lw, WEIGHT_HUBER, max_iter, false, q, &converged);
		final_kind = WEIGHT_HUBER;
		if (rc >= 0 && opt->robust == CALIB_ROBUST_TUKEY) {
			used_iterations += rc;
			rc = lm_phase(&lw, WEIGHT_TUKEY, max_iter, false, q, &converged);
			final_kind = WEIGHT_TUKEY;
		}
	}
	if (rc < 0)
		goto out;
	used_iterations += rc;
	if (fine_pass) {
		lw.stride = 1;
		lw.used = n;
		rc = lm_phase(&lw, final_kind, FINE_ITERATIONS, true, q, &converged);
		if (rc < 0)
			goto out;
		used_iterations += rc;
	}

	/* Final weights over every row with the robust scale of the rows LM used. */
	update_residuals(&lw, q);
	if (final_kind != WEIGHT_NONE)
		sigma = robust_sigma(&lw);
	params_unpack(model, q, b, w);
	for (size_t row = 0; row < n; row++) {
		double r = residual_jacobian(model, b, w, x[row], NULL);
		double wt = robust_weight(final_kind, r, sigma);

		if (weights_out)
			weights_out[row] = wt;
		if (wt > 0.0) {
			sum2 += r * r;
			inliers++;
		} else {
			rep->outliers++;
		}
	}
	for (size_t i = 0; i < lw.used; i++)
		lw.weight[i] = robust_weight(final_kind, lw.resid[i], sigma) > 0.0 ? 1.0 : 0.0;
	build_normal(&lw, q, h, g);
	rep->condition_number = condition_of(h, lw.k);
	rep->iterations = used_iterations;
	rep->converged = converged;
	rep->rms = inliers ? sqrt(sum2 / inliers) : 0.0;
	rc = 0;
	for (int d = 0; d < lw.k; d++)
		if (!isfinite(q[d]))
			rc = -EDOM;
out:
	free(lw.resid);
	return rc;
}


double calib_fit_residual(enum calib_method model, const double b[3], const double w[3][3], const double x[3])
{
	return residual_jacobian(model, b, w, x, NULL);
}

double calib_fit_robust_sigma(const double *abs_residuals, size_t n)
{
	double *copy = malloc((n + 1) * sizeof(double));
	double sigma;

	if (!copy || n == 0) {
		free(copy);
		return NAN;
	}
	memcpy(copy, abs_residuals, n * sizeof(double));
	sigma = fmax(SIGMA_FLOOR, MAD_TO_SIGMA * select_kth(copy, n, n / 2));
	free(copy);
	return sigma;
}
