/* mount: how the sensor sits in the robot. body = boresight * remap(sensor), applied to
 * both the magnetometer and the accelerometer after calibration (the calibration lives
 * in the sensor frame, where it was fitted).
 *
 * Remap: config text "x, y, z" or "-y, x, z": entry i names the sensor axis (with sign)
 * that becomes body axis i (body FLU: x forward, y left, z up; frames.h). It must be a
 * proper rotation: a mirrored remap would flip the sense of every heading.
 *
 * Boresight: the small rotation left after the remap, i.e. the attitude of the remapped
 * sensor in the body, in the same sense as the reported angles (frames.h). A sensor
 * turned 2 deg clockwise (seen from above) in a level body has boresight yaw +2; nose
 * up pitch +, right side down roll +. As a quaternion (w, x, y, z; Hamilton) it is the
 * rotation taking sensor coordinates to body coordinates in the FLU axes:
 * v_body = q v_sensor q*. Pure functions, no I/O. */
#ifndef HEADINGD_MOUNT_H
#define HEADINGD_MOUNT_H

/* axis_source[i] is the sensor axis (0..2) that becomes body axis i, axis_sign[i] is +1 or
 * -1. boresight is the FLU rotation sensor(remapped) -> body; identity when none. */
struct mount_config {
	int axis_source[3];
	int axis_sign[3];
	double boresight[3][3];
};

/* Identity remap and boresight. */
void mount_config_identity(struct mount_config *mount);

/* Parse "x, y, z" / "-y, x, z" (case-insensitive, optional '+', commas or blanks).
 * Returns 0, or -EINVAL when the text is not three distinct signed axes or the result is
 * a mirror (determinant -1); the mount is left unchanged on error. The boresight is kept. */
int mount_config_parse_remap(const char *text, struct mount_config *mount);

/* Boresight from roll, pitch, yaw in degrees (meaning above). */
void mount_config_set_boresight_euler_deg(struct mount_config *mount, double roll_deg, double pitch_deg,
					  double yaw_deg);

/* Boresight from a quaternion w, x, y, z (normalised here). -EINVAL for a zero or
 * non-finite quaternion (mount unchanged). */
int mount_config_set_boresight_quaternion(struct mount_config *mount, const double q_wxyz[4]);

/* Parse config text: three numbers "roll, pitch, yaw" (degrees) or four "w, x, y, z"
 * (quaternion). Returns 0 or -EINVAL (mount unchanged). */
int mount_config_parse_boresight(const char *text, struct mount_config *mount);

/* body = boresight * remap(sensor). out may alias in. */
void mount_apply(const struct mount_config *mount, const double sensor[3], double body[3]);

#endif
