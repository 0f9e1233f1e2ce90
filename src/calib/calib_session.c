/* calib_session: sample collection with angular spacing and coverage (see calib_session.h). */
#include "headingd/calib/calib_session.h"

#include <errno.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/engine/calib_model.h"

void calib_session_config_defaults(struct calib_session_config *cfg)
{
	/* 0.7 deg: about the sensor noise (0.3 uT on a 50 uT sphere is 0.34 deg), so a pose held
	 * still fills its noise cloud with a few dozen samples and then adds nothing, while a
	 * tumble keeps nearly every new direction. tools/bench_recalibration measured the live
	 * error after a 60 deg/s tumble: p95 0.31 deg from the ~1250 samples of 2.5 deg spacing,
	 * 0.21 deg from the ~5400 of 0.7 deg, in the same 84 s. */
	cfg->min_spacing_deg = 0.7;
	cfg->coverage_goal = 0.9;
	cfg->max_samples = 8000;
	cfg->cells = SPHERE_COVERAGE_DEFAULT_CELLS;
	cfg->planar = false;
	cfg->field_radius_ut = 50.0;
}

int calib_session_init(struct calib_session *session, const struct calib_session_config *cfg)
{
	int rc;

	memset(session, 0, sizeof(*session));
	session->config = *cfg;
	if (cfg->max_samples == 0 || cfg->coverage_goal <= 0.0 || cfg->coverage_goal > 1.0 ||
	    cfg->field_radius_ut <= 0.0 || cfg->min_spacing_deg < 0.0)
		return -EINVAL;
	rc = sphere_coverage_init(&session->coverage, cfg->cells);
	if (rc < 0)
		return rc;
	session->samples = calloc(cfg->max_samples, sizeof(*session->samples));
	if (!session->samples) {
		calib_session_free(session);
		return -ENOMEM;
	}
	return 0;
}

void calib_session_free(struct calib_session *session)
{
	free(session->samples);
	session->samples = NULL;
	session->count = 0;
}

/* Linear least-squares sphere: |m|^2 = 2 c.m + k, solved from its 4x4 normal equations.
 * Falls back to the box midpoint while the samples cannot determine a centre. */
static void estimate_centre(struct calib_session *session)
{
	double ata[16] = { 0 }, atb[4] = { 0 };
	lapack_int ipiv[4];

	for (int i = 0; i < 3; i++)
		session->centre_ut[i] = 0.5 * (session->box_min[i] + session->box_max[i]);
	if (session->count < 10)
		return;
	for (size_t n = 0; n < session->count; n++) {
		const double *m = session->samples[n].mag_ut;
		double row[4] = { 2.0 * m[0], 2.0 * m[1], 2.0 * m[2], 1.0 };
		double rhs = vec3_dot(m, m);

		for (int r = 0; r < 4; r++) {
			atb[r] += row[r] * rhs;
			for (int c = 0; c < 4; c++)
				ata[r * 4 + c] += row[r] * row[c];
		}
	}
	if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, 4, 1, ata, 4, ipiv, atb, 1) != 0)
		return;
	for (int i = 0; i < 3; i++)
		if (!isfinite(atb[i]))
			return;
	memcpy(session->centre_ut, atb, sizeof(session->centre_ut));
}

bool calib_session_offer(struct calib_session *session, const struct sample *s)
{
	double radius_ut = session->config.field_radius_ut;
	double chord, chord2;

	/* Planar: samples lie on a ring of the horizontal field, whose radius is well below |m|
	 * at high dip; space them along that ring once the last refresh found it. Before that,
	 * on the configured field as a tumble does: a ring guessed from the box of a robot
	 * standing still is its noise cloud, and spacing on it kept nearly every sample (10 s
	 * still at 400 Hz filled half the buffer). */
	if (session->config.planar && session->ring_found)
		radius_ut = fmax(1.0, session->ring_radius_ut);
	chord = 2.0 * radius_ut * sin(0.5 * session->config.min_spacing_deg * RAD_PER_DEG);
	chord2 = chord * chord;

	session->seen++;
	if (!s->has_mag || (s->saturated & SAMPLE_SAT_MAG_ANY))
		return false;
	/* The noise, from successive readings (a repeated reading, faster polls than the ODR,
	 * says nothing about it). */
	if (session->has_last && (s->mag_ut[0] != session->last_mag_ut[0] || s->mag_ut[1] != session->last_mag_ut[1])) {
		double dx = s->mag_ut[0] - session->last_mag_ut[0], dy = s->mag_ut[1] - session->last_mag_ut[1];

		session->noise_sum_sq_ut2 += dx * dx + dy * dy;
		session->noise_pairs++;
	}
	memcpy(session->last_mag_ut, s->mag_ut, sizeof(session->last_mag_ut));
	session->has_last = true;
	if (session->count >= session->config.max_samples)
		return false;
	for (size_t i = 0; i < session->count; i++) {
		double d[3];

		vec3_sub(s->mag_ut, session->samples[i].mag_ut, d);
		if (vec3_dot(d, d) < chord2)
			return false;
	}
	for (int i = 0; i < 3; i++) {
		if (session->count == 0 || s->mag_ut[i] < session->box_min[i])
			session->box_min[i] = s->mag_ut[i];
		if (session->count == 0 || s->mag_ut[i] > session->box_max[i])
			session->box_max[i] = s->mag_ut[i];
	}
	session->samples[session->count++] = *s;
	return true;
}

/* Planar: a least-squares circle through the x/y of the kept samples (x^2 + y^2 = 2 a x +
 * 2 b y + k, exact on any arc of a circle), counted as a turn only once its radius is many
 * times the sensor's noise. A robot standing still fills a noise cloud whose azimuths about
 * its own middle cover every sector although nothing turned (about the box centre, the DLHC
 * at 400 Hz reached the goal in 0.5 s and a 17 %-of-a-turn recording was fitted): a cloud's
 * circle is about 1.3 sigma wide, a turn's is the horizontal field, 17 sigma at 25 uT / -65
 * deg with twice the datasheet's noise. The noise comes from successive readings (offer). */
#define PLANAR_RING_MIN_SIGMA 8.0
static bool ring_found(struct calib_session *session)
{
	double ata[9] = { 0 }, atb[3] = { 0 }, r_sum = 0.0;
	lapack_int ipiv[3];

	session->ring_radius_ut = 0.0;
	if (session->count < 10 || session->noise_pairs < 10)
		return false;
	/* successive differences: E|d_xy|^2 = 4 sigma^2 while the field itself barely moves */
	session->noise_ut = sqrt(session->noise_sum_sq_ut2 / (4.0 * (double)session->noise_pairs));
	for (size_t n = 0; n < session->count; n++) {
		const double *m = session->samples[n].mag_ut;
		double row[3] = { 2.0 * m[0], 2.0 * m[1], 1.0 }, rhs = m[0] * m[0] + m[1] * m[1];

		for (int r = 0; r < 3; r++) {
			atb[r] += row[r] * rhs;
			for (int c = 0; c < 3; c++)
				ata[r * 3 + c] += row[r] * row[c];
		}
	}
	if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, 3, 1, ata, 3, ipiv, atb, 1) != 0 || !isfinite(atb[0]) || !isfinite(atb[1]))
		return false;
	session->ring_centre_ut[0] = atb[0];
	session->ring_centre_ut[1] = atb[1];
	for (size_t n = 0; n < session->count; n++)
		r_sum += hypot(session->samples[n].mag_ut[0] - atb[0], session->samples[n].mag_ut[1] - atb[1]);
	session->ring_radius_ut = r_sum / (double)session->count;
	return session->ring_radius_ut >= PLANAR_RING_MIN_SIGMA * session->noise_ut;
}

/* Directions about a sphere's centre undercount a long ellipsoid: through 3.3:1 soft iron
 * they bunch along its long axis, and a whole 60-s tumble read 0.81-0.85 (goal 0.9) while
 * the robot had turned through every orientation. The ellipsoid's correction maps the raw
 * points back onto a sphere, so their directions are the field's in the body frame (W S =
 * k I for a right W, a symmetric one: no rotation), and those are what the progress means.
 * The correction is the ladder's own ellipsoid rung with its plausibility check (axis ratio,
 * condition), so a cap whose shape the samples do not determine is left to the sphere's
 * directions; a right correction leaves a cap a cap. Few iterations and a strided subset
 * keep a fit cheap: the refresh runs in the daemon's loop every 0.5 s (1.1-1.7 ms with a fit
 * here, 0.3 ms without). */
#define SHAPE_MIN_SAMPLES 200
#define SHAPE_MAX_SAMPLES 1000
#define SHAPE_ITERATIONS 5
/* ... and it runs again only once the kept samples grew by a tenth (at least 50 of them): a
 * client asking "progress" again and again runs none, a 60-s tumble about 40 in its 120
 * refreshes; a new sample is counted at once, through the correction fitted before it, which
 * a tenth more of the same tumble hardly moves. */
#define SHAPE_REFIT_SHARE 0.1
#define SHAPE_REFIT_MIN 50u

/* a fit of the kept samples (a strided SHAPE_MAX_SAMPLES of them) into session->shape */
static void shape_fit(struct calib_session *session)
{
	struct calib_fit_options opt;
	struct calib_fit_result *fit;
	struct error_info err;
	double (*raw)[3];
	size_t stride, rows;

	session->shape_ok = false;
	session->shape_count = session->count;
	session->shape_fits++;
	stride = (session->count + SHAPE_MAX_SAMPLES - 1) / SHAPE_MAX_SAMPLES;
	rows = session->count / stride;
	fit = malloc(sizeof(*fit));
	raw = malloc(rows * sizeof(*raw));
	if (fit && raw) {
		for (size_t n = 0; n < rows; n++)
			memcpy(raw[n], session->samples[n * stride].mag_ut, sizeof(raw[n]));
		calib_fit_options_defaults(&opt);
		opt.robust = CALIB_ROBUST_NONE;
		opt.max_iterations = SHAPE_ITERATIONS;
		if (calib_fit_rung(CALIB_METHOD_ELLIPSOID, (const double (*)[3])raw, rows, &opt, fit, &err) == 0) {
			session->shape = fit->model;
			session->shape_ok = true;
		}
	}
	free(fit);
	free(raw);
}

/* whether the directions are counted through the ellipsoid's correction (session->shape),
 * refitted first when the samples grew enough since */
static bool shape_correction(struct calib_session *session)
{
	size_t grown;

	if (session->count < SHAPE_MIN_SAMPLES)
		return false;
	grown = (size_t)((double)session->shape_count * SHAPE_REFIT_SHARE);
	if (grown < SHAPE_REFIT_MIN)
		grown = SHAPE_REFIT_MIN;
	if (session->shape_count == 0 || session->count >= session->shape_count + grown)
		shape_fit(session);
	return session->shape_ok;
}

static void count_directions(struct calib_session *session, const struct calib_model *shape)
{
	sphere_coverage_reset(&session->coverage);
	for (size_t n = 0; n < session->count; n++) {
		double dir[3];

		if (shape)
			calib_model_apply(shape, session->samples[n].mag_ut, dir);
		else
			vec3_sub(session->samples[n].mag_ut, session->centre_ut, dir);
		sphere_coverage_add(&session->coverage, dir);
	}
}

void calib_session_refresh(struct calib_session *session)
{
	bool ring = false;

	/* what it counts changes only with a kept sample (or, planar, the noise the ring is
	 * judged against, from every reading offered): a progress asked again meanwhile costs
	 * nothing (the recount is ~0.3 ms of 7000 samples here) */
	if (session->refreshed && session->refreshed_count == session->count &&
	    (!session->config.planar || session->refreshed_pairs == session->noise_pairs))
		return;
	session->refreshed = true;
	session->refreshed_count = session->count;
	session->refreshed_pairs = session->noise_pairs;
	estimate_centre(session);
	if (session->config.planar)
		ring = ring_found(session);
	session->ring_found = ring;
	session->shape_corrected = !session->config.planar && shape_correction(session);
	count_directions(session, session->shape_corrected ? &session->shape : NULL);
	memset(session->azimuth_hits, 0, sizeof(session->azimuth_hits));
	for (size_t n = 0; ring && n < session->count; n++) {
		const double *m = session->samples[n].mag_ut;
		double az = atan2(m[1] - session->ring_centre_ut[1], m[0] - session->ring_centre_ut[0]) * DEG_PER_RAD;

		session->azimuth_hits[(unsigned)(angle_wrap_360_deg(az) / 10.0) % 36u]++;
	}
}

static double planar_coverage(const struct calib_session *session)
{
	unsigned filled = 0;

	for (int i = 0; i < 36; i++)
		filled += session->azimuth_hits[i] > 0;
	return filled / 36.0;
}

double calib_session_coverage(const struct calib_session *session)
{
	if (session->config.planar)
		return planar_coverage(session);
	return sphere_coverage_fraction(&session->coverage, 3);
}

bool calib_session_goal_reached(const struct calib_session *session)
{
	return calib_session_coverage(session) >= session->config.coverage_goal;
}

void calib_session_guidance(const struct calib_session *session, char *buf, size_t len)
{
	static const char *axis_names[3] = { "x", "y", "z" };
	double dir[1][3], gap;
	int axis = 0;

	if (calib_session_goal_reached(session)) {
		snprintf(buf, len, "%s", "");
		return;
	}
	if (session->config.planar) {
		snprintf(buf, len, "keep turning the robot slowly on the spot through a full circle");
		return;
	}
	if (sphere_coverage_missing(&session->coverage, dir, &gap, 1) == 0) {
		snprintf(buf, len, "keep tumbling the sensor slowly through every orientation");
		return;
	}
	for (int i = 1; i < 3; i++)
		if (fabs(dir[0][i]) > fabs(dir[0][axis]))
			axis = i;
	snprintf(buf, len,
		 "turn the sensor so its %s%s axis points along the magnetic field (north and, in the "
		 "northern hemisphere, steeply down); about %.0f degrees of directions around it are unvisited",
		 dir[0][axis] < 0 ? "-" : "+", axis_names[axis], gap);
}
