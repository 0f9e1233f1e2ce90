/* calib_plausible: the physical limits a stored calibration must meet
 * (include/headingd/calib/calib_plausible.h). */
#include "headingd/calib/calib_plausible.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/vec3.h"
#include "headingd/calib/calib_fit.h"

/* The fit's rotations are orthonormal to rounding; 1e-3 (a 0.1 % change of the field's
 * length, far inside the field gate) leaves room for one rounded by hand, and refuses
 * anything that is not a rotation (zero, a scale, a shear). */
#define ROTATION_TOLERANCE 1e-3

static bool all_finite(const double m[3][3])
{
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			if (!isfinite(m[r][c]))
				return false;
	return true;
}

/* A correction matrix (W) must scale each direction by a factor the fit would accept and
 * keep handedness: singular values within [lo, hi] (for the symmetric W of the fits these
 * are its eigenvalues) and det > 0 (a mirror flips the sense of the heading). */
static int check_matrix(const char *what, const double m[3][3], double lo, double hi, char *why, size_t why_len)
{
	double a[9], s[3], u[9], vt[9], superb[2];

	if (!all_finite(m)) {
		snprintf(why, why_len, "the %s matrix holds a non-finite entry", what);
		return -EINVAL;
	}
	memcpy(a, m, sizeof(a));
	if (LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'N', 'N', 3, 3, a, 3, s, u, 3, vt, 3, superb) != 0) {
		snprintf(why, why_len, "the %s matrix cannot be decomposed", what);
		return -EINVAL;
	}
	/* dgesvd sorts descending */
	if (!(s[2] >= lo && s[0] <= hi)) {
		snprintf(why, why_len, "the %s matrix scales by %.3g..%.3g, outside the fit's [%.1f, %.1f]", what, s[2],
			 s[0], lo, hi);
		return -EINVAL;
	}
	if (!(mat3_determinant(m) > 0.0)) {
		snprintf(why, why_len, "the %s matrix is a mirror (determinant %.3g < 0)", what, mat3_determinant(m));
		return -EINVAL;
	}
	return 0;
}

static int check_offset(const char *what, const double v[3], double limit, const char *unit, char *why,
			size_t why_len)
{
	for (int a = 0; a < 3; a++)
		if (!(fabs(v[a]) <= limit)) {
			snprintf(why, why_len, "the %s offset %.3g %s is beyond the sensor's full scale %.1f %s", what,
				 v[a], unit, limit, unit);
			return -EINVAL;
		}
	return 0;
}

/* A^T A = I and det A = +1, and no larger than the alignment fit accepts. */
static int check_rotation(const double m[3][3], double max_angle_deg, char *why, size_t why_len)
{
	if (!all_finite(m)) {
		snprintf(why, why_len, "the alignment holds a non-finite entry");
		return -EINVAL;
	}
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++) {
			double dot = m[0][r] * m[0][c] + m[1][r] * m[1][c] + m[2][r] * m[2][c];

			if (!(fabs(dot - (r == c ? 1.0 : 0.0)) <= ROTATION_TOLERANCE)) {
				snprintf(why, why_len, "the alignment is not a rotation (its columns are not orthonormal)");
				return -EINVAL;
			}
		}
	if (!(mat3_determinant(m) > 0.0)) {
		snprintf(why, why_len, "the alignment is a mirror, not a rotation");
		return -EINVAL;
	}
	double cos_angle = fmax(-1.0, fmin(1.0, (m[0][0] + m[1][1] + m[2][2] - 1.0) / 2.0));
	double angle_deg = acos(cos_angle) * 180.0 / M_PI;
	if (!(angle_deg <= max_angle_deg + 1e-9)) {
		snprintf(why, why_len, "the alignment rotates by %.1f deg, more than the fit's %.1f deg", angle_deg,
			 max_angle_deg);
		return -EINVAL;
	}
	return 0;
}

int calib_plausible_check(const struct calibration *cal, bool planar, char *why, size_t why_len)
{
	struct calib_quality_limits lim;
	struct calib_align_options align;

	calib_quality_limits_defaults(&lim);
	calib_align_options_defaults(&align);
	if (cal->has_mag) {
		if (check_matrix("magnetometer", cal->mag.matrix, lim.w_eig_min, lim.w_eig_max, why, why_len) < 0 ||
		    check_offset("magnetometer", cal->mag.offset, CALIB_PLAUSIBLE_MAX_MAG_OFFSET_UT, "uT", why,
				 why_len) < 0 ||
		    check_rotation(cal->mag_alignment, align.max_angle_deg, why, why_len) < 0)
			return -EINVAL;
		if (!(cal->field_reference_ut > 0.0 && cal->field_reference_ut <= lim.field_max &&
		      (planar || cal->field_reference_ut >= lim.field_min))) {
			snprintf(why, why_len, "field_reference_ut %.3g is outside the fit's %s%.0f-%.0f uT",
				 cal->field_reference_ut, planar ? "(planar: above 0) " : "", planar ? 0.0 : lim.field_min,
				 lim.field_max);
			return -EINVAL;
		}
		if (cal->has_dip_reference && !(fabs(cal->dip_reference_deg) <= 90.0)) {
			snprintf(why, why_len, "dip_reference_deg %.3g is not an angle from -90 to 90",
				 cal->dip_reference_deg);
			return -EINVAL;
		}
	}
	/* The accelerometer goes through the same fits (calib_accel.c), so the same limits on W. */
	if (cal->has_accel &&
	    (check_matrix("accelerometer", cal->accel.matrix, lim.w_eig_min, lim.w_eig_max, why, why_len) < 0 ||
	     check_offset("accelerometer", cal->accel.offset, CALIB_PLAUSIBLE_MAX_ACCEL_OFFSET_MPS2, "m/s^2", why,
			  why_len) < 0))
		return -EINVAL;
	return 0;
}
