/* test_calib_ladder: method auto on synthetic distributions with a known answer.
 *   full tumble            -> ellipsoid, b recovered;
 *   yaw only (level robot) -> planar with a reason, horizontal offsets recovered, z left alone;
 *   six-position accel     -> offset + per-axis scale at 9.80665 m/s^2;
 *   every rung tried       -> the reason (and the pipeline's report) names each rung in
 *                             ladder order and ends in its verdict, uncut; a reason that
 *                             cannot fit says so (CALIB_REASON_CUT). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/base/vec3.h"

static uint64_t rng_state = 0xC0FFEE1234567ull;

static double uniform01(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return ((double)(rng_state >> 11) + 0.5) / 9007199254740992.0;
}

static double gaussian(void)
{
	return sqrt(-2.0 * log(uniform01())) * cos(2.0 * M_PI * uniform01());
}

enum { N = 3000 };
static double raw[N][3];

/* A full tumble of a 50 uT field through soft iron with these axis scales, plus offset h. */
static void tumble_fill(const double scale[3], const double h[3], size_t n)
{
	for (size_t i = 0; i < n; i++) {
		double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);
		double f[3] = {50.0 * rho * cos(phi), 50.0 * rho * sin(phi), 50.0 * z};

		for (int a = 0; a < 3; a++)
			raw[i][a] = scale[a] * f[a] + h[a] + 0.3 * gaussian();
	}
}

/* text holds the needles in this order, and ends in the last (nothing after it, no cut). */
static void check_lists_in_order(const char *text, const char *const *needles, size_t count)
{
	const char *at = text;
	size_t len = strlen(text), last = strlen(needles[count - 1]);

	for (size_t i = 0; i < count; i++) {
		const char *hit = strstr(at, needles[i]);

		CHECK_MSG(hit != NULL, "'%s' missing (or out of order) in: %s", needles[i], text);
		if (hit)
			at = hit + strlen(needles[i]);
	}
	CHECK_MSG(len >= last && strcmp(text + len - last, needles[count - 1]) == 0, "does not end in '%s': %s",
		  needles[count - 1], text);
}

/* The ladder's length: the longest chain of calib_fit_rung_next from any start, over
 * distributions from a ring to a full sphere (the bound CALIB_FIT_REASON_SIZE counts). */
static int ladder_longest_chain(void)
{
	static const double eig0[] = {0.0, 0.004, 0.01, 0.02, 0.05, 0.3};
	int longest = 0;

	for (int richest = CALIB_METHOD_AUTO; richest <= CALIB_METHOD_MINMAX; richest++)
		for (size_t e = 0; e < sizeof(eig0) / sizeof(eig0[0]); e++)
			for (int start = CALIB_METHOD_ELLIPSOID; start <= CALIB_METHOD_MINMAX; start++) {
				struct calib_identifiability id;
				int rungs = 0;

				memset(&id, 0, sizeof(id));
				id.richest = (enum calib_method)richest;
				id.direction_eig[0] = eig0[e];
				for (enum calib_method m = (enum calib_method)start; m != CALIB_METHOD_AUTO && rungs <= 16;
				     m = calib_fit_rung_next(&id, m))
					rungs++;
				if (rungs > longest)
					longest = rungs;
			}
	return longest;
}

/* calib_fit_reason_append on a small text: what fits is appended whole, what does not is
 * cut and ends in CALIB_REASON_CUT, and a full text stays marked. */
static void check_reason_append_cut(void)
{
	char why[16] = "id";
	size_t cut = strlen(CALIB_REASON_CUT);

	calib_fit_reason_append(why, sizeof(why), "; %s", "sphere");
	CHECK(strcmp(why, "id; sphere") == 0);
	calib_fit_reason_append(why, sizeof(why), "; %s", "planar");   /* needs 18 bytes of 16 */
	CHECK_INT_EQ((long)strlen(why), (long)sizeof(why) - 1);
	CHECK_MSG(strcmp(why + sizeof(why) - 1 - cut, CALIB_REASON_CUT) == 0, "cut without a mark: %s", why);
	CHECK(strncmp(why, "id; sphere; p", 15 - cut) == 0);
	calib_fit_reason_append(why, sizeof(why), "; more");             /* full: stays marked */
	CHECK(strcmp(why + sizeof(why) - 1 - cut, CALIB_REASON_CUT) == 0);
	/* exactly full (15 characters) is whole, not cut; anything after it is */
	snprintf(why, sizeof(why), "%s", "");
	calib_fit_reason_append(why, sizeof(why), "%s", "123456789012345");
	CHECK(strcmp(why, "123456789012345") == 0);
	calib_fit_reason_append(why, sizeof(why), "%s", "6");
	CHECK(strcmp(why, "123456789012" CALIB_REASON_CUT) == 0);
}

/* The pipeline's ladder on raw (as mag-only samples): its report and the calibration file's
 * method_reason list the needles in order and end in the last. */
static void check_pipeline_lists(const struct calib_pipeline_options *popt, enum calib_method kept,
				 const char *const *needles, size_t count)
{
	static struct calib_pipeline_result out;
	static struct sample samples[N];
	struct error_info err;

	for (int i = 0; i < N; i++) {
		memset(&samples[i], 0, sizeof(samples[i]));
		samples[i].t_s = i * 0.01;
		samples[i].has_mag = true;
		memcpy(samples[i].mag_ut, raw[i], sizeof(raw[i]));
	}
	CHECK_MSG(calib_pipeline_run(samples, N, popt, &out, &err) == 0, "%s", err.text);
	printf("ladder: %s\n", out.meta.method_reason);
	CHECK(!out.quality.accepted);
	CHECK_INT_EQ(out.fit.method, kept);
	check_lists_in_order(out.meta.method_reason, needles, count);
	CHECK(strcmp(out.meta.method_reason, out.fit.reason) == 0);
	json_t *report = calib_pipeline_report_json(&out, NULL);
	const char *reason = json_string_value(json_object_get(report, "reason"));

	CHECK(reason != NULL);
	if (reason)
		check_lists_in_order(reason, needles, count);
	json_decref(report);
}

/* Every rung of the ladder tried, each rejected, and the report lists each: a full tumble
 * (richest ellipsoid) with quality limits no fit can meet walks ellipsoid, diagonal, sphere;
 * a 50 deg cap of directions (richest sphere, 21 % coverage of the 40 % a sphere needs, and
 * a planar fit 30 % off a cap) walks sphere, planar. The chain itself is at most
 * CALIB_LADDER_RUNGS long, as the reason's size assumes. */
static void check_every_rung_listed(void)
{
	const double h[3] = {10.0, -20.0, 5.0}, s_diag[3] = {1.1, 0.92, 1.0};
	/* each rung's whole verdict (three failed checks, longer than the 200 characters a rung
	 * was once cut to), then the closing verdict: 1.3 k characters in all */
	static const char *const tumble_rungs[] = {
		"directions span the sphere",
		"; ellipsoid rejected: offset", "exceeds the sensor range 15.0", "; residual", "is below 101 %",
		"; diagonal rejected: offset", "exceeds the sensor range 15.0", "; residual", "is below 101 %",
		"; sphere rejected: offset", "exceeds the sensor range 15.0", "; residual", "is below 101 %",
		"; no rung accepted, kept ellipsoid"};
	static const char *const cap_rungs[] = {"small cap of directions", "; sphere rejected: orientation coverage",
						"; planar rejected: residual", "; no rung accepted, kept sphere"};
	struct calib_pipeline_options popt;
	const double cap_cos = cos(50.0 * RAD_PER_DEG);

	CHECK_INT_EQ(ladder_longest_chain(), CALIB_LADDER_RUNGS);

	tumble_fill(s_diag, h, N);
	calib_pipeline_options_defaults(&popt);
	popt.align = false;
	popt.max_residual_pct = 1e-6;   /* 0.3 uT of noise on 50 uT is 0.6 %: no rung can pass */
	popt.min_coverage = 1.01;       /* nor cover more than the whole sphere */
	popt.range_ut = 15.0;           /* nor have its 20 uT offset within a 15 uT full scale */
	check_pipeline_lists(&popt, CALIB_METHOD_ELLIPSOID, tumble_rungs, sizeof(tumble_rungs) / sizeof(tumble_rungs[0]));

	for (int i = 0; i < N; i++) {
		double z = cap_cos + (1.0 - cap_cos) * uniform01(), phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);
		double f[3] = {50.0 * rho * cos(phi), 50.0 * rho * sin(phi), 50.0 * z};

		for (int a = 0; a < 3; a++)
			raw[i][a] = s_diag[a] * f[a] + h[a] + 0.3 * gaussian();
	}
	calib_pipeline_options_defaults(&popt);
	popt.align = false;
	check_pipeline_lists(&popt, CALIB_METHOD_SPHERE, cap_rungs, sizeof(cap_rungs) / sizeof(cap_rungs[0]));
}

int main(void)
{
	const double h[3] = {25.0, -60.0, 40.0};
	const double s_diag[3] = {1.1, 0.92, 1.0};
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct calib_identifiability id;
	struct error_info err;

	/* Full tumble, axis-aligned soft iron. */
	tumble_fill(s_diag, h, N);
	calib_fit_options_defaults(&opt);
	opt.expected_field = 50.0;
	CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &opt, &res, &err), 0);
	CHECK_INT_EQ(res.method, CALIB_METHOD_ELLIPSOID);
	CHECK(strstr(res.reason, "used ellipsoid") != NULL);
	for (int a = 0; a < 3; a++) {
		CHECK_NEAR(res.model.offset[a], h[a], 0.2);
		CHECK_NEAR(res.model.matrix[a][a], 1.0 / s_diag[a], 0.005);
	}
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	CHECK(id.direction_eig[0] > 0.25 && id.coverage > 0.9);

	/* A level robot turning in place: the field's horizontal 20 uT circles, z = -45 constant
	 * (plus noise and a few degrees of rocking). */
	for (int i = 0; i < N; i++) {
		double yaw = 2.0 * M_PI * i / N * 3.0, tilt = 2.0 * RAD_PER_DEG * sin(i * 0.05);
		double f[3] = {20.0 * cos(yaw), -20.0 * sin(yaw), -45.0};

		f[0] += -45.0 * tilt; /* small pitch moves part of the vertical into x */
		for (int a = 0; a < 3; a++)
			raw[i][a] = s_diag[a] * f[a] + h[a] + 0.3 * gaussian();
	}
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	CHECK_INT_EQ(id.richest, CALIB_METHOD_PLANAR);
	CHECK(id.spread_ratio < 0.2);
	CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &opt, &res, &err), 0);
	printf("yaw only: %s; b = (%.2f, %.2f, %.2f)\n", res.reason, res.model.offset[0], res.model.offset[1],
	       res.model.offset[2]);
	CHECK_INT_EQ(res.method, CALIB_METHOD_PLANAR);
	CHECK(strstr(res.reason, "plane") != NULL);
	CHECK(res.has_plane && fabs(res.plane_normal[2]) > 0.999);
	/* Horizontal offsets recovered (the rocking biases x a little), z left alone. */
	CHECK_NEAR(res.model.offset[0], h[0], 1.5);
	CHECK_NEAR(res.model.offset[1], h[1], 0.5);
	CHECK_NEAR(res.model.offset[2], 0.0, 1e-9);
	CHECK_NEAR(res.model.matrix[2][2], 1.0, 1e-9);
	/* In-plane scale ratio restored: corrected x and y semi-axes equal within 1 %. */
	CHECK_NEAR(res.model.matrix[0][0] * s_diag[0] / (res.model.matrix[1][1] * s_diag[1]), 1.0, 0.01);
	/* Forcing the full ellipsoid on the same ring is what the ladder avoids: it either fails
	 * or returns an implausible matrix. */
	{
		struct calib_fit_result forced;
		int rc = calib_fit_ellipsoid((const double (*)[3])raw, N, &opt, &forced, &err);

		if (rc == 0)
			printf("forced ellipsoid on a ring: z offset %.1f (truth %.1f)\n", forced.model.offset[2], h[2]);
		CHECK(rc != 0 || fabs(forced.model.offset[2] - h[2]) > 1.0 || forced.condition_number > 1e6);
	}

	/* Six-position accelerometer data: each axis up and down, 200 samples each. */
	{
		const double bias[3] = {0.15, -0.2, 0.3}, scale[3] = {1.02, 0.98, 1.01};
		struct calib_fit_result acc;

		for (int i = 0; i < 1200; i++) {
			int pose = i / 200, axis = pose / 2;
			double g[3] = {0, 0, 0};

			g[axis] = (pose % 2 ? -1.0 : 1.0) * STANDARD_GRAVITY_MPS2;
			for (int a = 0; a < 3; a++)
				raw[i][a] = scale[a] * g[a] + bias[a] + 0.01 * gaussian();
		}
		calib_fit_options_defaults(&opt);
		CHECK_INT_EQ(calib_accel_fit((const double (*)[3])raw, 1200, &opt, &acc, &err), 0);
		CHECK_INT_EQ(acc.method, CALIB_METHOD_DIAGONAL);
		CHECK(strstr(acc.reason, "six-position") != NULL);
		CHECK_NEAR(acc.field_reference, STANDARD_GRAVITY_MPS2, 1e-12);
		for (int a = 0; a < 3; a++) {
			CHECK_NEAR(acc.model.offset[a], bias[a], 0.005);
			CHECK_NEAR(acc.model.matrix[a][a], 1.0 / scale[a], 0.002);
		}
	}
	/* Too few samples: an error that says so, not a crash. */
	CHECK(calib_fit_auto((const double (*)[3])raw, 5, &opt, &res, &err) < 0);
	CHECK(strstr(err.text, "samples") != NULL);

	check_reason_append_cut();
	check_every_rung_listed();
	return check_exit();
}
