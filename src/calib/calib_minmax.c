/* calib_minmax: the classic tumble calibration, kept as the baseline every other method is
 * measured against: per-axis offset (max+min)/2 and gain from (max-min).
 *
 * It is exact only for axis-aligned soft iron and outlier-free data: one spike moves an
 * extreme, and a rotated soft-iron ellipsoid's extremes do not lie on the axes. That is
 * the point of keeping it side by side with the ellipsoid fit. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/vec3.h"

int calib_fit_minmax(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err)
{
	double lo[3], hi[3], half[3], mean_half, field, sum2 = 0.0;

	memset(res, 0, sizeof(*res));
	res->method = CALIB_METHOD_MINMAX;
	res->sample_count = n;
	if (n < 6)
		return error_info_set(err, -EINVAL,
				      "minmax needs at least 6 samples, got %zu: record while tumbling the sensor", n);
	for (int a = 0; a < 3; a++) {
		lo[a] = INFINITY;
		hi[a] = -INFINITY;
	}
	for (size_t i = 0; i < n; i++) {
		for (int a = 0; a < 3; a++) {
			if (!isfinite(raw[i][a]))
				return error_info_set(err, -EINVAL,
						      "sample %zu has a non-finite value: drop or repair that row", i);
			lo[a] = fmin(lo[a], raw[i][a]);
			hi[a] = fmax(hi[a], raw[i][a]);
		}
	}
	for (int a = 0; a < 3; a++) {
		half[a] = (hi[a] - lo[a]) / 2.0;
		if (!(half[a] > 0.0))
			return error_info_set(err, -EDOM,
					      "axis %c never changes: minmax cannot scale it; tumble the sensor "
					      "through all orientations (or use --method planar for yaw-only data)",
					      "xyz"[a]);
		res->model.offset[a] = (hi[a] + lo[a]) / 2.0;
	}
	/* Half ranges are the semi-axes seen along each axis: their mean is the field
	 * magnitude, so unit gains times it keep the output in physical units. */
	mean_half = (half[0] + half[1] + half[2]) / 3.0;
	field = opt && opt->expected_field > 0.0 ? opt->expected_field : mean_half;
	mat3_identity(res->model.matrix);
	for (int a = 0; a < 3; a++)
		res->model.matrix[a][a] = field / half[a];
	res->radius = cbrt(half[0] * half[1] * half[2]);
	res->field_reference = field;
	for (size_t i = 0; i < n; i++) {
		double out[3];
		double r;

		calib_model_apply(&res->model, raw[i], out);
		r = vec3_norm(out) - field;
		sum2 += r * r;
	}
	res->residual_rms = sqrt(sum2 / n);
	res->residual_rms_pct = 100.0 * res->residual_rms / field;
	res->converged = true;
	snprintf(res->reason, sizeof(res->reason), "minmax requested (baseline: per-axis extremes)");
	return 0;
}
