/* test_calib_minmax: the baseline on data where it is exact (axis-aligned soft iron, a
 * dense tumble, no spikes) and where it is not (one spike). Truth is generated here. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/base/vec3.h"

enum { N = 20000 };
static double raw[N][3];

int main(void)
{
	const double h[3] = {-35.0, 12.0, 70.0}, gains[3] = {1.12, 0.9, 1.05};
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct error_info err;

	/* Deterministic dense spiral over the sphere so the extremes are hit closely. */
	for (int i = 0; i < N; i++) {
		double z = 1.0 - 2.0 * (i + 0.5) / N, phi = i * M_PI * (3.0 - sqrt(5.0)), rho = sqrt(1.0 - z * z);
		double f[3] = {48.0 * rho * cos(phi), 48.0 * rho * sin(phi), 48.0 * z};

		for (int a = 0; a < 3; a++)
			raw[i][a] = gains[a] * f[a] + h[a];
	}
	calib_fit_options_defaults(&opt);
	CHECK_INT_EQ(calib_fit_minmax((const double (*)[3])raw, N, &opt, &res, &err), 0);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(res.model.offset[a], h[a], 0.02);
	/* No expected field: output keeps the physical magnitude, the mean half-range. */
	CHECK_NEAR(res.field_reference, 48.0 * (gains[0] + gains[1] + gains[2]) / 3.0, 0.05);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(res.model.matrix[a][a] * gains[a] * 48.0, res.field_reference, 0.05);
	CHECK(res.residual_rms_pct < 0.1);

	opt.expected_field = 50.0;
	CHECK_INT_EQ(calib_fit_minmax((const double (*)[3])raw, N, &opt, &res, &err), 0);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(res.model.matrix[a][a], 50.0 / (48.0 * gains[a]), 0.001);

	/* One 60 uT spike on x moves the x offset by ~30 uT: the weakness the robust fit fixes. */
	raw[N / 2][0] = h[0] + gains[0] * 48.0 + 60.0;
	CHECK_INT_EQ(calib_fit_minmax((const double (*)[3])raw, N, &opt, &res, &err), 0);
	printf("minmax x offset with one spike: %.2f (truth %.2f)\n", res.model.offset[0], h[0]);
	CHECK(fabs(res.model.offset[0] - h[0]) > 5.0);
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &res, &err), 0);
	CHECK_NEAR(res.model.offset[0], h[0], 0.05);

	/* A flat axis cannot be scaled. */
	for (int i = 0; i < 100; i++)
		raw[i][0] = raw[i][1] = i, raw[i][2] = 3.0;
	CHECK(calib_fit_minmax((const double (*)[3])raw, 100, &opt, &res, &err) < 0);
	return check_exit();
}
