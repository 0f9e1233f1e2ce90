/* calib_ladder: choosing how many calibration parameters the samples can identify, the
 * planar fit at the bottom of the ladder, the methods' names and dispatch (see calib_fit.h).
 *
 * Why a ladder: a ground robot that only yaws sweeps a ring, not a sphere. A full 9-parameter
 * ellipsoid through a ring is unconstrained across the ring's plane, and least squares
 * happily returns a huge or indefinite W that fits the noise. Flight-controller calibrators
 * step down instead; so do we, and we say which model was used and why. */
#include "headingd/calib/calib_fit.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/calib/sphere_coverage.h"
#include "headingd/base/vec3.h"

#include "calib_refine.h"

/* Thresholds on the sample distribution. A full sphere of directions has covariance
 * eigenvalues 1/3 each; a hemisphere 1/12 for its axis; a ring 0. The numbers below keep
 * the 9-parameter fit for caps of about 60 deg half-angle and more, and drop to planar when
 * the thinnest extent of the raw cloud is under a fifth of its widest. */
#define PLANAR_SPREAD_RATIO 0.2
#define ELLIPSOID_MIN_DIR_EIG 0.03
#define ELLIPSOID_MIN_COVERAGE 0.15
#define DIAGONAL_MIN_DIR_EIG 0.015
#define SPHERE_MIN_DIR_EIG 0.005
/* Soft iron beyond a 4:1 axis ratio is not a host's iron, it is an unidentified axis. A
 * steel chassis close to the board reaches 3.3:1 (a tumble through it gives W S within
 * 0.0014 of a multiple of I, test_calib_identifiability); this check is the one that catches
 * an ellipsoid run off on a cap, well beyond 4. */
#define MAX_AXIS_RATIO 4.0
#define MAX_CONDITION 1e9

size_t calib_fit_rows_mag(const struct sample *samples, size_t n, double (*rows)[3])
{
	size_t k = 0;

	for (size_t i = 0; i < n; i++) {
		if (!samples[i].has_mag || (samples[i].saturated & SAMPLE_SAT_MAG_ANY))
			continue;
		memcpy(rows[k++], samples[i].mag_ut, sizeof(rows[0]));
	}
	return k;
}

size_t calib_fit_rows_accel(const struct sample *samples, size_t n, double (*rows)[3])
{
	size_t k = 0;

	for (size_t i = 0; i < n; i++) {
		if (!samples[i].has_accel || (samples[i].saturated & SAMPLE_SAT_ACCEL_ANY))
			continue;
		memcpy(rows[k++], samples[i].accel_mps2, sizeof(rows[0]));
	}
	return k;
}

/* Mean and covariance eigen decomposition (ascending; vectors in columns, row-major). */
static int covariance_eigen(const double (*v)[3], size_t n, const double centre[3], bool unit,
			    double mean[3], double eig[3], double vec[9])
{
	double c[9] = {0};

	memset(mean, 0, 3 * sizeof(double));
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(v[i], centre, d);
		if (unit && vec3_normalize(d, d) <= 0.0)
			continue;
		for (int a = 0; a < 3; a++)
			mean[a] += d[a] / (double)n;
	}
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(v[i], centre, d);
		if (unit && vec3_normalize(d, d) <= 0.0)
			continue;
		vec3_sub(d, mean, d);
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				c[a * 3 + b] += d[a] * d[b] / (double)n;
	}
	memcpy(vec, c, sizeof(c));
	return LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 3, vec, 3, eig) == 0 ? 0 : -EDOM;
}

/* Directions of the points about centre: their covariance eigenvalues and the share of the
 * sphere's cells they reach. */
static int direction_spread(const double (*v)[3], size_t n, const double centre[3], double eig[3],
			    double *coverage, double *largest_gap_deg)
{
	struct sphere_coverage cov;
	double mean[3], vec[9];

	if (covariance_eigen(v, n, centre, true, mean, eig, vec) != 0)
		return -EDOM;
	sphere_coverage_init(&cov, SPHERE_COVERAGE_DEFAULT_CELLS);
	sphere_coverage_add_all(&cov, v, n, centre);
	*coverage = sphere_coverage_fraction(&cov, 1);
	*largest_gap_deg = sphere_coverage_largest_gap_deg(&cov);
	return 0;
}

/* The richest model directions with these numbers support (planar only from a thin raw
 * extent, which the caller has already ruled out). */
static enum calib_method direction_richest(const double eig[3], double coverage)
{
	if (eig[0] >= ELLIPSOID_MIN_DIR_EIG && coverage >= ELLIPSOID_MIN_COVERAGE)
		return CALIB_METHOD_ELLIPSOID;
	if (eig[0] >= DIAGONAL_MIN_DIR_EIG)
		return CALIB_METHOD_DIAGONAL;
	if (eig[0] >= SPHERE_MIN_DIR_EIG)
		return CALIB_METHOD_SPHERE;
	return CALIB_METHOD_PLANAR;
}

/* Directions about the sphere's centre undercount a long ellipsoid: a tumble through 3.3:1
 * soft iron bunches them along the long axis (smallest eigenvalue 0.0000 to 0.0006 at the
 * three sites, "one plane"), and the sphere's own centre runs off along it. Whitening by
 * the raw covariance would not do: it makes a cap look like a sphere too. What tells them
 * apart is the ellipsoid's correction: it maps a tumble's points onto the unit sphere and
 * their directions then span it, while on a cap a right correction leaves a cap (and a wrong
 * one is the ellipsoid rung's to reject: the plausibility check here, the quality checks in
 * the pipeline's ladder, after which the ladder steps down). Tried only when the raw cloud
 * is not flat and the sphere's centre does not already see a full sphere. On success the
 * corrected directions replace the sphere-centred ones where they support a richer model. */
static void corrected_directions(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
				 struct calib_identifiability *id)
{
	static const double origin[3] = {0, 0, 0};
	struct calib_fit_result *fit = malloc(sizeof(*fit));
	double (*c)[3] = malloc(n * sizeof(*c)), eig[3], coverage, gap;
	struct error_info err;

	if (fit && c && calib_fit_rung(CALIB_METHOD_ELLIPSOID, raw, n, opt, fit, &err) == 0) {
		for (size_t i = 0; i < n; i++)
			calib_model_apply(&fit->model, raw[i], c[i]);
		/* richer is earlier in enum calib_method (ellipsoid, diagonal, sphere, planar) */
		if (direction_spread((const double (*)[3])c, n, origin, eig, &coverage, &gap) == 0 &&
		    direction_richest(eig, coverage) < id->richest) {
			memcpy(id->direction_eig, eig, sizeof(eig));
			id->coverage = coverage;
			id->largest_gap_deg = gap;
			id->richest = direction_richest(eig, coverage);
			id->corrected = true;
		}
	}
	free(fit);
	free(c);
}

void calib_fit_identifiability(const double (*raw)[3], size_t n, struct calib_identifiability *id)
{
	static const double origin[3] = {0, 0, 0};
	static const char *const seen[] = {"", " after the ellipsoid's correction"};
	struct calib_fit_options opt;
	struct calib_fit_result sphere;
	double mean[3], eig[3], vec[9], sphere_eig0;
	const char *how;

	memset(id, 0, sizeof(*id));
	id->richest = CALIB_METHOD_PLANAR;
	if (n < 10 || covariance_eigen(raw, n, origin, false, mean, eig, vec) != 0) {
		snprintf(id->reason, sizeof(id->reason), "only %zu usable samples", n);
		return;
	}
	id->spread_ratio = eig[2] > 0.0 ? sqrt(fmax(0.0, eig[0]) / eig[2]) : 0.0;
	for (int a = 0; a < 3; a++)
		id->plane_normal[a] = vec[a * 3 + 0];

	calib_fit_options_defaults(&opt);
	opt.robust = CALIB_ROBUST_HUBER;
	opt.max_iterations = 15;
	opt.max_samples = 2000;
	if (calib_fit_sphere(raw, n, &opt, &sphere, NULL) != 0) {
		snprintf(id->reason, sizeof(id->reason), "not even a sphere fits the samples");
		return;
	}
	if (direction_spread(raw, n, sphere.model.offset, id->direction_eig, &id->coverage, &id->largest_gap_deg) != 0)
		return;
	sphere_eig0 = id->direction_eig[0];
	if (id->spread_ratio < PLANAR_SPREAD_RATIO) {
		id->richest = CALIB_METHOD_PLANAR;
		snprintf(id->reason, sizeof(id->reason),
			 "samples lie near a plane (thinnest/widest extent %.3f < %.2f): only in-plane "
			 "offset and scale are identifiable", id->spread_ratio, PLANAR_SPREAD_RATIO);
		return;
	}
	id->richest = direction_richest(id->direction_eig, id->coverage);
	if (id->richest != CALIB_METHOD_ELLIPSOID)
		corrected_directions(raw, n, &opt, id);
	how = seen[id->corrected];
	switch (id->richest) {
	case CALIB_METHOD_ELLIPSOID:
		snprintf(id->reason, sizeof(id->reason),
			 "directions span the sphere%s (smallest direction eigenvalue %.3f >= %.3f, coverage %.0f %%)",
			 how, id->direction_eig[0], ELLIPSOID_MIN_DIR_EIG, 100.0 * id->coverage);
		break;
	case CALIB_METHOD_DIAGONAL:
		snprintf(id->reason, sizeof(id->reason),
			 "partial sphere%s (smallest direction eigenvalue %.3f, coverage %.0f %%): "
			 "off-diagonal soft iron not identifiable", how, id->direction_eig[0], 100.0 * id->coverage);
		break;
	case CALIB_METHOD_SPHERE:
		snprintf(id->reason, sizeof(id->reason),
			 "small cap of directions%s (smallest direction eigenvalue %.3f): offset and radius only",
			 how, id->direction_eig[0]);
		break;
	default:
		snprintf(id->reason, sizeof(id->reason),
			 "directions nearly in one plane (smallest direction eigenvalue %.4f < %.3f)",
			 id->direction_eig[0], SPHERE_MIN_DIR_EIG);
		break;
	}
	if (id->corrected)
		calib_fit_reason_append(id->reason, sizeof(id->reason), "; about the sphere's centre %.4f",
					sphere_eig0);
}

/* Ratio of the largest to smallest eigenvalue of a symmetric 3x3 (INFINITY if not PD). */
static double axis_ratio(const double m[3][3])
{
	double copy[9], eig[3];

	memcpy(copy, m, sizeof(copy));
	if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', 3, copy, 3, eig) != 0 || !(eig[0] > 0.0))
		return INFINITY;
	return eig[2] / eig[0];
}

/* 2-D conic x'Ax + 2v'x = 1 on the first two columns -> centre and 2x2 W onto the unit circle. */
static int planar_start(const double (*x)[3], size_t n, double b[3], double w[3][3])
{
	double *a = malloc(n * 6 * sizeof(double)), *rhs, p[5], eig[2], vec[4];
	double m[2][2], c[2], k;
	int rc;

	if (!a)
		return -ENOMEM;
	rhs = a + n * 5;
	for (size_t i = 0; i < n; i++) {
		double *row = a + i * 5;

		row[0] = x[i][0] * x[i][0];
		row[1] = x[i][1] * x[i][1];
		row[2] = 2 * x[i][0] * x[i][1];
		row[3] = 2 * x[i][0];
		row[4] = 2 * x[i][1];
		rhs[i] = 1.0;
	}
	rc = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)n, 5, 1, a, 5, rhs, 1);
	memcpy(p, rhs, sizeof(p));
	free(a);
	memset(b, 0, 3 * sizeof(double));
	mat3_identity(w);
	if (rc != 0)
		return 0; /* the unit circle about the mean is a fine start for LM */
	vec[0] = p[0], vec[1] = p[2], vec[2] = p[2], vec[3] = p[1];
	if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 2, vec, 2, eig) != 0 || !(eig[0] * eig[1] > 0.0))
		return 0;
	for (int e = 0; e < 2; e++) {
		double t = (vec[0 * 2 + e] * p[3] + vec[1 * 2 + e] * p[4]) / eig[e];

		if (e == 0)
			c[0] = c[1] = 0.0;
		c[0] -= vec[0 * 2 + e] * t;
		c[1] -= vec[1 * 2 + e] * t;
	}
	k = 1.0 + p[0] * c[0] * c[0] + 2 * p[2] * c[0] * c[1] + p[1] * c[1] * c[1];
	if (!(eig[0] / k > 0.0 && eig[1] / k > 0.0))
		return 0;
	for (int r = 0; r < 2; r++)
		for (int col = 0; col < 2; col++)
			m[r][col] = vec[r * 2 + 0] * sqrt(eig[0] / k) * vec[col * 2 + 0] +
				    vec[r * 2 + 1] * sqrt(eig[1] / k) * vec[col * 2 + 1];
	b[0] = c[0], b[1] = c[1];
	w[0][0] = m[0][0], w[0][1] = w[1][0] = m[0][1], w[1][1] = m[1][1];
	return 0;
}

/* A robot yaws about its own vertical, which is nearly always a sensor axis: when the
 * fitted plane normal is within PLANE_SNAP_DEG of one, use the axis itself, so a few
 * tilted rows do not tip the plane and "z left alone" means exactly z. */
#define PLANE_SNAP_DEG 15.0
static void snap_to_axis(double nrm[3], double e1[3], double e2[3])
{
	int axis = 0;

	for (int a = 1; a < 3; a++)
		if (fabs(nrm[a]) > fabs(nrm[axis]))
			axis = a;
	if (fabs(nrm[axis]) < cos(PLANE_SNAP_DEG * RAD_PER_DEG))
		return;
	memset(nrm, 0, 3 * sizeof(double));
	nrm[axis] = 1.0;
	/* e1 = the old e1 with its normal component removed; e2 = n x e1. */
	e1[axis] = 0.0;
	vec3_normalize(e1, e1);
	vec3_cross(nrm, e1, e2);
}

int calib_fit_planar(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		     struct calib_fit_result *res, struct error_info *err)
{
	static const double origin[3] = {0, 0, 0};
	struct calib_refine_report rep;
	double mean[3], eig[3], vec[9], e1[3], e2[3], nrm[3], s2 = 0.0, s, b[3], w[3][3];
	double w2[2][2], det, r_h, pb[2], vert = 0.0;
	double (*x)[3];
	int rc;

	memset(res, 0, sizeof(*res));
	res->method = CALIB_METHOD_PLANAR;
	res->sample_count = n;
	if (n < 12)
		return error_info_set(err, -EINVAL,
				      "planar fit needs at least 12 samples, got %zu: turn the robot through a full circle", n);
	if (covariance_eigen(raw, n, origin, false, mean, eig, vec) != 0)
		return error_info_set(err, -EDOM, "cannot analyse the sample spread");
	for (int a = 0; a < 3; a++) {
		e1[a] = vec[a * 3 + 2];
		e2[a] = vec[a * 3 + 1];
	}
	vec3_cross(e1, e2, nrm);
	snap_to_axis(nrm, e1, e2);
	x = malloc(n * sizeof(*x));
	if (!x)
		return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(raw[i], mean, d);
		x[i][0] = vec3_dot(d, e1);
		x[i][1] = vec3_dot(d, e2);
		x[i][2] = 0.0;
		s2 += (x[i][0] * x[i][0] + x[i][1] * x[i][1]) / (double)n;
	}
	s = sqrt(s2);
	if (!(s > 0.0)) {
		free(x);
		return error_info_set(err, -EDOM, "all samples are identical: turn the robot through a full circle");
	}
	for (size_t i = 0; i < n; i++) {
		x[i][0] /= s;
		x[i][1] /= s;
	}
	rc = planar_start((const double (*)[3])x, n, b, w);
	if (rc == 0)
		rc = calib_fit_refine((const double (*)[3])x, n, CALIB_METHOD_PLANAR, opt, b, w, NULL, &rep);
	free(x);
	if (rc)
		return error_info_set(err, rc, "planar fit failed on %zu samples: turn the robot through "
				      "at least one full circle", n);
	w2[0][0] = w[0][0] / s, w2[0][1] = w[0][1] / s, w2[1][0] = w[1][0] / s, w2[1][1] = w[1][1] / s;
	det = w2[0][0] * w2[1][1] - w2[0][1] * w2[1][0];
	if (!(det > 0.0) || !(w2[0][0] > 0.0))
		return error_info_set(err, -EDOM, "planar fit is not an ellipse: the samples do not "
				      "close a circle; turn through 360 degrees");
	r_h = 1.0 / sqrt(det);
	pb[0] = b[0] * s, pb[1] = b[1] * s;
	/* Offset along the plane normal is unobservable: leave that component of the raw
	 * field alone (offset 0, gain 1), exactly as z for a level robot. */
	{
		double along = vec3_dot(mean, nrm);

		for (int a = 0; a < 3; a++)
			res->model.offset[a] = mean[a] - along * nrm[a] + pb[0] * e1[a] + pb[1] * e2[a];
	}
	for (int r = 0; r < 3; r++) {
		for (int c = 0; c < 3; c++) {
			double basis_r[2] = {e1[r], e2[r]}, basis_c[2] = {e1[c], e2[c]}, sum = nrm[r] * nrm[c];

			for (int i = 0; i < 2; i++)
				for (int j = 0; j < 2; j++)
					sum += basis_r[i] * w2[i][j] * r_h * basis_c[j];
			res->model.matrix[r][c] = sum;
		}
	}
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(raw[i], res->model.offset, d);
		vert += vec3_dot(d, nrm) / (double)n;
	}
	res->radius = r_h;
	res->field_reference = opt->expected_field > 0.0 ? opt->expected_field : sqrt(r_h * r_h + vert * vert);
	res->residual_rms = rep.rms * r_h;
	/* As % of the field, like every other fit's and as the limit and the expected heading
	 * error read it: of the site's total field when known. Of the ring's radius it would be
	 * the same noise over the horizontal part only, 1/cos(inclination) larger (2.4x at 65
	 * deg), and 0.6 uT of noise alone at 25 uT / -65 deg (5.7 % of the 10.6 uT ring) would
	 * fail the 3 % limit a tumble there passes at 2.4 %. Without a site, of the radius. */
	res->residual_rms_pct = 100.0 * res->residual_rms / (opt->expected_field > 0.0 ? opt->expected_field : r_h);
	res->outlier_count = rep.outliers;
	res->iterations = rep.iterations;
	res->converged = rep.converged;
	res->condition_number = rep.condition_number;
	res->has_plane = true;
	memcpy(res->plane_normal, nrm, sizeof(nrm));
	snprintf(res->reason, sizeof(res->reason),
		 "planar fit requested: in-plane offset and scale; the offset along the plane normal "
		 "(%.2f, %.2f, %.2f) is not in the data (0 here)", nrm[0], nrm[1], nrm[2]);
	return 0;
}

/* A level robot turning: the plane normal is the vertical, so the field's component along it
 * is the site's vertical field, which the WMM knows. That fixes the offset the ring cannot
 * (a z hard iron left in flips the dip and holds every heading at a shallow site), and the
 * in-plane scale goes to the horizontal field, so |B| and the dip the gates see are the
 * site's. The up sense comes from gravity: the mean specific force points up. */
#define PLANAR_LEVEL_MAX_DEG 15.0
int calib_fit_planar_set_vertical(struct calib_fit_result *res, const double (*raw)[3], size_t n,
				  const double up_mps2[3], double field_ut, double inclination_deg,
				  struct error_info *err)
{
	const double *nrm = res->plane_normal;
	double up[3], along = 0.0, cos_up, sense, vertical_up_ut, horizontal_ut, k, shift;

	if (!res->has_plane || n == 0)
		return error_info_set(err, -EINVAL, "not a planar fit");
	if (!(field_ut > 0.0) || !isfinite(inclination_deg))
		return error_info_set(err, -EINVAL, "no site field: give a [location]");
	if (vec3_normalize(up_mps2, up) <= 0.0)
		return error_info_set(err, -EINVAL, "no accelerometer data: up and down cannot be told apart");
	cos_up = vec3_dot(up, nrm);
	if (fabs(cos_up) < cos(PLANAR_LEVEL_MAX_DEG * RAD_PER_DEG))
		return error_info_set(err, -EDOM, "gravity is %.0f deg from the turning axis (more than %.0f): the "
				      "robot was not level while it turned", acos(fmin(1.0, fabs(cos_up))) * DEG_PER_RAD,
				      PLANAR_LEVEL_MAX_DEG);
	sense = cos_up > 0.0 ? 1.0 : -1.0;
	/* Inclination is positive down; up is the opposite sense. */
	vertical_up_ut = -field_ut * sin(inclination_deg * RAD_PER_DEG);
	horizontal_ut = field_ut * cos(inclination_deg * RAD_PER_DEG);
	for (size_t i = 0; i < n; i++) {
		double d[3];

		vec3_sub(raw[i], res->model.offset, d);
		along += vec3_dot(d, nrm) / (double)n;
	}
	shift = along - sense * vertical_up_ut;
	for (int a = 0; a < 3; a++)
		res->model.offset[a] += shift * nrm[a];
	k = res->radius > 0.0 ? horizontal_ut / res->radius : 1.0;
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++) {
			double nn = nrm[r] * nrm[c];

			res->model.matrix[r][c] = k * (res->model.matrix[r][c] - nn) + nn;
		}
	res->field_reference = field_ut;
	calib_fit_reason_append(res->reason, sizeof(res->reason),
				"; offset along the plane normal from the WMM vertical field (%.2f uT up at %.1f uT, "
				"inclination %.1f deg): %.2f uT; in-plane scale x%.4f to the horizontal %.2f uT",
				vertical_up_ut, field_ut, inclination_deg, vec3_dot(res->model.offset, nrm), k,
				horizontal_ut);
	return 0;
}

static int fit_one(enum calib_method method, const double (*raw)[3], size_t n,
		   const struct calib_fit_options *opt, struct calib_fit_result *res, struct error_info *err)
{
	switch (method) {
	case CALIB_METHOD_ELLIPSOID: return calib_fit_ellipsoid(raw, n, opt, res, err);
	case CALIB_METHOD_DIAGONAL: return calib_fit_diagonal(raw, n, opt, res, err);
	case CALIB_METHOD_SPHERE: return calib_fit_sphere(raw, n, opt, res, err);
	case CALIB_METHOD_PLANAR: return calib_fit_planar(raw, n, opt, res, err);
	case CALIB_METHOD_MINMAX: return calib_fit_minmax(raw, n, opt, res, err);
	default: return error_info_set(err, -EINVAL, "unknown calibration method %d", (int)method);
	}
}

int calib_fit_rung(enum calib_method method, const double (*raw)[3], size_t n,
		   const struct calib_fit_options *opt, struct calib_fit_result *res, struct error_info *err)
{
	double ratio;
	int rc = fit_one(method, raw, n, opt, res, err);

	if (rc != 0 || method == CALIB_METHOD_PLANAR || method == CALIB_METHOD_MINMAX)
		return rc;
	ratio = axis_ratio(res->model.matrix);
	if (ratio > MAX_AXIS_RATIO || !(res->condition_number < MAX_CONDITION))
		return error_info_set(err, -EDOM, "implausible: soft-iron axis ratio %.2f (at most %.1f), "
				      "condition %.2g (below %.0g)", ratio, MAX_AXIS_RATIO,
				      res->condition_number, MAX_CONDITION);
	return 0;
}

/* Planar is the ladder's last rung only for samples near a ring: on directions that span
 * more than a thin band a planar model leaves the out-of-plane part uncorrected, and any
 * richer model that fails there has told us the recording, not the model, is at fault. */
enum calib_method calib_fit_rung_next(const struct calib_identifiability *id, enum calib_method method)
{
	switch (method) {
	case CALIB_METHOD_ELLIPSOID: return CALIB_METHOD_DIAGONAL;
	case CALIB_METHOD_DIAGONAL: return CALIB_METHOD_SPHERE;
	case CALIB_METHOD_SPHERE:
		return id->richest == CALIB_METHOD_PLANAR || id->direction_eig[0] < DIAGONAL_MIN_DIR_EIG
			       ? CALIB_METHOD_PLANAR : CALIB_METHOD_AUTO;
	default: return CALIB_METHOD_AUTO;
	}
}

/* The rungs' errors are quoted whole: CALIB_FIT_REASON_SIZE counts them at this length. */
_Static_assert(ERROR_INFO_TEXT_MAX <= CALIB_REASON_STEP_MAX, "a rung's error fits its entry of the reason");

void calib_fit_reason_append(char *why, size_t size, const char *fmt, ...)
{
	size_t len = strnlen(why, size), cut = strlen(CALIB_REASON_CUT);
	va_list ap;
	int n;

	va_start(ap, fmt);
	/* a full text (len + 1 == size, or no NUL at all) takes nothing more, but is still cut */
	n = len + 1 < size ? vsnprintf(why + len, size - len, fmt, ap) : vsnprintf(NULL, 0, fmt, ap);
	va_end(ap);
	if (n > 0 && len + (size_t)n >= size && size > cut)
		memcpy(why + size - 1 - cut, CALIB_REASON_CUT, cut + 1);
}

int calib_fit_auto(const double (*raw)[3], size_t n, const struct calib_fit_options *opt,
		   struct calib_fit_result *res, struct error_info *err)
{
	struct calib_identifiability id;
	char why[sizeof(res->reason)] = "";
	enum calib_method method;
	int rc = -EDOM;

	if (n < 12)
		return error_info_set(err, -EINVAL, "only %zu samples: record at least a few hundred while "
				      "rotating the sensor through all orientations", n);
	calib_fit_identifiability(raw, n, &id);
	snprintf(why, sizeof(why), "%s", id.reason);
	for (method = id.richest; method != CALIB_METHOD_AUTO; method = calib_fit_rung_next(&id, method)) {
		struct error_info step_err;

		error_info_clear(&step_err);
		rc = calib_fit_rung(method, raw, n, opt, res, &step_err);
		if (rc == 0)
			break;
		calib_fit_reason_append(why, sizeof(why), "; %s left: %s", calib_method_name(method), step_err.text);
	}
	if (rc != 0) {
		/* the fix first: the rungs' story may not fit the message, and is cut visibly */
		error_info_set(err, rc, "no calibration model fits these %zu samples: record again, rotating "
			       "through every orientation the robot allows", n);
		if (err)
			calib_fit_reason_append(err->text, sizeof(err->text), " (%s)", why);
		return rc;
	}
	calib_fit_reason_append(why, sizeof(why), "; used %s", calib_method_name(method));
	memcpy(res->reason, why, sizeof(why));
	return 0;
}

int calib_fit_run(enum calib_method method, const double (*raw)[3], size_t n,
		  const struct calib_fit_options *opt, struct calib_fit_result *res, struct error_info *err)
{
	if (method == CALIB_METHOD_AUTO)
		return calib_fit_auto(raw, n, opt, res, err);
	return fit_one(method, raw, n, opt, res, err);
}
