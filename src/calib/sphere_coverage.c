/* sphere_coverage: equal-area zonal partition of the sphere and per-cell hit counts
 * (see include/headingd/calib/sphere_coverage.h). */
#include "headingd/calib/sphere_coverage.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

/* z at the boundary after `cumulative` cells: the cap above it holds cumulative*4pi/N of
 * area, and a cap of height h has area 2*pi*h. */
static double boundary_z(const struct sphere_coverage *cov, double cumulative)
{
	return 1.0 - 2.0 * cumulative / (double)cov->cell_count;
}

int sphere_coverage_init(struct sphere_coverage *cov, unsigned cell_count)
{
	double area, cap_rad, collar_rad, carry = 0.0;
	unsigned bands, assigned = 0;

	if (cell_count < 3 || cell_count > SPHERE_COVERAGE_MAX_CELLS)
		return -EINVAL;
	memset(cov, 0, sizeof(*cov));
	cov->cell_count = cell_count;
	area = 4.0 * M_PI / cell_count;
	cap_rad = acos(1.0 - 2.0 / cell_count);
	/* Square-ish cells: collar height close to the side of a cell, sqrt(area). */
	bands = (unsigned)lround((M_PI - 2.0 * cap_rad) / sqrt(area));
	if (bands < 1)
		bands = 1;
	if (bands > SPHERE_COVERAGE_MAX_BANDS)
		bands = SPHERE_COVERAGE_MAX_BANDS;
	collar_rad = (M_PI - 2.0 * cap_rad) / bands;
	cov->band_count = bands;
	for (unsigned i = 0; i < bands; i++) {
		double top = cap_rad + i * collar_rad, bottom = top + collar_rad;
		double ideal = 2.0 * M_PI * (cos(top) - cos(bottom)) / area + carry;
		long cells = lround(ideal);

		if (cells < 1)
			cells = 1;
		if (i == bands - 1)
			cells = (long)(cell_count - 2) - (long)assigned;
		if (cells < 1)
			return -EINVAL;
		carry = ideal - (double)cells;
		cov->band_first[i] = 1 + assigned;
		cov->band_cells[i] = (unsigned)cells;
		assigned += (unsigned)cells;
	}
	return 0;
}

void sphere_coverage_reset(struct sphere_coverage *cov)
{
	memset(cov->hits, 0, sizeof(cov->hits));
	cov->samples = 0;
}

unsigned sphere_coverage_cell(const struct sphere_coverage *cov, const double v[3])
{
	double u[3] = {0.0, 0.0, 1.0};
	double position, azimuth;

	if (vec3_normalize(v, u) <= 0.0)
		return 0;
	position = (1.0 - u[2]) * cov->cell_count / 2.0; /* cumulative area in cells */
	if (position < 1.0)
		return 0;
	if (position >= cov->cell_count - 1.0)
		return cov->cell_count - 1;
	azimuth = atan2(u[1], u[0]);
	if (azimuth < 0.0)
		azimuth += 2.0 * M_PI;
	for (unsigned i = 0; i < cov->band_count; i++) {
		unsigned first = cov->band_first[i], cells = cov->band_cells[i];
		unsigned j;

		if (position >= first + cells && i + 1 < cov->band_count)
			continue;
		j = (unsigned)(azimuth / (2.0 * M_PI) * cells);
		if (j >= cells)
			j = cells - 1;
		return first + j;
	}
	return cov->cell_count - 1;
}

void sphere_coverage_cell_center(const struct sphere_coverage *cov, unsigned cell, double out[3])
{
	if (cell == 0 || cell >= cov->cell_count - 1) {
		out[0] = out[1] = 0.0;
		out[2] = cell == 0 ? 1.0 : -1.0;
		return;
	}
	for (unsigned i = 0; i < cov->band_count; i++) {
		unsigned first = cov->band_first[i], cells = cov->band_cells[i];

		if (cell < first + cells) {
			double z = 0.5 * (boundary_z(cov, first) + boundary_z(cov, first + cells));
			double azimuth = (cell - first + 0.5) * 2.0 * M_PI / cells;
			double rho = sqrt(fmax(0.0, 1.0 - z * z));

			out[0] = rho * cos(azimuth);
			out[1] = rho * sin(azimuth);
			out[2] = z;
			return;
		}
	}
}

void sphere_coverage_add(struct sphere_coverage *cov, const double v[3])
{
	if (!(vec3_norm(v) > 0.0))
		return;
	cov->hits[sphere_coverage_cell(cov, v)]++;
	cov->samples++;
}

void sphere_coverage_add_all(struct sphere_coverage *cov, const double (*v)[3], size_t n,
			     const double centre[3])
{
	static const double origin[3] = {0.0, 0.0, 0.0};

	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(v[i], centre ? centre : origin, d);
		sphere_coverage_add(cov, d);
	}
}

unsigned sphere_coverage_occupied(const struct sphere_coverage *cov)
{
	unsigned occupied = 0;

	for (unsigned c = 0; c < cov->cell_count; c++)
		occupied += cov->hits[c] > 0;
	return occupied;
}

double sphere_coverage_fraction(const struct sphere_coverage *cov, unsigned min_hits)
{
	unsigned full = 0;

	if (min_hits < 1)
		min_hits = 1;
	for (unsigned c = 0; c < cov->cell_count; c++)
		full += cov->hits[c] >= min_hits;
	return (double)full / cov->cell_count;
}

/* Angle in degrees from an empty cell's centre to the nearest occupied cell's centre. */
static double cell_gap_deg(const struct sphere_coverage *cov, unsigned cell)
{
	double centre[3], best = -2.0;

	sphere_coverage_cell_center(cov, cell, centre);
	for (unsigned c = 0; c < cov->cell_count; c++) {
		double other[3];

		if (!cov->hits[c])
			continue;
		sphere_coverage_cell_center(cov, c, other);
		best = fmax(best, vec3_dot(centre, other));
	}
	if (best < -1.0)
		return 180.0;
	return acos(fmin(1.0, best)) * DEG_PER_RAD;
}

double sphere_coverage_largest_gap_deg(const struct sphere_coverage *cov)
{
	double worst = 0.0;

	if (cov->samples == 0)
		return 180.0;
	for (unsigned c = 0; c < cov->cell_count; c++)
		if (!cov->hits[c])
			worst = fmax(worst, cell_gap_deg(cov, c));
	return worst;
}

struct missing_cell {
	unsigned cell;
	double gap_deg;
};

static int missing_cell_compare(const void *a, const void *b)
{
	const struct missing_cell *x = a, *y = b;

	if (x->gap_deg != y->gap_deg)
		return x->gap_deg < y->gap_deg ? 1 : -1;
	return x->cell < y->cell ? -1 : x->cell > y->cell;
}

size_t sphere_coverage_missing(const struct sphere_coverage *cov, double (*dirs)[3], double *gap_deg,
			       size_t max)
{
	struct missing_cell list[SPHERE_COVERAGE_MAX_CELLS];
	size_t count = 0;

	for (unsigned c = 0; c < cov->cell_count; c++) {
		if (cov->hits[c])
			continue;
		list[count].cell = c;
		list[count].gap_deg = cell_gap_deg(cov, c);
		count++;
	}
	qsort(list, count, sizeof(list[0]), missing_cell_compare);
	if (count > max)
		count = max;
	for (size_t i = 0; i < count; i++) {
		sphere_coverage_cell_center(cov, list[i].cell, dirs[i]);
		if (gap_deg)
			gap_deg[i] = list[i].gap_deg;
	}
	return count;
}
