/* calib_align: the magnetometer-to-accelerometer rotation the ellipsoid cannot see
 * (calib_fit.h).
 *
 * W is symmetric, so any rotation of the magnetometer frame relative to the accelerometer
 * (mounting, die placement, non-orthogonality's antisymmetric part) survives the ellipsoid
 * fit untouched, and tilt compensation turns it straight into heading error. The Earth
 * field and gravity keep a fixed angle between them wherever the sensor points, so over a
 * tumble the dip between A m and a must be constant: we pick the small rotation A that
 * minimises the variance of cos(angle(A m_i, a_i)) about its mean (Gauss-Newton over a
 * rotation vector, left-multiplied updates, dgels for each step). Rows whose |a| is far
 * from 1 g are moving and would report a wrong vertical, so they are left out. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

void calib_align_options_defaults(struct calib_align_options *opt)
{
	opt->gravity_tolerance_mps2 = 0.5;
	opt->max_angle_deg = 10.0;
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

int calib_align_estimate(const double (*m)[3], const double (*a)[3], size_t n,
			 const struct calib_align_options *opt, struct calib_alignment *out,
			 struct error_info *err)
{
	size_t *rows, used = 0, kept = 0;
	double *jac, *res, *scratch, rot[3][3];
	int it, rc = 0;

	memset(out, 0, sizeof(*out));
	mat3_identity(out->matrix);
	rows = malloc(n * sizeof(*rows) + 1);
	jac = malloc(5 * n * sizeof(double) + 1); /* separate: doubles need their own alignment */
	if (!rows || !jac) {
		free(rows);
		free(jac);
		return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
	}
	res = jac + 3 * n;
	scratch = res + n;
	for (size_t i = 0; i < n; i++) {
		double na = vec3_norm(a[i]), nm = vec3_norm(m[i]);

		if (fabs(na - STANDARD_GRAVITY_MPS2) <= opt->gravity_tolerance_mps2 && nm > 0.0 && isfinite(nm))
			rows[used++] = i;
	}
	out->used = used;
	if (used < 50) {
		free(rows);
		free(jac);
		return error_info_set(err, -EINVAL,
				      "only %zu samples with |a| within %.2f m/s^2 of 1 g: alignment needs a slow "
				      "tumble with the accelerometer recorded; hold still between turns",
				      used, opt->gravity_tolerance_mps2);
	}
	mat3_identity(rot);
	out->dip_std_before_deg = dip_std_deg(m, a, rows, used, rot, NULL);
	for (it = 0; it < opt->max_iterations; it++) {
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
		if (kept < 20 || LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)kept, 3, 1, jac, 3, res, 1) != 0) {
			rc = error_info_set(err, -EDOM, "alignment is not determined by these samples: the "
					    "tumble must cover many orientations");
			break;
		}
		memcpy(step, res, sizeof(step));
		if (!(isfinite(step[0]) && isfinite(step[1]) && isfinite(step[2]))) {
			rc = error_info_set(err, -EDOM, "alignment step diverged: record a fuller tumble");
			break;
		}
		rotation_from_vector(step, delta);
		mat3_mul(delta, rot, rot);
		if (vec3_norm(step) < 1e-10)
			break;
	}
	if (rc == 0) {
		vector_from_rotation(rot, out->rotation_vector_rad);
		out->angle_deg = vec3_norm(out->rotation_vector_rad) * DEG_PER_RAD;
		if (!(out->angle_deg <= opt->max_angle_deg)) {
			rc = error_info_set(err, -EDOM,
					    "estimated magnetometer-to-accelerometer rotation %.1f deg exceeds %.1f deg: "
					    "check the axis remap of one of the sensors", out->angle_deg,
					    opt->max_angle_deg);
		} else {
			memcpy(out->matrix, rot, sizeof(rot));
			out->dip_std_after_deg = dip_std_deg(m, a, rows, used, rot, &out->dip_reference_deg);
			out->iterations = it + 1;
		}
	}
	free(rows);
	free(jac);
	return rc;
}
