/* sphere_coverage: how much of the sphere of directions a set of samples has visited.
 *
 * The sphere is cut into cell_count regions of exactly equal area (a zonal partition:
 * one cap cell at each pole, then latitude collars whose cell counts are chosen so cells
 * stay roughly square; every cell spans 4*pi/cell_count steradians because a collar's
 * area is 2*pi times its height in z). Cells are numbered from the +z pole downwards, so
 * the index of a direction is its cumulative position in the partition.
 *
 * Used by the calibration fits (coverage and largest gap in the quality report, the
 * ladder's identifiability decision) and by recalibration progress ("which directions are
 * still missing"). Incremental and allocation-free: add directions one at a time. */
#ifndef HEADINGD_SPHERE_COVERAGE_H
#define HEADINGD_SPHERE_COVERAGE_H

#include <stddef.h>

#define SPHERE_COVERAGE_MAX_CELLS 1024u
#define SPHERE_COVERAGE_MAX_BANDS 64u
#define SPHERE_COVERAGE_DEFAULT_CELLS 120u

struct sphere_coverage {
	unsigned cell_count;
	unsigned band_count;                          /* collars between the two caps */
	unsigned band_first[SPHERE_COVERAGE_MAX_BANDS]; /* first cell index of each collar */
	unsigned band_cells[SPHERE_COVERAGE_MAX_BANDS]; /* cells in each collar */
	unsigned hits[SPHERE_COVERAGE_MAX_CELLS];     /* samples per cell */
	size_t samples;
};

/* Partition into cell_count equal-area cells (3..SPHERE_COVERAGE_MAX_CELLS); no hits.
 * Returns 0 or -EINVAL. */
int sphere_coverage_init(struct sphere_coverage *cov, unsigned cell_count);
void sphere_coverage_reset(struct sphere_coverage *cov);

/* Cell holding direction v (need not be unit length; zero maps to cell 0). */
unsigned sphere_coverage_cell(const struct sphere_coverage *cov, const double v[3]);
/* Unit vector at the centre of a cell (mid-height of its collar, mid-azimuth). */
void sphere_coverage_cell_center(const struct sphere_coverage *cov, unsigned cell, double out[3]);

/* Count one direction (zero-length vectors are ignored). */
void sphere_coverage_add(struct sphere_coverage *cov, const double v[3]);
/* Count n rows of v relative to centre (centre may be NULL for the origin). */
void sphere_coverage_add_all(struct sphere_coverage *cov, const double (*v)[3], size_t n,
			     const double centre[3]);

unsigned sphere_coverage_occupied(const struct sphere_coverage *cov);
/* Share of cells holding at least min_hits samples, 0..1. */
double sphere_coverage_fraction(const struct sphere_coverage *cov, unsigned min_hits);

/* Largest empty gap: the biggest angle (degrees) from the centre of an empty cell to the
 * centre of the nearest occupied one, i.e. the angular radius of the largest unvisited cap
 * at the resolution of the partition (about sqrt(4*pi/cell_count) rad; 0 when every cell is
 * occupied, 180 with no samples). */
double sphere_coverage_largest_gap_deg(const struct sphere_coverage *cov);

/* The missing directions, worst first: centres of empty cells sorted by their distance to
 * the nearest occupied cell (descending). Writes up to max unit vectors (and, when gap_deg
 * is non-NULL, each one's gap angle); returns how many were written. */
size_t sphere_coverage_missing(const struct sphere_coverage *cov, double (*dirs)[3], double *gap_deg,
			       size_t max);

#endif
