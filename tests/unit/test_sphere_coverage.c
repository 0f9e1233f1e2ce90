/* test_sphere_coverage: the partition really is equal-area (Monte Carlo hit shares against
 * 1/N), directions map to cells whose centres are near them, and coverage / gap / missing
 * directions are right for a full sphere, a hemisphere and a ring. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "check.h"
#include "headingd/calib/sphere_coverage.h"
#include "headingd/base/vec3.h"

static uint64_t rng_state = 0x1234567887654321ull;

static double uniform01(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return ((double)(rng_state >> 11) + 0.5) / 9007199254740992.0;
}

static void random_unit(double u[3])
{
	double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);

	u[0] = rho * cos(phi), u[1] = rho * sin(phi), u[2] = z;
}

int main(void)
{
	static struct sphere_coverage cov;
	enum { DRAWS = 600000 };
	double worst_share = 0.0, worst_centre_deg = 0.0, dirs[8][3], gaps[8];
	size_t missing;

	CHECK(sphere_coverage_init(&cov, 2) != 0);
	CHECK(sphere_coverage_init(&cov, SPHERE_COVERAGE_MAX_CELLS + 1) != 0);
	CHECK_INT_EQ(sphere_coverage_init(&cov, SPHERE_COVERAGE_DEFAULT_CELLS), 0);
	CHECK(cov.cell_count >= 100);
	CHECK_NEAR(sphere_coverage_largest_gap_deg(&cov), 180.0, 0.0);

	/* Uniform directions: each cell must get 1/N of them (binomial sigma ~ 0.4 % of N). */
	for (int i = 0; i < DRAWS; i++) {
		double u[3], c[3];
		unsigned cell;

		random_unit(u);
		cell = sphere_coverage_cell(&cov, u);
		sphere_coverage_add(&cov, u);
		sphere_coverage_cell_center(&cov, cell, c);
		worst_centre_deg = fmax(worst_centre_deg, acos(fmin(1.0, vec3_dot(u, c))) * DEG_PER_RAD);
	}
	for (unsigned c = 0; c < cov.cell_count; c++)
		worst_share = fmax(worst_share, fabs(cov.hits[c] * (double)cov.cell_count / DRAWS - 1.0));
	printf("%u cells in %u collars: worst area share error %.3f, worst point-to-centre %.1f deg\n",
	       cov.cell_count, cov.band_count, worst_share, worst_centre_deg);
	CHECK_MSG(worst_share < 0.06, "cell share off by %.3f", worst_share);
	/* Cells are compact: about 20 deg across for 120 cells, so no point is far from its centre. */
	CHECK(worst_centre_deg < 20.0);
	CHECK_NEAR(sphere_coverage_fraction(&cov, 1), 1.0, 0.0);
	CHECK_NEAR(sphere_coverage_largest_gap_deg(&cov), 0.0, 0.0);
	CHECK_INT_EQ(sphere_coverage_missing(&cov, dirs, gaps, 8), 0);

	/* Northern hemisphere only: about half covered, the missing direction is straight down. */
	sphere_coverage_reset(&cov);
	for (int i = 0; i < 20000; i++) {
		double u[3];

		random_unit(u);
		u[2] = fabs(u[2]);
		sphere_coverage_add(&cov, u);
	}
	/* Half the cells, plus the equatorial collar that straddles the boundary. */
	CHECK(sphere_coverage_fraction(&cov, 1) >= 0.5 && sphere_coverage_fraction(&cov, 1) <= 0.6);
	missing = sphere_coverage_missing(&cov, dirs, gaps, 8);
	CHECK(missing > 0);
	CHECK_NEAR(dirs[0][2], -1.0, 1e-9);
	CHECK_NEAR(gaps[0], 90.0, 15.0);
	CHECK_NEAR(sphere_coverage_largest_gap_deg(&cov), gaps[0], 1e-9);

	/* Horizontal ring (a yaw-only robot): small coverage, gaps of ~90 deg at both poles. */
	sphere_coverage_reset(&cov);
	for (int i = 0; i < 3600; i++) {
		double a = i * 0.1 * RAD_PER_DEG, u[3] = {cos(a), sin(a), 0.0};

		sphere_coverage_add(&cov, u);
	}
	CHECK(sphere_coverage_fraction(&cov, 1) < 0.2);
	CHECK(sphere_coverage_largest_gap_deg(&cov) > 70.0);
	missing = sphere_coverage_missing(&cov, dirs, gaps, 2);
	CHECK_INT_EQ(missing, 2);
	CHECK_NEAR(fabs(dirs[0][2]), 1.0, 1e-9);
	CHECK_NEAR(fabs(dirs[1][2]), 1.0, 1e-9);
	return check_exit();
}
