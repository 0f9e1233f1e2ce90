/* test_calib_ladder: method auto on synthetic distributions with a known answer.
 *   full tumble            -> ellipsoid, b recovered;
 *   yaw only (level robot) -> planar with a reason, horizontal offsets recovered, z left alone;
 *   six-position accel     -> offset + per-axis scale at 9.80665 m/s^2. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/base/vec3.h"

static uint64_t rng_state = 0xC0FFEE1234567ull;

static double uniform01(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return ((double)(rng_state >> 11) + 0.5) / 9007199254740992.0;
}

static double gaussian(void)
{
	return sqrt(-2.0 * log(uniform01())) * cos(2.0 * M_PI * uniform01());
}

enum { N = 3000 };
static double raw[N][3];

int main(void)
{
	const double h[3] = {25.0, -60.0, 40.0};
	const double s_diag[3] = {1.1, 0.92, 1.0};
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct calib_identifiability id;
	struct error_info err;

	/* Full tumble, axis-aligned soft iron. */
	for (int i = 0; i < N; i++) {
		double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);
		double f[3] = {50.0 * rho * cos(phi), 50.0 * rho * sin(phi), 50.0 * z};

		for (int a = 0; a < 3; a++)
			raw[i][a] = s_diag[a] * f[a] + h[a] + 0.3 * gaussian();
	}
	calib_fit_options_defaults(&opt);
	opt.expected_field = 50.0;
	CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &opt, &res, &err), 0);
	CHECK_INT_EQ(res.method, CALIB_METHOD_ELLIPSOID);
	CHECK(strstr(res.reason, "used ellipsoid") != NULL);
	for (int a = 0; a < 3; a++) {
		CHECK_NEAR(res.model.offset[a], h[a], 0.2);
		CHECK_NEAR(res.model.matrix[a][a], 1.0 / s_diag[a], 0.005);
	}
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	CHECK(id.direction_eig[0] > 0.25 && id.coverage > 0.9);

	/* A level robot turning in place: the field's horizontal 20 uT circles, z = -45 constant
	 * (plus noise and a few degrees of rocking). */
	for (int i = 0; i < N; i++) {
		double yaw = 2.0 * M_PI * i / N * 3.0, tilt = 2.0 * RAD_PER_DEG * sin(i * 0.05);
		double f[3] = {20.0 * cos(yaw), -20.0 * sin(yaw), -45.0};

		f[0] += -45.0 * tilt; /* small pitch moves part of the vertical into x */
		for (int a = 0; a < 3; a++)
			raw[i][a] = s_diag[a] * f[a] + h[a] + 0.3 * gaussian();
	}
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	CHECK_INT_EQ(id.richest, CALIB_METHOD_PLANAR);
	CHECK(id.spread_ratio < 0.2);
	CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &opt, &res, &err), 0);
	printf("yaw only: %s; b = (%.2f, %.2f, %.2f)\n", res.reason, res.model.offset[0], res.model.offset[1],
	       res.model.offset[2]);
	CHECK_INT_EQ(res.method, CALIB_METHOD_PLANAR);
	CHECK(strstr(res.reason, "plane") != NULL);
	CHECK(res.has_plane && fabs(res.plane_normal[2]) > 0.999);
	/* Horizontal offsets recovered (the rocking biases x a little), z left alone. */
	CHECK_NEAR(res.model.offset[0], h[0], 1.5);
	CHECK_NEAR(res.model.offset[1], h[1], 0.5);
	CHECK_NEAR(res.model.offset[2], 0.0, 1e-9);
	CHECK_NEAR(res.model.matrix[2][2], 1.0, 1e-9);
	/* In-plane scale ratio restored: corrected x and y semi-axes equal within 1 %. */
	CHECK_NEAR(res.model.matrix[0][0] * s_diag[0] / (res.model.matrix[1][1] * s_diag[1]), 1.0, 0.01);
	/* Forcing the full ellipsoid on the same ring is what the ladder avoids: it either fails
	 * or returns an implausible matrix. */
	{
		struct calib_fit_result forced;
		int rc = calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &forced, &err);

		if (rc == 0)
			printf("forced ellipsoid on a ring: z offset %.1f (truth %.1f)\n", forced.model.offset[2], h[2]);
		CHECK(rc != 0 || fabs(forced.model.offset[2] - h[2]) > 1.0 || forced.condition_number > 1e6);
	}

	/* Six-position accelerometer data: each axis up and down, 200 samples each. */
	{
		const double bias[3] = {0.15, -0.2, 0.3}, scale[3] = {1.02, 0.98, 1.01};
		struct calib_fit_result acc;

		for (int i = 0; i < 1200; i++) {
			int pose = i / 200, axis = pose / 2;
			double g[3] = {0, 0, 0};

			g[axis] = (pose % 2 ? -1.0 : 1.0) * STANDARD_GRAVITY_MPS2;
			for (int a = 0; a < 3; a++)
				raw[i][a] = scale[a] * g[a] + bias[a] + 0.01 * gaussian();
		}
		calib_fit_options_defaults(&opt);
		CHECK_INT_EQ(calib_accel_fit((const double (*)[3])raw, 1200, &opt, &acc, &err), 0);
		CHECK_INT_EQ(acc.method, CALIB_METHOD_DIAGONAL);
		CHECK(strstr(acc.reason, "six-position") != NULL);
		CHECK_NEAR(acc.field_reference, STANDARD_GRAVITY_MPS2, 1e-12);
		for (int a = 0; a < 3; a++) {
			CHECK_NEAR(acc.model.offset[a], bias[a], 0.005);
			CHECK_NEAR(acc.model.matrix[a][a], 1.0 / scale[a], 0.002);
		}
	}
	/* Too few samples: an error that says so, not a crash. */
	CHECK(calib_fit_auto((const double (*)[3])raw, 5, &opt, &res, &err) < 0);
	CHECK(strstr(err.text, "samples") != NULL);
	return check_exit();
}
