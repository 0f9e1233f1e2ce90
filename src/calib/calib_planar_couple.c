/* calib_planar_couple: the horizontal field's coupling into the vertical axis, from a level
 * turn (see calib_fit.h).
 *
 * Soft iron in the vertical row makes the sensor's vertical reading pick up a share of the
 * horizontal field: z = offset + k1 Bx + k2 By + Bz. The in-plane fit cannot see it (it only
 * looks at the ring), and left in it makes the dip the gates see swing with the heading (at
 * 42 uT / -13 deg a 5 % coupling swings it by +-2.7 deg). A level turn does identify it: the
 * true vertical component is constant while the robot turns, so regressing the calibrated
 * vertical component (along each sample's own gravity, the way the engine measures the dip)
 * on the calibrated horizontal field gives k and its uncertainty. A tilt of the sensor on the
 * robot is not coupling: the accelerometer sees that tilt too, and the vertical is measured
 * along it, so only what the accelerometer does not explain is fitted. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/vec3.h"

/* A coupling above this is no soft iron a board shows: it is what a magnetometer tilted 14
 * deg against the accelerometer would show (a wrong axis mapping), so none is applied. A
 * small tilt between the two is coupling in the accelerometer's frame, and rightly removed. */
#define PLANAR_COUPLING_MAX 0.25

/* Two unit vectors completing up to a right-handed orthonormal basis: p1 the x axis (the y
 * axis when up is near x) with its vertical part removed, so a level z-up sensor gets x, y. */
static void plane_basis(const double up[3], double p1[3], double p2[3])
{
	int axis = fabs(up[0]) < 0.9 ? 0 : 1;

	for (int a = 0; a < 3; a++)
		p1[a] = (a == axis ? 1.0 : 0.0) - up[axis] * up[a];
	vec3_normalize(p1, p1);
	vec3_cross(up, p1, p2);
}

int calib_fit_planar_couple(struct calib_fit_result *res, const double (*mag)[3], const double (*acc)[3], size_t n,
			    double vertical_up_ut, struct calib_planar_coupling *out, struct error_info *err)
{
	double up[3] = { 0.0, 0.0, 0.0 }, p1[3], p2[3], ata[9] = { 0 }, atb[3] = { 0 }, inv[9], g3[3];
	double k[2], w_new[3][3], d[3], sum_y = 0.0, sum_y2 = 0.0, sum_r = 0.0, sum_r2 = 0.0, ssr, sigma2, shift, target;
	lapack_int ipiv[3];
	size_t used = 0;

	memset(out, 0, sizeof(*out));
	if (!res->has_plane || n < 12)
		return error_info_set(err, -EINVAL, "not a planar fit with at least 12 samples");
	for (size_t i = 0; i < n; i++)
		vec3_add(up, acc[i], up);
	if (vec3_normalize(up, up) <= 0.0)
		return error_info_set(err, -EINVAL, "no accelerometer data: the vertical is unknown");
	plane_basis(up, p1, p2);
	/* Least squares y = a + k1 x1 + k2 x2: y the vertical component along the sample's own
	 * gravity, x the horizontal components (about the mean vertical). */
	for (size_t i = 0; i < n; i++) {
		double c[3], u[3], row[3], y;

		if (vec3_normalize(acc[i], u) <= 0.0)
			continue;
		calib_model_apply(&res->model, mag[i], c);
		y = vec3_dot(c, u);
		row[0] = 1.0, row[1] = vec3_dot(c, p1), row[2] = vec3_dot(c, p2);
		for (int r = 0; r < 3; r++) {
			atb[r] += row[r] * y;
			for (int col = 0; col < 3; col++)
				ata[r * 3 + col] += row[r] * row[col];
		}
		sum_y += y;
		sum_y2 += y * y;
		used++;
	}
	if (used < 12)
		return error_info_set(err, -EINVAL, "only %zu samples with an accelerometer reading", used);
	memcpy(inv, ata, sizeof(inv));
	{
		double eye[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, sol[3];

		memcpy(sol, atb, sizeof(sol));
		if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, 3, 1, inv, 3, ipiv, sol, 1) != 0)
			return error_info_set(err, -EDOM, "the horizontal field does not vary: turn through a full circle");
		/* inv now holds the LU factors; the covariance needs the inverse itself */
		if (LAPACKE_dgetrs(LAPACK_ROW_MAJOR, 'N', 3, 3, inv, 3, ipiv, eye, 3) != 0)
			return error_info_set(err, -EDOM, "the horizontal field does not vary: turn through a full circle");
		memcpy(inv, eye, sizeof(inv));
		k[0] = sol[1];
		k[1] = sol[2];
		/* SSR = y'y - beta' A'y */
		ssr = sum_y2 - (sol[0] * atb[0] + sol[1] * atb[1] + sol[2] * atb[2]);
		sigma2 = fmax(0.0, ssr) / (double)(used - 3);
		out->sigma[0] = sqrt(sigma2 * inv[1 * 3 + 1]);
		out->sigma[1] = sqrt(sigma2 * inv[2 * 3 + 2]);
	}
	out->used = used;
	out->magnitude = hypot(k[0], k[1]);
	out->vertical_std_before_ut = sqrt(fmax(0.0, sum_y2 / (double)used - (sum_y / used) * (sum_y / used)));
	for (int a = 0; a < 3; a++) {
		g3[a] = k[0] * p1[a] + k[1] * p2[a];
		out->coupling[a] = g3[a];
		out->up[a] = up[a];
		out->axis[0][a] = p1[a];
		out->axis[1][a] = p2[a];
	}
	if (!(out->magnitude <= PLANAR_COUPLING_MAX)) {
		snprintf(out->verdict, sizeof(out->verdict),
			 "the vertical field changes with the heading by %.3f of the horizontal (more than %.2f, a "
			 "14 deg tilt of the magnetometer against the accelerometer): check the axis mapping "
			 "([mount]); not applied", out->magnitude, PLANAR_COUPLING_MAX);
		return error_info_set(err, -EDOM, "%s", out->verdict);
	}
	/* W' = (I - up g') W: only the vertical component changes, by what the horizontal puts in. */
	for (int r = 0; r < 3; r++)
		for (int col = 0; col < 3; col++) {
			double sum = 0.0;

			for (int j = 0; j < 3; j++)
				sum += ((r == j ? 1.0 : 0.0) - up[r] * g3[j]) * res->model.matrix[j][col];
			w_new[r][col] = sum;
		}
	/* The vertical level: the site's (WMM) when given, else the recording's as it was. */
	target = vertical_up_ut;
	{
		struct calib_model m = res->model;

		memcpy(m.matrix, w_new, sizeof(w_new));
		for (size_t i = 0; i < n; i++) {
			double c[3], u[3];

			if (vec3_normalize(acc[i], u) <= 0.0)
				continue;
			calib_model_apply(&m, mag[i], c);
			sum_r += vec3_dot(c, u);
			sum_r2 += vec3_dot(c, u) * vec3_dot(c, u);
		}
	}
	if (!isfinite(target))
		target = sum_y / (double)used;
	shift = sum_r / (double)used - target;
	/* Move the offset along d = W'^-1 up, which moves the corrected field along up only. */
	{
		double wm[9], rhs[3] = { up[0], up[1], up[2] };

		memcpy(wm, w_new, sizeof(wm));
		if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, 3, 1, wm, 3, ipiv, rhs, 1) != 0)
			return error_info_set(err, -EDOM, "the coupled soft-iron matrix is singular");
		memcpy(d, rhs, sizeof(d));
	}
	{
		double mean_r = sum_r / (double)used;

		out->vertical_std_after_ut = sqrt(fmax(0.0, sum_r2 / (double)used - mean_r * mean_r));
	}
	for (int a = 0; a < 3; a++)
		res->model.offset[a] += shift * d[a];
	memcpy(res->model.matrix, w_new, sizeof(w_new));
	out->applied = true;
	snprintf(out->verdict, sizeof(out->verdict),
		 "the vertical picks up (%.4f, %.4f, %.4f) +- (%.4f, %.4f) of the horizontal field (soft "
		 "iron the ring cannot see), removed: vertical sd %.2f -> %.2f uT over %zu samples", g3[0], g3[1],
		 g3[2], out->sigma[0], out->sigma[1], out->vertical_std_before_ut, out->vertical_std_after_ut, used);
	calib_fit_reason_append(res->reason, sizeof(res->reason), "; %s", out->verdict);
	return 0;
}
