/* calib_model: applying W*(raw-b) and the alignment against hand-computed values. */
#include "check.h"

#include "headingd/engine/calib_model.h"

int main(void)
{
	struct calibration cal;
	double raw[3] = { 30.0, -10.0, 5.0 };
	double out[3];

	calibration_identity(&cal);
	calibration_apply_mag(&cal, raw, out);
	CHECK_NEAR(out[0], 30.0, 0.0);
	CHECK_NEAR(out[1], -10.0, 0.0);
	CHECK_NEAR(out[2], 5.0, 0.0);

	/* b = (10, 0, 5), W = diag(2, 1, 0.5), A = 90 deg about z: x -> y. */
	cal.has_mag = true;
	cal.mag.offset[0] = 10.0;
	cal.mag.offset[2] = 5.0;
	cal.mag.matrix[0][0] = 2.0;
	cal.mag.matrix[2][2] = 0.5;
	cal.mag_alignment[0][0] = 0.0;
	cal.mag_alignment[0][1] = -1.0;
	cal.mag_alignment[1][0] = 1.0;
	cal.mag_alignment[1][1] = 0.0;
	calibration_apply_mag(&cal, raw, out);
	/* W(raw-b) = (40, -10, 0); A * that = (10, 40, 0) */
	CHECK_NEAR(out[0], 10.0, 1e-12);
	CHECK_NEAR(out[1], 40.0, 1e-12);
	CHECK_NEAR(out[2], 0.0, 1e-12);
	return check_exit();
}
