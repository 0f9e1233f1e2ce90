/* calib_accel: accelerometer bias and scale from a tumble or six-position data
 * (calib_fit.h). Same model as the magnetometer, corrected = W (a - b), |corrected| =
 * 9.80665 m/s^2 at rest.
 *
 * Six-position data (each axis up and down, held still) visits only a handful of
 * directions: enough for an offset and a per-axis scale (6 unknowns), not for the cross
 * terms. A tumble goes through the ladder like the magnetometer does. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "headingd/calib/sphere_coverage.h"
#include "headingd/base/vec3.h"

/* Fewer occupied cells than this (of 120) is "a few fixed poses", not a tumble. */
#define ACCEL_TUMBLE_MIN_CELLS 24u

int calib_accel_fit(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		    struct calib_fit_result *res, struct error_info *err)
{
	struct calib_fit_options o = *opt;
	struct sphere_coverage cov;
	double mean[3] = {0, 0, 0};
	unsigned occupied;
	int rc;

	o.expected_field = STANDARD_GRAVITY_MPS2;
	/* Directions about the mean of the poses: a rough centre is enough to count them. */
	for (size_t i = 0; i < n; i++)
		for (int a = 0; a < 3; a++)
			mean[a] += raw[i][a] / (double)(n ? n : 1);
	sphere_coverage_init(&cov, SPHERE_COVERAGE_DEFAULT_CELLS);
	sphere_coverage_add_all(&cov, raw, n, mean);
	occupied = sphere_coverage_occupied(&cov);
	if (occupied < ACCEL_TUMBLE_MIN_CELLS) {
		rc = calib_fit_diagonal(raw, n, &o, res, err);
		if (rc == 0)
			snprintf(res->reason, sizeof(res->reason),
				 "%u distinct orientations (< %u): six-position data, offset + per-axis scale",
				 occupied, ACCEL_TUMBLE_MIN_CELLS);
		else
			error_info_prefix(err, "accelerometer calibration from %u poses (hold each axis up and "
					  "down, 6 poses)", occupied);
		return rc;
	}
	rc = calib_fit_auto(raw, n, &o, res, err);
	if (rc)
		error_info_prefix(err, "accelerometer calibration");
	return rc;
}
