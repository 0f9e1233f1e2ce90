/* test_mount: axis remap parsing and boresight rotation recover the body heading from a
 * sensor mounted in another orientation (ground truth per frames.h). */
#include <errno.h>
#include <math.h>

#include "check.h"
#include "headingd/engine/mount.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

static const double field_ned_ut[3] = {20.0, 0.0, 45.0};
static const double gravity_ned_mps2[3] = {0.0, 0.0, -STANDARD_GRAVITY_MPS2};

static void ned_to_body_flu(const double ned[3], double h_deg, double p_deg, double r_deg, double flu[3])
{
	double r[3][3];

	mat3_from_euler_zyx(r_deg * RAD_PER_DEG, p_deg * RAD_PER_DEG, h_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, ned, flu);
	flu[1] = -flu[1];
	flu[2] = -flu[2];
}

/* The full sensor->body matrix of a mount (columns: mount applied to unit vectors). */
static void mount_matrix(const struct mount_config *mount, double m[3][3])
{
	for (int c = 0; c < 3; c++) {
		double e[3] = {0.0, 0.0, 0.0}, out[3];

		e[c] = 1.0;
		mount_apply(mount, e, out);
		for (int r = 0; r < 3; r++)
			m[r][c] = out[r];
	}
}

/* What a sensor mounted as `mount` reads when the body is at (h, p, r): sensor = M^T body. */
static void sensor_reading(const struct mount_config *mount, double h, double p, double r, double mag[3],
			   double acc[3])
{
	double m[3][3], body_m[3], body_a[3];

	mount_matrix(mount, m);
	ned_to_body_flu(field_ned_ut, h, p, r, body_m);
	ned_to_body_flu(gravity_ned_mps2, h, p, r, body_a);
	mat3_mul_vec_transposed(m, body_m, mag);
	mat3_mul_vec_transposed(m, body_a, acc);
}

/* Worst heading/pitch/roll error over headings and tilts after applying the mount. */
static double worst_recovery_error(const struct mount_config *mount)
{
	double worst = 0.0;

	for (int h = 0; h < 360; h += 10)
		for (int p = -45; p <= 45; p += 15)
			for (int r = -45; r <= 45; r += 30) {
				double mag[3], acc[3], bm[3], ba[3];
				struct tilt_solution t;

				sensor_reading(mount, h, p, r, mag, acc);
				mount_apply(mount, mag, bm);
				mount_apply(mount, acc, ba);
				if (tilt_compensate(bm, ba, &t) != 0)
					return INFINITY;
				worst = fmax(worst, fabs(angle_diff_deg(t.heading_deg, h)));
				worst = fmax(worst, fabs(t.pitch_deg - p));
				worst = fmax(worst, fabs(angle_diff_deg(t.roll_deg, r)));
			}
	return worst;
}

static void test_parse_remap(void)
{
	struct mount_config m;
	double v[3] = {1.0, 2.0, 3.0}, out[3];

	mount_config_identity(&m);
	CHECK_INT_EQ(mount_config_parse_remap("x, y, z", &m), 0);
	mount_apply(&m, v, out);
	CHECK_NEAR(out[0], 1.0, 0.0);
	CHECK_NEAR(out[1], 2.0, 0.0);
	CHECK_NEAR(out[2], 3.0, 0.0);

	CHECK_INT_EQ(mount_config_parse_remap("-y, x, z", &m), 0);
	CHECK_INT_EQ(m.axis_source[0], 1);
	CHECK_INT_EQ(m.axis_sign[0], -1);
	CHECK_INT_EQ(m.axis_source[1], 0);
	CHECK_INT_EQ(m.axis_sign[1], 1);
	mount_apply(&m, v, out);
	CHECK_NEAR(out[0], -2.0, 0.0);
	CHECK_NEAR(out[1], 1.0, 0.0);
	CHECK_NEAR(out[2], 3.0, 0.0);

	CHECK_INT_EQ(mount_config_parse_remap("  X Y Z ", &m), 0);
	CHECK_INT_EQ(mount_config_parse_remap("+x,-y,-z", &m), 0);   /* upside down */
	CHECK_INT_EQ(mount_config_parse_remap("z, y, -x", &m), 0);
	CHECK_INT_EQ(mount_config_parse_remap("- y, x, z", &m), 0);

	/* errors leave the mount as it was */
	CHECK_INT_EQ(mount_config_parse_remap("-y, x, z", &m), 0);
	CHECK_INT_EQ(mount_config_parse_remap("x, x, z", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap("x, y", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap("x, y, z, x", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap("x, y, -z", &m), -EINVAL);   /* mirror */
	CHECK_INT_EQ(mount_config_parse_remap("y, x, z", &m), -EINVAL);    /* mirror */
	CHECK_INT_EQ(mount_config_parse_remap("a, b, c", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap("xy, z", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap("", &m), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_remap(NULL, &m), -EINVAL);
	CHECK_INT_EQ(m.axis_source[0], 1);
	CHECK_INT_EQ(m.axis_sign[0], -1);
}

static void test_remap_recovers_heading(void)
{
	static const char *const remaps[] = {
		"x, y, z", "-y, x, z", "y, -x, z", "-x, -y, z", "x, -y, -z", "z, y, -x", "y, z, x", "-z, -x, y",
	};

	for (unsigned i = 0; i < sizeof(remaps) / sizeof(remaps[0]); i++) {
		struct mount_config m;

		mount_config_identity(&m);
		CHECK_INT_EQ(mount_config_parse_remap(remaps[i], &m), 0);
		CHECK_MSG(worst_recovery_error(&m) <= 1e-6, "remap %s: worst %g deg", remaps[i],
			  worst_recovery_error(&m));
	}
	/* without the remap, a sensor turned 90 deg left reads the heading 90 deg off */
	{
		struct mount_config m, none;
		double mag[3], acc[3];
		struct tilt_solution t;

		mount_config_identity(&m);
		mount_config_identity(&none);
		CHECK_INT_EQ(mount_config_parse_remap("-y, x, z", &m), 0);   /* sensor x = body left */
		sensor_reading(&m, 30.0, 0.0, 0.0, mag, acc);
		CHECK_INT_EQ(tilt_compensate(mag, acc, &t), 0);
		CHECK_NEAR(angle_diff_deg(t.heading_deg, 30.0 - 90.0), 0.0, 1e-9);
	}
}

static void test_boresight_euler(void)
{
	struct mount_config m;
	double mag[3], acc[3];
	struct tilt_solution t;

	/* a sensor turned 10 deg clockwise reads 10 deg more than the body */
	mount_config_identity(&m);
	mount_config_set_boresight_euler_deg(&m, 0.0, 0.0, 10.0);
	sensor_reading(&m, 50.0, 0.0, 0.0, mag, acc);
	CHECK_INT_EQ(tilt_compensate(mag, acc, &t), 0);
	CHECK_NEAR(t.heading_deg, 60.0, 1e-9);
	/* nose-up boresight: the level body's sensor reads pitch +4 */
	mount_config_set_boresight_euler_deg(&m, 0.0, 4.0, 0.0);
	sensor_reading(&m, 50.0, 0.0, 0.0, mag, acc);
	CHECK_INT_EQ(tilt_compensate(mag, acc, &t), 0);
	CHECK_NEAR(t.pitch_deg, 4.0, 1e-9);
	mount_config_set_boresight_euler_deg(&m, -3.0, 0.0, 0.0);
	sensor_reading(&m, 50.0, 0.0, 0.0, mag, acc);
	CHECK_INT_EQ(tilt_compensate(mag, acc, &t), 0);
	CHECK_NEAR(t.roll_deg, -3.0, 1e-9);

	/* combined with a remap, over all poses */
	mount_config_identity(&m);
	CHECK_INT_EQ(mount_config_parse_remap("y, -x, z", &m), 0);
	mount_config_set_boresight_euler_deg(&m, 3.0, -2.0, 10.0);
	CHECK(worst_recovery_error(&m) <= 1e-6);
	/* the boresight is a rotation */
	{
		double r[3][3], rt[3][3], p[3][3];

		mount_matrix(&m, r);
		mat3_transpose(r, rt);
		mat3_mul(r, rt, p);
		for (int i = 0; i < 3; i++)
			for (int j = 0; j < 3; j++)
				CHECK_NEAR(p[i][j], i == j ? 1.0 : 0.0, 1e-12);
	}
}

static void check_same_boresight(const struct mount_config *a, const struct mount_config *b)
{
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			CHECK_NEAR(a->boresight[i][j], b->boresight[i][j], 1e-12);
}

static void test_boresight_quaternion(void)
{
	struct mount_config e, q;
	double half = 5.0 * RAD_PER_DEG;

	mount_config_identity(&e);
	mount_config_identity(&q);
	/* FLU z is up: yaw +10 (clockwise) is a -10 deg turn about FLU z */
	mount_config_set_boresight_euler_deg(&e, 0.0, 0.0, 10.0);
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){cos(-half), 0, 0, sin(-half)}), 0);
	check_same_boresight(&e, &q);
	/* roll +10 (right side down) is +10 about FLU x (forward) */
	mount_config_set_boresight_euler_deg(&e, 10.0, 0.0, 0.0);
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){cos(half), sin(half), 0, 0}), 0);
	check_same_boresight(&e, &q);
	/* pitch +10 (nose up) is -10 about FLU y (left) */
	mount_config_set_boresight_euler_deg(&e, 0.0, 10.0, 0.0);
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){cos(-half), 0, sin(-half), 0}), 0);
	check_same_boresight(&e, &q);

	/* normalised on the way in; degenerate quaternions refused, mount unchanged */
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){2.0, 0, 0, 0}), 0);
	mount_config_identity(&e);
	check_same_boresight(&e, &q);
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){0, 0, 0, 0}), -EINVAL);
	CHECK_INT_EQ(mount_config_set_boresight_quaternion(&q, (const double[4]){NAN, 0, 0, 1}), -EINVAL);
	check_same_boresight(&e, &q);
}

static void test_parse_boresight(void)
{
	struct mount_config e, p;

	mount_config_identity(&e);
	mount_config_identity(&p);
	mount_config_set_boresight_euler_deg(&e, 3.0, -2.0, 10.5);
	CHECK_INT_EQ(mount_config_parse_boresight("3, -2, 10.5", &p), 0);
	check_same_boresight(&e, &p);
	CHECK_INT_EQ(mount_config_parse_boresight("1 0 0 0", &p), 0);
	mount_config_identity(&e);
	check_same_boresight(&e, &p);
	CHECK_INT_EQ(mount_config_parse_boresight("0, 0, 0, 0", &p), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_boresight("1, 2", &p), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_boresight("1, 2, x", &p), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_boresight("1, 2, 3, 4, 5", &p), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_boresight("1,2,3deg", &p), -EINVAL);
	CHECK_INT_EQ(mount_config_parse_boresight("", &p), -EINVAL);
	check_same_boresight(&e, &p);
}

int main(void)
{
	test_parse_remap();
	test_remap_recovers_heading();
	test_boresight_euler();
	test_boresight_quaternion();
	test_parse_boresight();
	return check_exit();
}
