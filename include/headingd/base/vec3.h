/* vec3: the few 3-vector and 3x3-matrix operations every module needs, as inline
 * functions over plain double arrays (row-major matrices: m[row][col]).
 * Anything heavier (eigen decompositions, least squares) goes through LAPACKE. */
#ifndef HEADINGD_VEC3_H
#define HEADINGD_VEC3_H

#include <errno.h>
#include <math.h>
#include <string.h>

static inline double vec3_dot(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline double vec3_norm(const double a[3])
{
	return sqrt(vec3_dot(a, a));
}

static inline void vec3_cross(const double a[3], const double b[3], double out[3])
{
	double r[3] = {
		a[1] * b[2] - a[2] * b[1],
		a[2] * b[0] - a[0] * b[2],
		a[0] * b[1] - a[1] * b[0],
	};
	memcpy(out, r, sizeof(r));
}

static inline void vec3_scale(const double a[3], double k, double out[3])
{
	out[0] = a[0] * k;
	out[1] = a[1] * k;
	out[2] = a[2] * k;
}

static inline void vec3_add(const double a[3], const double b[3], double out[3])
{
	out[0] = a[0] + b[0];
	out[1] = a[1] + b[1];
	out[2] = a[2] + b[2];
}

static inline void vec3_sub(const double a[3], const double b[3], double out[3])
{
	out[0] = a[0] - b[0];
	out[1] = a[1] - b[1];
	out[2] = a[2] - b[2];
}

/* Unit vector along a; returns the norm (0 leaves out untouched). */
static inline double vec3_normalize(const double a[3], double out[3])
{
	double n = vec3_norm(a);

	if (n > 0.0)
		vec3_scale(a, 1.0 / n, out);
	return n;
}

static inline void mat3_identity(double m[3][3])
{
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			m[r][c] = r == c ? 1.0 : 0.0;
}

/* out = m * v */
static inline void mat3_mul_vec(const double m[3][3], const double v[3], double out[3])
{
	double r[3];

	for (int i = 0; i < 3; i++)
		r[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
	memcpy(out, r, sizeof(r));
}

/* out = m^T * v */
static inline void mat3_mul_vec_transposed(const double m[3][3], const double v[3], double out[3])
{
	double r[3];

	for (int i = 0; i < 3; i++)
		r[i] = m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2];
	memcpy(out, r, sizeof(r));
}

/* out = a * b (out may alias a or b) */
static inline void mat3_mul(const double a[3][3], const double b[3][3], double out[3][3])
{
	double r[3][3];

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
	memcpy(out, r, sizeof(r));
}

static inline void mat3_transpose(const double m[3][3], double out[3][3])
{
	double r[3][3];

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			r[i][j] = m[j][i];
	memcpy(out, r, sizeof(r));
}

/* Determinant, expanded along the first row. */
static inline double mat3_determinant(const double m[3][3])
{
	return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
	       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
	       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

/* inv = m^-1 by cofactors; -EDOM, inv untouched, when m is (nearly) singular: |det| at
 * most 1e-12 of the cube of its largest entry, so the test does not depend on the unit.
 * inv must not alias m. */
static inline int mat3_invert(const double m[3][3], double inv[3][3])
{
	double c[3][3], det, scale = 0.0;

	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;

			c[i][j] = m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1];
			scale = fmax(scale, fabs(m[i][j]));
		}
	/* the cofactors are at hand: expanding on them is the determinant's cheapest form */
	det = m[0][0] * c[0][0] + m[0][1] * c[0][1] + m[0][2] * c[0][2];
	if (!isfinite(det) || fabs(det) <= 1e-12 * scale * scale * scale || scale == 0.0)
		return -EDOM;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			inv[i][j] = c[j][i] / det;  /* adjugate = transposed cofactors */
	return 0;
}

/* Rotation from roll (about x), pitch (about y), yaw (about z), radians, applied
 * as R = Rz(yaw) * Ry(pitch) * Rx(roll): the aerospace ZYX sequence. */
static inline void mat3_from_euler_zyx(double roll_rad, double pitch_rad, double yaw_rad, double m[3][3])
{
	double cr = cos(roll_rad), sr = sin(roll_rad);
	double cp = cos(pitch_rad), sp = sin(pitch_rad);
	double cy = cos(yaw_rad), sy = sin(yaw_rad);

	m[0][0] = cy * cp;
	m[0][1] = cy * sp * sr - sy * cr;
	m[0][2] = cy * sp * cr + sy * sr;
	m[1][0] = sy * cp;
	m[1][1] = sy * sp * sr + cy * cr;
	m[1][2] = sy * sp * cr - cy * sr;
	m[2][0] = -sp;
	m[2][1] = cp * sr;
	m[2][2] = cp * cr;
}

#define DEG_PER_RAD (180.0 / M_PI)
#define RAD_PER_DEG (M_PI / 180.0)
#define STANDARD_GRAVITY_MPS2 9.80665

/* Wrap an angle in degrees into [0, 360). */
static inline double angle_wrap_360_deg(double a_deg)
{
	double r;

	/* fmod of an angle already in range is the angle itself (signed zeros too): the
	 * per-sample headings mostly are, and fmod is a call of ~90 instructions */
	if (a_deg >= 0.0 && a_deg < 360.0)
		return a_deg;
	r = fmod(a_deg, 360.0);

	if (r < 0.0)
		r += 360.0;
	if (r >= 360.0)
		r -= 360.0;
	return r;
}

/* Signed smallest difference a - b in degrees, in (-180, 180]. */
static inline double angle_diff_deg(double a_deg, double b_deg)
{
	double x = a_deg - b_deg;
	/* fmod(x, 360) is x itself below 360 in magnitude (NaN and infinities go to fmod) */
	double d = fabs(x) < 360.0 ? x : fmod(x, 360.0);

	if (d > 180.0)
		d -= 360.0;
	else if (d <= -180.0)
		d += 360.0;
	return d;
}

#endif
