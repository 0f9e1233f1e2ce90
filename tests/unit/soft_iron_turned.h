/* soft_iron_turned.h: the calibration tests' strong soft iron, a symmetric matrix whose axes
 * are not the sensor's (so no fit can get it right by luck along an axis). */
#ifndef HEADINGD_TESTS_SOFT_IRON_TURNED_H
#define HEADINGD_TESTS_SOFT_IRON_TURNED_H

#include "headingd/base/vec3.h"

/* S = R diag(scale) R', R turned 30/-20/40 deg. */
static inline void soft_iron_turned(const double scale[3], double s[3][3])
{
	double r[3][3], rt[3][3], d[3][3] = { { scale[0], 0, 0 }, { 0, scale[1], 0 }, { 0, 0, scale[2] } }, t[3][3];

	mat3_from_euler_zyx(30.0 * RAD_PER_DEG, -20.0 * RAD_PER_DEG, 40.0 * RAD_PER_DEG, r);
	mat3_mul(r, d, t);
	mat3_transpose(r, rt);
	mat3_mul(t, rt, s);
}

#endif
