/* mount: axis remap and boresight rotation from sensor to body frame (mount.h). */
#include "headingd/engine/mount.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

void mount_config_identity(struct mount_config *mount)
{
	for (int i = 0; i < 3; i++) {
		mount->axis_source[i] = i;
		mount->axis_sign[i] = 1;
	}
	mat3_identity(mount->boresight);
}

static const char *skip_separators(const char *p)
{
	while (*p == ',' || isspace((unsigned char)*p))
		p++;
	return p;
}

int mount_config_parse_remap(const char *text, struct mount_config *mount)
{
	int source[3], sign[3];
	bool used[3] = {false, false, false};
	const char *p;
	int parity = 0;

	if (!text)
		return -EINVAL;
	p = skip_separators(text);
	for (int i = 0; i < 3; i++) {
		int c;

		sign[i] = 1;
		if (*p == '+' || *p == '-') {
			sign[i] = *p == '-' ? -1 : 1;
			p++;
			while (isspace((unsigned char)*p))
				p++;
		}
		c = tolower((unsigned char)*p);
		if (c < 'x' || c > 'z')
			return -EINVAL;
		source[i] = c - 'x';
		if (used[source[i]])
			return -EINVAL;   /* the same sensor axis twice is no rotation */
		used[source[i]] = true;
		p++;
		/* one axis per token: "xy" is a typo, not two axes */
		if (*p && *p != ',' && !isspace((unsigned char)*p))
			return -EINVAL;
		p = skip_separators(p);
	}
	if (*p)
		return -EINVAL;

	/* determinant of a signed permutation = parity of the permutation * product of signs;
	 * -1 would mirror the frame and reverse every heading */
	for (int i = 0; i < 3; i++)
		for (int j = i + 1; j < 3; j++)
			if (source[i] > source[j])
				parity ^= 1;
	if ((parity ? -1 : 1) * sign[0] * sign[1] * sign[2] != 1)
		return -EINVAL;

	memcpy(mount->axis_source, source, sizeof(source));
	memcpy(mount->axis_sign, sign, sizeof(sign));
	return 0;
}

void mount_config_set_boresight_euler_deg(struct mount_config *mount, double roll_deg, double pitch_deg,
					  double yaw_deg)
{
	double frd[3][3];

	/* The angles mean what the reported ones mean (frames.h), which are defined in FRD:
	 * R_frd = Rz(yaw) Ry(pitch) Rx(roll) maps sensor FRD to body FRD. In FLU the same
	 * rotation is F R_frd F with F = diag(1, -1, -1) (F is its own inverse). */
	mat3_from_euler_zyx(roll_deg * RAD_PER_DEG, pitch_deg * RAD_PER_DEG, yaw_deg * RAD_PER_DEG, frd);
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			mount->boresight[r][c] = frd[r][c] * (r == 0 ? 1.0 : -1.0) * (c == 0 ? 1.0 : -1.0);
}

int mount_config_set_boresight_quaternion(struct mount_config *mount, const double q_wxyz[4])
{
	double n = 0.0, w, x, y, z;
	double (*m)[3] = mount->boresight;

	for (int i = 0; i < 4; i++) {
		if (!isfinite(q_wxyz[i]))
			return -EINVAL;
		n += q_wxyz[i] * q_wxyz[i];
	}
	n = sqrt(n);
	if (!(n > 1e-12))
		return -EINVAL;
	w = q_wxyz[0] / n;
	x = q_wxyz[1] / n;
	y = q_wxyz[2] / n;
	z = q_wxyz[3] / n;
	/* rotation matrix of the unit Hamilton quaternion (active: v' = q v q*) */
	m[0][0] = 1.0 - 2.0 * (y * y + z * z);
	m[0][1] = 2.0 * (x * y - w * z);
	m[0][2] = 2.0 * (x * z + w * y);
	m[1][0] = 2.0 * (x * y + w * z);
	m[1][1] = 1.0 - 2.0 * (x * x + z * z);
	m[1][2] = 2.0 * (y * z - w * x);
	m[2][0] = 2.0 * (x * z - w * y);
	m[2][1] = 2.0 * (y * z + w * x);
	m[2][2] = 1.0 - 2.0 * (x * x + y * y);
	return 0;
}

int mount_config_parse_boresight(const char *text, struct mount_config *mount)
{
	double v[5];
	int n = 0;
	const char *p;

	if (!text)
		return -EINVAL;
	p = skip_separators(text);
	while (*p) {
		char *end;

		if (n == 5)
			return -EINVAL;
		errno = 0;
		v[n] = strtod(p, &end);
		if (end == p || errno || !isfinite(v[n]))
			return -EINVAL;
		if (*end && *end != ',' && !isspace((unsigned char)*end))
			return -EINVAL;
		n++;
		p = skip_separators(end);
	}
	if (n == 3) {
		mount_config_set_boresight_euler_deg(mount, v[0], v[1], v[2]);
		return 0;
	}
	if (n == 4)
		return mount_config_set_boresight_quaternion(mount, v);
	return -EINVAL;
}

void mount_apply(const struct mount_config *mount, const double sensor[3], double body[3])
{
	double remapped[3];

	for (int i = 0; i < 3; i++)
		remapped[i] = mount->axis_sign[i] * sensor[mount->axis_source[i]];
	mat3_mul_vec(mount->boresight, remapped, body);
}
