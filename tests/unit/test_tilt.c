/* test_tilt: tilt compensation against noise-free ground truth built from frames.h:
 * R = Rz(psi) Ry(theta) Rx(phi) maps body FRD to NED; body FLU = diag(1, -1, -1) FRD. */
#include <errno.h>
#include <math.h>

#include "check.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

static const double field_ned_ut[3] = {20.0, 0.0, 45.0};
static const double gravity_ned_mps2[3] = {0.0, 0.0, -STANDARD_GRAVITY_MPS2}; /* specific force: up */

/* A world NED vector as the body (FLU) sees it at heading/pitch/roll (degrees). */
static void ned_to_body_flu(const double ned[3], double heading_deg, double pitch_deg, double roll_deg,
			    double flu[3])
{
	double r[3][3];

	mat3_from_euler_zyx(roll_deg * RAD_PER_DEG, pitch_deg * RAD_PER_DEG, heading_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, ned, flu);   /* NED -> FRD */
	flu[1] = -flu[1];
	flu[2] = -flu[2];
}

static void pose(const double field_ned[3], double h, double p, double r, double m[3], double a[3])
{
	ned_to_body_flu(field_ned, h, p, r, m);
	ned_to_body_flu(gravity_ned_mps2, h, p, r, a);
}

static void test_all_headings_and_tilts(void)
{
	static const double tilts[] = {-60.0, -45.0, -30.0, -10.0, 0.0, 10.0, 30.0, 45.0, 60.0};
	double worst_h = 0.0, worst_p = 0.0, worst_r = 0.0;
	int fails = 0, n = 0;

	for (int h = 0; h < 360; h += 5)
		for (unsigned ip = 0; ip < sizeof(tilts) / sizeof(tilts[0]); ip++)
			for (unsigned ir = 0; ir < sizeof(tilts) / sizeof(tilts[0]); ir++) {
				double m[3], a[3];
				struct tilt_solution t;

				pose(field_ned_ut, h, tilts[ip], tilts[ir], m, a);
				if (tilt_compensate(m, a, &t) != 0) {
					fails++;
					continue;
				}
				n++;
				worst_h = fmax(worst_h, fabs(angle_diff_deg(t.heading_deg, h)));
				worst_p = fmax(worst_p, fabs(t.pitch_deg - tilts[ip]));
				worst_r = fmax(worst_r, fabs(angle_diff_deg(t.roll_deg, tilts[ir])));
				if (!(t.heading_deg >= 0.0 && t.heading_deg < 360.0))
					fails++;
			}
	CHECK_INT_EQ(fails, 0);
	CHECK_INT_EQ(n, 72 * 81);
	CHECK_NEAR(worst_h, 0.0, 1e-6);
	CHECK_NEAR(worst_p, 0.0, 1e-6);
	CHECK_NEAR(worst_r, 0.0, 1e-6);
}

/* The convention the talk's slide invites getting wrong: N/E/S/W must come out 0/90/180/270,
 * not 90 - heading. */
static void test_quadrants(void)
{
	static const double expect[] = {0.0, 90.0, 180.0, 270.0};

	for (int q = 0; q < 4; q++) {
		double m[3], a[3];
		struct tilt_solution t;

		pose(field_ned_ut, expect[q], 0.0, 0.0, m, a);
		CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
		CHECK_NEAR(angle_diff_deg(t.heading_deg, expect[q]), 0.0, 1e-9);
	}
	/* a level body facing east has north on its left (+y in FLU) */
	{
		double m[3], a[3];
		struct tilt_solution t;

		pose(field_ned_ut, 90.0, 0.0, 0.0, m, a);
		CHECK(m[1] > 19.9);
		CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
		CHECK_NEAR(t.heading_deg, 90.0, 1e-9);
	}
	/* just west of north wraps to ~359.9, never negative */
	{
		double m[3], a[3];
		struct tilt_solution t;

		pose(field_ned_ut, -0.1, 20.0, -15.0, m, a);
		CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
		CHECK_NEAR(t.heading_deg, 359.9, 1e-9);
	}
}

static void test_pitch_roll_sign(void)
{
	double m[3], a[3];
	struct tilt_solution t;

	pose(field_ned_ut, 40.0, 20.0, 0.0, m, a);   /* nose up */
	CHECK(a[0] > 0.0);
	CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
	CHECK_NEAR(t.pitch_deg, 20.0, 1e-9);
	CHECK_NEAR(t.roll_deg, 0.0, 1e-9);

	pose(field_ned_ut, 40.0, 0.0, 15.0, m, a);   /* right side down */
	CHECK(a[1] > 0.0);                           /* left (+y) is up: specific force there */
	CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
	CHECK_NEAR(t.roll_deg, 15.0, 1e-9);
	CHECK_NEAR(t.pitch_deg, 0.0, 1e-9);

	{
		double level[3] = {0.0, 0.0, STANDARD_GRAVITY_MPS2};

		CHECK_NEAR(tilt_pitch_deg(level), 0.0, 1e-12);
		CHECK_NEAR(tilt_roll_deg(level), 0.0, 1e-12);
	}
	/* upside down: roll 180 */
	pose(field_ned_ut, 0.0, 0.0, 180.0, m, a);
	CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
	CHECK_NEAR(fabs(t.roll_deg), 180.0, 1e-9);
	CHECK_NEAR(angle_diff_deg(t.heading_deg, 0.0), 0.0, 1e-9);
}

static void test_dip_and_hemispheres(void)
{
	const double south_ned_ut[3] = {25.0, -3.0, -40.0};   /* southern: field points up */
	double dip_north = atan2(45.0, 20.0) * DEG_PER_RAD;
	double dip_south = -atan2(40.0, hypot(25.0, -3.0)) * DEG_PER_RAD;
	double decl_south = atan2(-3.0, 25.0) * DEG_PER_RAD;   /* field's own north is rotated */
	double worst = 0.0, worst_dip = 0.0;

	for (int h = 0; h < 360; h += 15) {
		for (int p = -60; p <= 60; p += 30) {
			double m[3], a[3];
			struct tilt_solution t;

			pose(field_ned_ut, h, p, -p / 2.0, m, a);
			CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
			worst_dip = fmax(worst_dip, fabs(t.dip_deg - dip_north));
			CHECK_NEAR(t.field_ut, hypot(20.0, 45.0), 1e-9);
			CHECK_NEAR(t.gravity_mps2, STANDARD_GRAVITY_MPS2, 1e-9);

			pose(south_ned_ut, h, p, p / 2.0, m, a);
			CHECK_INT_EQ(tilt_compensate(m, a, &t), 0);
			/* heading is measured from the field's horizontal direction */
			worst = fmax(worst, fabs(angle_diff_deg(t.heading_deg, h - decl_south)));
			worst_dip = fmax(worst_dip, fabs(t.dip_deg - dip_south));
		}
	}
	CHECK_NEAR(worst, 0.0, 1e-6);
	CHECK_NEAR(worst_dip, 0.0, 1e-6);
	CHECK(dip_south < -50.0);
}

static void test_scale_invariance(void)
{
	double m[3], a[3];
	struct tilt_solution t1, t2;

	pose(field_ned_ut, 123.0, 17.0, -22.0, m, a);
	CHECK_INT_EQ(tilt_compensate(m, a, &t1), 0);
	vec3_scale(m, 3.7, m);
	vec3_scale(a, 0.2, a);
	CHECK_INT_EQ(tilt_compensate(m, a, &t2), 0);
	CHECK_NEAR(t1.heading_deg, t2.heading_deg, 1e-9);
	CHECK_NEAR(t1.dip_deg, t2.dip_deg, 1e-9);
	CHECK_NEAR(t2.heading_deg, 123.0, 1e-9);
}

static void test_degenerate(void)
{
	double m[3], a[3], zero[3] = {0.0, 0.0, 0.0};
	double up[3] = {0.0, 0.0, 9.8}, field_down[3] = {0.0, 0.0, -40.0};
	struct tilt_solution t;

	pose(field_ned_ut, 10.0, 0.0, 0.0, m, a);
	CHECK_INT_EQ(tilt_compensate(m, zero, &t), -EDOM);
	CHECK(isnan(t.heading_deg));
	CHECK_INT_EQ(tilt_compensate(zero, a, &t), -EDOM);
	/* field straight down (at a magnetic pole): no horizontal component, no heading */
	CHECK_INT_EQ(tilt_compensate(field_down, up, &t), -EDOM);
	CHECK_NEAR(t.dip_deg, 90.0, 1e-9);
	/* nose straight up: x axis vertical */
	pose(field_ned_ut, 10.0, 90.0, 0.0, m, a);
	CHECK_INT_EQ(tilt_compensate(m, a, &t), -EDOM);
	CHECK_NEAR(t.pitch_deg, 90.0, 1e-6);
}

int main(void)
{
	test_all_headings_and_tilts();
	test_quadrants();
	test_pitch_roll_sign();
	test_dip_and_hemispheres();
	test_scale_invariance();
	test_degenerate();
	return check_exit();
}
