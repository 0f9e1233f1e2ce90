/* calib_model: the correction a calibration applies, m = W * (m_raw - b).
 *
 * b is the hard-iron offset (or accelerometer bias), W a 3x3 soft-iron (or scale)
 * matrix: symmetric from the sphere, diagonal and ellipsoid fits, not from a planar one
 * (its vertical row also takes out the horizontal field's coupling into z, which a level
 * turn identifies: calib_fit_planar_couple). The magnetometer additionally gets a small
 * rotation A into the accelerometer frame (the part of the error an ellipsoid cannot see,
 * because its W is symmetric): m_aligned = A * W * (m_raw - b). Pure data and pure
 * functions; nothing here assumes W symmetric. */
#ifndef HEADINGD_CALIB_MODEL_H
#define HEADINGD_CALIB_MODEL_H

#include <stdbool.h>

struct calib_model {
	double offset[3];     /* b: same units as the input (uT, m/s^2) */
	double matrix[3][3];  /* W: dimensionless */
};

/* Everything the heading pipeline needs from a calibration file. */
struct calibration {
	bool has_mag;
	struct calib_model mag;
	double mag_alignment[3][3];   /* A: rotation mag frame -> accel frame (identity if unknown) */
	double field_reference_ut;    /* |m| after correction (WMM total field or fitted radius) */
	bool has_dip_reference;
	double dip_reference_deg;     /* mean dip of the calibrated field seen during the fit */
	bool has_accel;
	struct calib_model accel;
};

void calib_model_identity(struct calib_model *model);
void calib_model_apply(const struct calib_model *model, const double raw[3], double out[3]);

/* Uncalibrated: identity models, no alignment, has_mag/has_accel false, reference 0. */
void calibration_identity(struct calibration *cal);

/* Corrected magnetometer vector in the accelerometer frame: A * W * (raw - b).
 * With has_mag false, the raw vector is passed through. */
void calibration_apply_mag(const struct calibration *cal, const double raw_ut[3], double out_ut[3]);

/* Corrected accelerometer vector (raw passed through when has_accel is false). */
void calibration_apply_accel(const struct calibration *cal, const double raw_mps2[3], double out_mps2[3]);

#endif
