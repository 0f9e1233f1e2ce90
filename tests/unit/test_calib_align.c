/* test_calib_align: recovering a 0.5 deg magnetometer-to-accelerometer rotation from the
 * constancy of the dip angle over a synthetic tumble.
 *
 * Truth: uniformly random orientations R_i; a_i = R_i^T g (+ noise, some rows with linear
 * acceleration that must be skipped); the mag frame is rotated by R_mis from the accel
 * frame, m_i = S R_mis R_i^T M + h + noise. After the ellipsoid fit W = S^-1 the corrected
 * field is R_mis f, so the alignment must come out as R_mis^T, within 0.1 deg, and the dip
 * reference must be the true dip atan2(45, 20) = 66.04 deg. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/base/vec3.h"

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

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

static void random_rotation(double r[3][3])
{
	double q[4], n = 0.0;

	for (int i = 0; i < 4; i++) {
		q[i] = gaussian();
		n += q[i] * q[i];
	}
	n = sqrt(n);
	for (int i = 0; i < 4; i++)
		q[i] /= n;
	r[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
	r[0][1] = 2 * (q[1] * q[2] - q[0] * q[3]);
	r[0][2] = 2 * (q[1] * q[3] + q[0] * q[2]);
	r[1][0] = 2 * (q[1] * q[2] + q[0] * q[3]);
	r[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
	r[1][2] = 2 * (q[2] * q[3] - q[0] * q[1]);
	r[2][0] = 2 * (q[1] * q[3] - q[0] * q[2]);
	r[2][1] = 2 * (q[2] * q[3] + q[0] * q[1]);
	r[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
}

/* Angle (deg) of the rotation a * b. */
static double product_angle_deg(const double a[3][3], const double b[3][3])
{
	double p[3][3];

	mat3_mul(a, b, p);
	return acos(fmax(-1.0, fmin(1.0, (p[0][0] + p[1][1] + p[2][2] - 1.0) / 2.0))) * DEG_PER_RAD;
}

enum { N = 4000 };
static double mag[N][3], acc[N][3], corrected[N][3];

static void synth(const double mis[3][3], const double s[3][3], const double h[3], size_t *moving)
{
	/* World: x north, y west, z up (a right-handed up frame); field 20 uT north, 45 down. */
	const double field[3] = {20.0, 0.0, -45.0}, up[3] = {0.0, 0.0, STANDARD_GRAVITY_MPS2};

	*moving = 0;
	for (size_t i = 0; i < N; i++) {
		double r[3][3], f[3], t[3];

		random_rotation(r);
		mat3_mul_vec_transposed(r, up, acc[i]);
		mat3_mul_vec_transposed(r, field, f);
		mat3_mul_vec(mis, f, t);
		mat3_mul_vec(s, t, mag[i]);
		for (int a = 0; a < 3; a++) {
			mag[i][a] += h[a] + 0.3 * gaussian();
			acc[i][a] += 0.02 * gaussian();
		}
		if (i % 10 == 0) { /* a jolt: 2 m/s^2 of linear acceleration sideways */
			acc[i][0] += 2.0;
			(*moving)++;
		}
	}
}

static void test_direct_and_after_ellipsoid(void)
{
	double mis[3][3], mis_t[3][3], s[3][3] = {{1.08, 0.05, -0.03}, {0.05, 0.93, 0.04}, {-0.03, 0.04, 1.01}};
	const double h[3] = {30.0, -55.0, 12.0};
	struct calib_align_options opt;
	struct calib_alignment al;
	struct calib_fit_options fopt;
	struct calib_fit_result fit;
	struct error_info err;
	size_t moving;

	/* 0.5 deg about an oblique axis. */
	mat3_from_euler_zyx(0.3 * RAD_PER_DEG, -0.25 * RAD_PER_DEG, 0.3 * RAD_PER_DEG, mis);
	mat3_transpose(mis, mis_t);
	printf("true misalignment %.3f deg\n", product_angle_deg(mis, (const double[3][3]){{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}));
	synth(mis, s, h, &moving);

	calib_fit_options_defaults(&fopt);
	fopt.expected_field = sqrt(20.0 * 20.0 + 45.0 * 45.0);
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])mag, N, &fopt, &fit, &err), 0);
	for (size_t i = 0; i < N; i++)
		calib_model_apply(&fit.model, mag[i], corrected[i]);

	calib_align_options_defaults(&opt);
	CHECK_INT_EQ(calib_align_estimate((const double (*)[3])corrected, (const double (*)[3])acc, N, &opt, &al, &err), 0);
	printf("estimated %.3f deg (error vs truth %.4f deg), dip %.3f deg, dip std %.3f -> %.3f deg, %zu rows used\n",
	       al.angle_deg, product_angle_deg(al.matrix, mis), al.dip_reference_deg, al.dip_std_before_deg,
	       al.dip_std_after_deg, al.used);
	CHECK_MSG(product_angle_deg(al.matrix, mis) < 0.1, "residual rotation %.4f deg",
		  product_angle_deg(al.matrix, mis));
	CHECK_NEAR(al.angle_deg, product_angle_deg(mis_t, (const double[3][3]){{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}), 0.1);
	CHECK_NEAR(al.dip_reference_deg, atan2(45.0, 20.0) * DEG_PER_RAD, 0.05);
	CHECK(al.dip_std_after_deg < al.dip_std_before_deg);
	/* Rows whose jolt changed |a| are skipped; the rest of the jolted rows must be trimmed. */
	CHECK(al.used >= N - moving && al.used < N);
}

static void test_aligned_gives_identity_and_errors(void)
{
	double id3[3][3], s[3][3];
	const double h[3] = {0, 0, 0};
	struct calib_align_options opt;
	struct calib_alignment al;
	struct error_info err;
	size_t moving;

	mat3_identity(id3);
	mat3_identity(s);
	synth(id3, s, h, &moving);
	calib_align_options_defaults(&opt);
	CHECK_INT_EQ(calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, N, &opt, &al, &err), 0);
	CHECK_NEAR(al.angle_deg, 0.0, 0.05);
	/* Accel never near 1 g: refused with a reason. */
	for (size_t i = 0; i < N; i++)
		vec3_scale(acc[i], 0.5, acc[i]);
	CHECK(calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, N, &opt, &al, &err) == -EINVAL);
	CHECK(strstr(err.text, "1 g") != NULL);
	CHECK_NEAR(calib_dip_deg((const double[3]){20, 0, -45}, (const double[3]){0, 0, 9.8}), 66.0375, 1e-3);
}

int main(void)
{
	test_direct_and_after_ellipsoid();
	test_aligned_gives_identity_and_errors();
	return check_exit();
}
