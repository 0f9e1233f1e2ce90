/* test_calib_align: the magnetometer-to-accelerometer rotation from the constancy of the dip
 * over a simulated hand tumble, an estimator that never makes things worse.
 *
 * Truth: a tumble at 100 Hz, the orientation turning smoothly (about 120 deg/s about a
 * wandering axis) and pausing; while the hand moves, linear accelerations like a hand's
 * (1.5 m/s^2 per axis, 0.7-3 Hz) and jolts; a_i = R_i^T (g + acc) + noise; the mag frame is
 * rotated by R_mis from the accel frame, m_i = S R_mis R_i^T M + h + noise. After the
 * ellipsoid fit W = S^-1 the corrected field is R_mis f.
 *   - 0.5 deg misalignment: the estimate is R_mis^T within 0.1 deg, its stated uncertainty
 *     covers the error (3 sigma), it is applied, and the dip reference is 66.04 deg (0.05).
 *   - no misalignment: any rotation would make headings worse; the estimator must refuse
 *     to apply its (noise) estimate, and say so.
 *   - the real CK-Explorer tumble (true misalignment 0.1-1.1 deg per issue 12): the estimate
 *     is within 1.1 deg + 3 sigma of zero, and is applied only if it lowers the held-out dip
 *     spread.
 *   - accelerometer never near 1 g: refused with a reason. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/recording/raw_csv_file.h"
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

static double rotation_angle_deg(const double a[3][3])
{
	double id3[3][3];

	mat3_identity(id3);
	return product_angle_deg(a, id3);
}

enum { N = 6000 };
static double mag[N][3], acc[N][3], corrected[N][3];

/* Rodrigues: I + sin K + (1 - cos) K^2 for the unit axis k. */
static void rotation_about(const double axis[3], double angle_rad, double r[3][3])
{
	double n = vec3_norm(axis), k[3] = {axis[0] / n, axis[1] / n, axis[2] / n}, k2[3][3];
	double kx[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};

	mat3_mul(kx, kx, k2);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			r[i][j] = (i == j) + sin(angle_rad) * kx[i][j] + (1.0 - cos(angle_rad)) * k2[i][j];
}

/* The tumble: 2 s turning, 1 s nearly still, repeated; the hand's accelerations while turning. */
static void synth(const double mis[3][3], const double s[3][3], const double h[3])
{
	/* World: x north, y west, z up; field 20 uT north, 45 down. */
	const double field[3] = {20.0, 0.0, -45.0}, g_up[3] = {0.0, 0.0, STANDARD_GRAVITY_MPS2};
	double r[3][3], axis[3] = {0.3, 1.0, 0.2};
	const double dt = 0.01;

	random_rotation(r);
	for (size_t i = 0; i < N; i++) {
		double t = (double)i * dt, f[3], w[3], sf[3], step[3][3];
		bool turning = fmod(t, 3.0) < 2.0;

		for (int a = 0; a < 3; a++)
			axis[a] += 0.05 * gaussian();
		rotation_about(axis, (turning ? 120.0 : 2.0) * RAD_PER_DEG * dt, step);
		mat3_mul(step, r, r);
		/* specific force in the world: gravity's reaction plus the hand's acceleration */
		memcpy(sf, g_up, sizeof(sf));
		if (turning)
			for (int a = 0; a < 3; a++)
				sf[a] += 1.5 * sin(2.0 * M_PI * (0.7 + 0.8 * a) * t + a) + (i % 37 == 0 ? 2.0 : 0.0);
		mat3_mul_vec_transposed(r, sf, acc[i]);
		mat3_mul_vec_transposed(r, field, f);
		mat3_mul_vec(mis, f, w);
		mat3_mul_vec(s, w, mag[i]);
		for (int a = 0; a < 3; a++) {
			mag[i][a] += h[a] + 0.3 * gaussian();
			acc[i][a] += 0.02 * gaussian();
		}
	}
}

static void test_misaligned_after_ellipsoid(void)
{
	double mis[3][3], mis_t[3][3], s[3][3] = {{1.08, 0.05, -0.03}, {0.05, 0.93, 0.04}, {-0.03, 0.04, 1.01}};
	const double h[3] = {30.0, -55.0, 12.0};
	struct calib_align_options opt;
	struct calib_alignment al;
	struct calib_fit_options fopt;
	struct calib_fit_result fit;
	struct error_info err;

	/* 0.5 deg about an oblique axis. */
	mat3_from_euler_zyx(0.3 * RAD_PER_DEG, -0.25 * RAD_PER_DEG, 0.3 * RAD_PER_DEG, mis);
	mat3_transpose(mis, mis_t);
	synth(mis, s, h);
	calib_fit_options_defaults(&fopt);
	fopt.expected_field = sqrt(20.0 * 20.0 + 45.0 * 45.0);
	CHECK_INT_EQ(calib_fit_ellipsoid((const double (*)[3])mag, N, &fopt, &fit, &err), 0);
	for (size_t i = 0; i < N; i++)
		calib_model_apply(&fit.model, mag[i], corrected[i]);

	calib_align_options_defaults(&opt);
	CHECK_INT_EQ(calib_align_estimate((const double (*)[3])corrected, (const double (*)[3])acc, N, &opt, &al, &err), 0);
	printf("true misalignment %.3f deg: %s; error vs truth %.4f deg, dip %.3f deg, %zu quasi-static rows\n",
	       rotation_angle_deg(mis), al.verdict, product_angle_deg(al.matrix, mis), al.dip_reference_deg, al.used);
	CHECK_MSG(product_angle_deg(al.matrix, mis) < 0.1, "residual rotation %.4f deg", product_angle_deg(al.matrix, mis));
	CHECK_MSG(product_angle_deg(al.matrix, mis) <= 3.0 * al.uncertainty_deg, "error %.4f deg, uncertainty %.4f",
		  product_angle_deg(al.matrix, mis), al.uncertainty_deg);
	CHECK_NEAR(al.angle_deg, rotation_angle_deg(mis_t), 0.1);
	CHECK(al.apply);
	CHECK_NEAR(al.dip_reference_deg, atan2(45.0, 20.0) * DEG_PER_RAD, 0.05);
	CHECK(al.cv_dip_std_after_deg < al.cv_dip_std_before_deg);
	/* The hand's accelerations are left out: fewer than half of the rows are quasi-static. */
	CHECK(al.used > N / 5 && al.used < N / 2);

	/* The gravity test alone (the old selection: any |a| near 1 g) lets the hand in. */
	opt.steady_std_mps2 = INFINITY;
	opt.max_step_deg = 180.0;
	CHECK_INT_EQ(calib_align_estimate((const double (*)[3])corrected, (const double (*)[3])acc, N, &opt, &al, &err), 0);
	printf("  with |a| near 1 g as the only test: %s, error vs truth %.4f deg over %zu rows\n", al.verdict,
	       product_angle_deg(al.matrix, mis), al.used);
}

static void test_refuses_worsening_rotation(void)
{
	double id3[3][3], s[3][3];
	const double h[3] = {0, 0, 0};
	struct calib_align_options opt;
	struct calib_alignment al;
	struct error_info err;

	mat3_identity(id3);
	mat3_identity(s);
	synth(id3, s, h);
	calib_align_options_defaults(&opt);
	CHECK_INT_EQ(calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, N, &opt, &al, &err), 0);
	printf("aligned sensor: %s\n", al.verdict);
	/* The truth is the identity: every rotation makes headings worse. */
	CHECK(!al.apply);
	CHECK(strstr(al.verdict, "not applied") != NULL);
	CHECK_NEAR(al.angle_deg, 0.0, 3.0 * al.uncertainty_deg + 0.02);
	CHECK_NEAR(al.dip_reference_deg, atan2(45.0, 20.0) * DEG_PER_RAD, 0.05);
	/* Accel never near 1 g: refused with a reason. */
	for (size_t i = 0; i < N; i++)
		vec3_scale(acc[i], 0.5, acc[i]);
	CHECK(calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, N, &opt, &al, &err) == -EINVAL);
	CHECK(strstr(err.text, "1 g") != NULL);
	CHECK_NEAR(calib_dip_deg((const double[3]){20, 0, -45}, (const double[3]){0, 0, 9.8}), 66.0375, 1e-3);
}

static void test_real_tumble(void)
{
	char path[512];
	struct raw_recording rec;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *res = calloc(1, sizeof(*res));
	struct error_info err;

	snprintf(path, sizeof(path), "%s/data/real/ck_explorer_acc_mag.csv", HEADINGD_SHARED_DIR);
	CHECK_MSG(raw_csv_read_file(path, &rec, &err) == 0, "%s", err.text);
	if (!res || rec.count == 0) {
		free(res);
		return;
	}
	calib_pipeline_options_defaults(&opt);
	CHECK_MSG(calib_pipeline_run(rec.samples, rec.count, &opt, res, &err) == 0, "%s", err.text);
	printf("ck_explorer: %s\n", res->alignment.verdict);
	CHECK(res->quality.has_alignment);
	CHECK(res->alignment.angle_deg <= 1.1 + 3.0 * res->alignment.uncertainty_deg);
	CHECK(res->alignment.uncertainty_deg > 0.0 && res->alignment.uncertainty_deg < 1.0);
	if (res->aligned)
		CHECK(res->alignment.cv_dip_std_after_deg < res->alignment.cv_dip_std_before_deg);
	else
		CHECK(rotation_angle_deg(res->calibration.mag_alignment) < 1e-9);
	raw_recording_free(&rec);
	free(res);
}

int main(void)
{
	test_misaligned_after_ellipsoid();
	test_refuses_worsening_rotation();
	test_real_tumble();
	return check_exit();
}
