/* test_calib_ellipsoid: the 9-parameter fit against a known synthetic host.
 *
 * Truth: raw = S f + h + noise, f the Earth field (50 uT) seen from uniformly random
 * orientations, h hard iron up to 80 uT, S a symmetric soft-iron matrix with +-15 % axes
 * rotated off the sensor axes, noise 0.3 uT per axis. The right answer is b = h,
 * W = S^-1 (output scaled to the 50 uT expected field). minmax runs on the same data as
 * the baseline and must be visibly worse. */
#include <math.h>
#include <stdint.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/base/vec3.h"

static uint64_t rng_state = 88172645463325252ull;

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

static void random_unit(double u[3])
{
	double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);

	u[0] = rho * cos(phi), u[1] = rho * sin(phi), u[2] = z;
}

/* S = R diag(gains) R^T with R from roll/pitch/yaw (degrees). */
static void soft_iron(const double gains[3], double roll, double pitch, double yaw, double s[3][3])
{
	double r[3][3];

	mat3_from_euler_zyx(roll * RAD_PER_DEG, pitch * RAD_PER_DEG, yaw * RAD_PER_DEG, r);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			s[i][j] = 0.0;
			for (int k = 0; k < 3; k++)
				s[i][j] += r[i][k] * gains[k] * r[j][k];
		}
}

static void inverse3(const double m[3][3], double out[3][3])
{
	double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
		     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
		     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			int a = (j + 1) % 3, b = (j + 2) % 3, c = (i + 1) % 3, d = (i + 2) % 3;

			out[i][j] = (m[a][c] * m[b][d] - m[a][d] * m[b][c]) / det;
		}
}

#define FIELD_UT 50.0

/* Fill n rows; truth[i] (may be NULL) gets the clean field f. */
static void synth(double (*raw)[3], double (*truth)[3], size_t n, const double s[3][3], const double h[3],
		  double noise_ut)
{
	for (size_t i = 0; i < n; i++) {
		double f[3], sf[3];

		random_unit(f);
		vec3_scale(f, FIELD_UT, f);
		mat3_mul_vec(s, f, sf);
		for (int a = 0; a < 3; a++)
			raw[i][a] = sf[a] + h[a] + noise_ut * gaussian();
		if (truth)
			memcpy(truth[i], f, sizeof(f));
	}
}

/* Worst angle (deg) between the corrected noise-free reading and the true field. */
static double worst_angle_deg(const struct calib_fit_result *res, const double (*truth)[3], size_t n,
			      const double s[3][3], const double h[3])
{
	double worst = 0.0;

	for (size_t i = 0; i < n; i++) {
		double raw[3], c[3], cr[3];

		mat3_mul_vec(s, truth[i], raw);
		vec3_add(raw, h, raw);
		calib_model_apply(&res->model, raw, c);
		vec3_cross(c, truth[i], cr);
		worst = fmax(worst, atan2(vec3_norm(cr), vec3_dot(c, truth[i])) * DEG_PER_RAD);
	}
	return worst;
}

static double max_matrix_error(const double a[3][3], const double b[3][3])
{
	double e = 0.0;

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			e = fmax(e, fabs(a[i][j] - b[i][j]));
	return e;
}

static void test_recovery_and_minmax_baseline(void)
{
	enum { N = 5000 };
	static double raw[N][3], truth[N][3];
	const double gains[3] = {1.15, 0.87, 1.04}, h[3] = {62.0, -80.0, 35.0};
	double s[3][3], w_true[3][3];
	struct calib_fit_options opt;
	struct calib_fit_result ell, mm;
	struct error_info err;
	double ell_angle, mm_angle;

	soft_iron(gains, 25.0, -35.0, 40.0, s);
	inverse3(s, w_true);
	synth(raw, truth, N, s, h, 0.3);
	calib_fit_options_defaults(&opt);
	opt.expected_field = FIELD_UT;

	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &ell, &err), 0);
	CHECK_INT_EQ(calib_fit_minmax((const double (*)[3])raw, N, &opt, &mm, &err), 0);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(ell.model.offset[a], h[a], 0.2);
	CHECK_MSG(max_matrix_error(ell.model.matrix, w_true) < 0.003, "W error %.5f",
		  max_matrix_error(ell.model.matrix, w_true));
	CHECK(ell.converged);
	CHECK_NEAR(ell.field_reference, FIELD_UT, 1e-12);
	/* Residual is the noise: 0.3 uT per axis projects to ~0.3 uT radially = 0.6 %. */
	CHECK_NEAR(ell.residual_rms, 0.3, 0.05);
	CHECK_NEAR(ell.radius, FIELD_UT * cbrt(gains[0] * gains[1] * gains[2]), 0.1);

	ell_angle = worst_angle_deg(&ell, (const double (*)[3])truth, N, s, h);
	mm_angle = worst_angle_deg(&mm, (const double (*)[3])truth, N, s, h);
	printf("rotated soft iron: ellipsoid worst direction error %.3f deg, minmax %.3f deg; "
	       "residual %.3f %% vs %.3f %%; b error %.3f uT vs %.3f uT\n",
	       ell_angle, mm_angle, ell.residual_rms_pct, mm.residual_rms_pct,
	       fabs(ell.model.offset[0] - h[0]), fabs(mm.model.offset[0] - h[0]));
	CHECK_MSG(ell_angle < 0.1, "ellipsoid direction error %.3f deg", ell_angle);
	CHECK_MSG(mm_angle > 1.0, "minmax should be visibly worse on rotated soft iron: %.3f deg", mm_angle);
	CHECK(mm.residual_rms_pct > 3.0 * ell.residual_rms_pct);
	CHECK(max_matrix_error(mm.model.matrix, w_true) > 10.0 * max_matrix_error(ell.model.matrix, w_true));
}

static void test_outliers(void)
{
	enum { N = 4000 };
	static double raw[N][3];
	static unsigned char spiked[N];
	const double gains[3] = {0.9, 1.12, 1.0}, h[3] = {-40.0, 20.0, 75.0};
	double s[3][3], w_true[3][3];
	struct calib_fit_options opt;
	struct calib_fit_result res, plain;
	struct error_info err;
	size_t spikes = 0;

	soft_iron(gains, -10.0, 30.0, 70.0, s);
	inverse3(s, w_true);
	synth(raw, NULL, N, s, h, 0.3);
	for (size_t i = 0; i < N; i++) {
		/* 5 % spikes: a motor or a bit error adds 20-100 uT in a random direction. */
		spiked[i] = uniform01() < 0.05;
		if (spiked[i]) {
			double u[3];

			random_unit(u);
			vec3_scale(u, 20.0 + 80.0 * uniform01(), u);
			vec3_add(raw[i], u, raw[i]);
			spikes++;
		}
	}
	calib_fit_options_defaults(&opt);
	opt.expected_field = FIELD_UT;
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &res, &err), 0);
	opt.robust = CALIB_ROBUST_NONE;
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &plain, &err), 0);
	printf("spikes %zu: robust b error (%.3f, %.3f, %.3f) uT, %zu outliers; plain LS b error %.3f uT\n",
	       spikes, res.model.offset[0] - h[0], res.model.offset[1] - h[1], res.model.offset[2] - h[2],
	       res.outlier_count, vec3_norm((double[3]){plain.model.offset[0] - h[0],
							 plain.model.offset[1] - h[1], plain.model.offset[2] - h[2]}));
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(res.model.offset[a], h[a], 0.2);
	CHECK(max_matrix_error(res.model.matrix, w_true) < 0.004);
	/* Most spikes rejected (small ones near the surface are harmless and may stay),
	 * few clean rows lost. */
	CHECK_MSG(res.outlier_count >= spikes * 8 / 10 && res.outlier_count <= spikes + N / 100,
		  "outliers %zu of %zu spikes", res.outlier_count, spikes);
	CHECK_NEAR(res.residual_rms, 0.3, 0.06);
}

static void test_speed_10k(void)
{
	enum { N = 10000 };
	static double raw[N][3];
	const double gains[3] = {1.1, 0.9, 1.0}, h[3] = {10.0, 20.0, -30.0};
	double s[3][3];
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct timespec t0, t1;
	double ms;

	soft_iron(gains, 5.0, 10.0, 15.0, s);
	synth(raw, NULL, N, s, h, 0.3);
	calib_fit_options_defaults(&opt);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &res, NULL), 0);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6;
	/* Timing is reported, not asserted (sanitizer builds are 10x slower); the benchmark
	 * tools/bench_calibration checks the 20 ms target. */
	printf("10k-sample ellipsoid fit: %.2f ms, %d iterations\n", ms, res.iterations);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(res.model.offset[a], h[a], 0.2);
}

static void test_errors(void)
{
	double raw[5][3] = {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
	static double same[100][3];
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct error_info err;
	enum calib_method m;

	calib_fit_options_defaults(&opt);
	CHECK(calib_fit_ellipsoid((const double (*)[3])raw, 5, &opt, &res, &err) == -EINVAL);
	CHECK(strstr(err.text, "samples") != NULL);
	for (int i = 0; i < 100; i++)
		same[i][0] = same[i][1] = same[i][2] = 7.0;
	CHECK(calib_fit_ellipsoid((const double (*)[3])same, 100, &opt, &res, &err) == -EDOM);
	same[3][1] = NAN;
	CHECK(calib_fit_ellipsoid((const double (*)[3])same, 100, &opt, &res, &err) == -EINVAL);
	CHECK_INT_EQ(calib_method_parse("ellipsoid", &m), 0);
	CHECK_INT_EQ(m, CALIB_METHOD_ELLIPSOID);
	CHECK(calib_method_parse("bogus", &m) == -EINVAL);
	CHECK(strcmp(calib_method_name(CALIB_METHOD_PLANAR), "planar") == 0);
}

int main(void)
{
	test_recovery_and_minmax_baseline();
	test_outliers();
	test_speed_10k();
	test_errors();
	return check_exit();
}
