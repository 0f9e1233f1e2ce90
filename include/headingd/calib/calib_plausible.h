/* calib_plausible: whether a stored calibration is physically possible, with the limits the
 * fit applies when it accepts one (calib_quality_limits_defaults, calib_align_options_defaults):
 * a checksum proves a file is what was written, not that what was written makes sense, and
 * a hand-made or foreign file can carry a zero matrix, a mirror or offsets of 1e308.
 * Pure: no I/O. */
#ifndef HEADINGD_CALIB_PLAUSIBLE_H
#define HEADINGD_CALIB_PLAUSIBLE_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/engine/calib_model.h"

/* The largest magnetometer full scale of the supported parts: LSM303AGR +-49.152 gauss
 * (AGR datasheet Table 3); a hard-iron offset beyond it could never have been measured. */
#define CALIB_PLAUSIBLE_MAX_MAG_OFFSET_UT 4915.2
/* The largest accelerometer full scale: +-16 g (DLHC Table 3, AGR Table 3). */
#define CALIB_PLAUSIBLE_MAX_ACCEL_OFFSET_MPS2 (16.0 * 9.80665)

/* 0 when cal is plausible; else -EINVAL with the first reason in why ("the magnetometer
 * matrix has singular values 0..0, outside [0.2, 5]"). planar: the fit saw the horizontal
 * field only, so field_reference_ut has no lower bound but > 0. */
int calib_plausible_check(const struct calibration *cal, bool planar, char *why, size_t why_len);

#endif
