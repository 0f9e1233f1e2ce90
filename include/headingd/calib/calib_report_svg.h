/* calib_report_svg: the calibration report a person looks at before trusting a fit,
 * as one self-contained SVG file (plain text, no dependency, opens in any browser):
 *
 *   - a title with the verdict (ACCEPTED green / REJECTED red), the method and why;
 *   - raw and calibrated samples projected on the XY, XZ and YZ planes, with the fitted
 *     ellipse (outline of the raw-space ellipsoid the fit maps onto the reference sphere)
 *     and the reference circle the calibrated samples should lie on; equal axis scaling;
 *   - a histogram of the residual |m_cal| - field_reference (uT, and % on the top axis)
 *     with the RMS marked;
 *   - the numbers: samples/outliers, residual, coverage and largest gap, fitted vs expected
 *     field, alignment, expected heading error, offsets b and the matrix W.
 *
 * Pure except for writing to the FILE*: the caller opens and closes the file. */
#ifndef HEADINGD_CALIB_REPORT_SVG_H
#define HEADINGD_CALIB_REPORT_SVG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "headingd/engine/calib_model.h"
#include "headingd/base/error_info.h"

/* At most this many samples are drawn per panel (evenly strided), so that a long tumble
 * still gives a file of a few hundred kB. All samples enter the histogram. */
#define CALIB_REPORT_MAX_POINTS 2000

/* The numbers the fit produced, as the report prints them. Strings may be NULL (printed
 * as empty); non-finite numbers print as "unknown". */
struct calib_report_summary {
	const char *method;          /* "ellipsoid", "minmax", ... */
	const char *reason;          /* why this method (the ladder's words) */
	double residual_rms_pct;     /* RMS of |m_cal| - field_reference, % of field_reference */
	double coverage_pct;         /* orientation coverage, 0..100 */
	double largest_gap_deg;
	double expected_error_deg;   /* heading error the residual implies (1 sigma) */
	double field_reference_ut;   /* |m_cal| the calibration aims at */
	double fitted_field_ut;      /* fitted radius */
	double expected_field_ut;    /* WMM total field, 0 = unknown */
	double alignment_deg;        /* mag-to-accel rotation angle, NAN = none estimated */
	bool accepted;
	const char *verdict;         /* "accepted" or the failed checks with their numbers */
	size_t sample_count, outlier_count;
};

/* Write the report for n raw magnetometer rows (uT, sensor frame; raw_ut may be NULL when
 * n is 0) and the calibration that was fitted on them. Returns 0, -EINVAL (NULL out, cal
 * or summary), -ENOMEM, -EDOM (the soft-iron matrix W is singular) or -EIO (the stream
 * reported a write error), with err saying why. */
int calib_report_svg_write(FILE *out, const double (*raw_ut)[3], size_t n, const struct calibration *cal,
			   const struct calib_report_summary *summary, struct error_info *err);

/* The fitted ellipse on the plane of raw axes (axis_i, axis_j) (0 = x, 1 = y, 2 = z):
 * the outline of the projection of the raw-space ellipsoid {b + W^-1 A^T r u : |u| = 1},
 * i.e. the raw readings that calibrate to |m| = radius_ut. n points, evenly spaced in the
 * ellipse parameter, into out_xy (uT). With has_mag false: the circle of radius_ut around
 * the origin. Returns 0, -EINVAL (bad axes, n < 3, radius not positive and finite) or
 * -EDOM (W singular). Pure. */
int calib_report_ellipse_points(const struct calibration *cal, double radius_ut, int axis_i, int axis_j,
				size_t n, double (*out_xy)[2]);

#endif
