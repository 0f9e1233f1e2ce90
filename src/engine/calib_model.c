/* calib_model: applying a stored calibration to one sample (see calib_model.h). */
#include "headingd/engine/calib_model.h"

#include <string.h>

#include "headingd/base/vec3.h"

void calib_model_identity(struct calib_model *model)
{
	memset(model->offset, 0, sizeof(model->offset));
	mat3_identity(model->matrix);
}

void calib_model_apply(const struct calib_model *model, const double raw[3], double out[3])
{
	double centred[3];

	vec3_sub(raw, model->offset, centred);
	mat3_mul_vec(model->matrix, centred, out);
}

void calibration_identity(struct calibration *cal)
{
	memset(cal, 0, sizeof(*cal));
	calib_model_identity(&cal->mag);
	calib_model_identity(&cal->accel);
	mat3_identity(cal->mag_alignment);
}

void calibration_apply_mag(const struct calibration *cal, const double raw_ut[3], double out_ut[3])
{
	double corrected[3];

	if (!cal->has_mag) {
		memmove(out_ut, raw_ut, 3 * sizeof(double));
		return;
	}
	calib_model_apply(&cal->mag, raw_ut, corrected);
	mat3_mul_vec(cal->mag_alignment, corrected, out_ut);
}

void calibration_apply_accel(const struct calibration *cal, const double raw_mps2[3], double out_mps2[3])
{
	if (!cal->has_accel) {
		memmove(out_mps2, raw_mps2, 3 * sizeof(double));
		return;
	}
	calib_model_apply(&cal->accel, raw_mps2, out_mps2);
}
