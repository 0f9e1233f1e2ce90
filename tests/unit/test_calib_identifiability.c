/* test_calib_identifiability: which model the ladder starts from, on the simulator's strong
 * soft iron, against its true matrix.
 *
 * The soft iron is symmetric with axis scales 1.65 : 1 : 0.5 (3.3:1) or 1.4 : 1 : 0.7 (2:1),
 * its axes turned away from the sensor's; 20 uT of hard iron; 0.3 uT noise (the simulator's
 * default); 50 Hz. Directions about the sphere's centre bunch along a long ellipsoid's long
 * axis (a 3.3:1 tumble read "nearly in one plane" and got a planar calibration); the
 * ellipsoid's correction undoes that, and must not turn a cap or a ring into a sphere.
 *   - a 60 s tumble at 51 uT/66, 42 uT/-13, 25 uT/-65 through each: the pipeline (and the
 *     mag-only ladder) use the ellipsoid, accepted; W S within WS_TOL of a multiple of the
 *     identity (W S = k I for a right W) and the offset within OFFSET_TOL_UT of the truth;
 *   - a level spin and a drive (5 deg tilts) through the 3.3:1 iron: planar;
 *   - caps (50 and 60 deg half-angle, a sphere-and-diagonal iron as in test_calib_ladder):
 *     sphere and diagonal as before, with no correction taken;
 *   - a cap stays a cap: an 80 deg cap through the 2:1 iron, corrected, has the smallest
 *     direction eigenvalue of the same cap without soft iron, within CAP_EIG_TOL.
 * The real recordings' choices are test_calib_real's (unchanged). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"
#include "soft_iron_turned.h"

#define RATE_HZ 50.0
#define TUMBLE_S 60.0
#define WS_TOL 0.005
#define OFFSET_TOL_UT 0.2
#define CAP_EIG_TOL 0.01
#define CAP_SEED 77

enum { N = 3000 };
static struct sample samples[N];
static double raw[N][3];
static const double hard_ut[3] = { 20.0, -15.0, 8.0 };
static const double sites[3][2] = { { 51.0, 66.0 }, { 42.0, -13.0 }, { 25.0, -65.0 } };

/* samples and raw from the simulator: motion at the site, through soft iron s. */
static void record(enum sim_motion motion, double drive_tilt_deg, const double site[2], const double s[3][3])
{
	struct sim_params p;
	struct sim_world_state w;
	double inc = site[1] * RAD_PER_DEG;

	sim_params_defaults(&p);
	p.motion = motion;
	p.drive_tilt_deg = drive_tilt_deg;
	p.drive_time_scale = 3.0; /* the drive's turns through all headings in the minute */
	p.earth_field_ned_ut[0] = site[0] * cos(inc);
	p.earth_field_ned_ut[1] = 0.0;
	p.earth_field_ned_ut[2] = site[0] * sin(inc);
	memcpy(p.soft_iron, s, sizeof(p.soft_iron));
	memcpy(p.hard_iron_ut, hard_ut, sizeof(hard_ut));
	for (int i = 0; i < N; i++) {
		sim_world_at(&p, i / RATE_HZ, &w);
		memset(&samples[i], 0, sizeof(samples[i]));
		samples[i].t_s = w.t_s;
		samples[i].has_mag = samples[i].has_accel = true;
		memcpy(samples[i].mag_ut, w.mag_ut, sizeof(w.mag_ut));
		memcpy(samples[i].accel_mps2, w.accel_mps2, sizeof(w.accel_mps2));
		memcpy(raw[i], w.mag_ut, sizeof(w.mag_ut));
	}
}

/* Largest entry of W S / k - I, k = det(W S)^(1/3): 0 for a W that undoes S up to scale. */
static double soft_iron_error(const double w[3][3], const double s[3][3])
{
	double ws[3][3], k, worst = 0.0;

	mat3_mul(w, s, ws);
	k = cbrt(mat3_determinant(ws));
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			worst = fmax(worst, fabs(ws[r][c] / k - (r == c ? 1.0 : 0.0)));
	return worst;
}

static void check_tumbles(void)
{
	static const double scales[2][3] = { { 1.65, 1.0, 0.5 }, { 1.4, 1.0, 0.7 } };
	static const char *const names[2] = { "3.3:1", "2:1" };
	static struct calib_pipeline_result out;

	for (int k = 0; k < 2; k++) {
		double s[3][3];

		soft_iron_turned(scales[k], s);
		for (int site = 0; site < 3; site++) {
			struct calib_pipeline_options popt;
			struct calib_identifiability id;
			struct calib_fit_options fopt;
			struct calib_fit_result res;
			struct error_info err;
			double off = 0.0;

			record(SIM_MOTION_TUMBLE, 0.0, sites[site], s);
			calib_fit_identifiability((const double (*)[3])raw, N, &id);
			calib_pipeline_options_defaults(&popt);
			popt.align = false;
			CHECK_MSG(calib_pipeline_run(samples, N, &popt, &out, &err) == 0, "%s", err.text);
			for (int a = 0; a < 3; a++)
				off = fmax(off, fabs(out.fit.model.offset[a] - hard_ut[a]));
			printf("tumble %s at %.0f uT/%.0f: %s%s, W S error %.4f, offset error %.3f uT\n  %s\n", names[k],
			       sites[site][0], sites[site][1], calib_method_name(out.fit.method),
			       out.quality.accepted ? " (accepted)" : " (rejected)", soft_iron_error(out.fit.model.matrix, s),
			       off, out.fit.reason);
			CHECK_INT_EQ(id.richest, CALIB_METHOD_ELLIPSOID);
			CHECK_INT_EQ(out.fit.method, CALIB_METHOD_ELLIPSOID);
			CHECK(out.quality.accepted);
			CHECK_MSG(soft_iron_error(out.fit.model.matrix, s) <= WS_TOL, "W S off the identity by %.4f",
				  soft_iron_error(out.fit.model.matrix, s));
			CHECK_MSG(off <= OFFSET_TOL_UT, "offset %.3f uT off the truth", off);
			/* the 3.3:1 iron is the one the sphere's centre misreads */
			if (k == 0)
				CHECK(id.corrected && strstr(out.fit.reason, "after the ellipsoid's correction") != NULL);

			calib_fit_options_defaults(&fopt);
			CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &fopt, &res, &err), 0);
			CHECK_INT_EQ(res.method, CALIB_METHOD_ELLIPSOID);
			CHECK(soft_iron_error(res.model.matrix, s) <= WS_TOL);
		}
	}
}

/* A level spin and a gently tilting drive through the 3.3:1 iron: a ring, planar. */
static void check_rings(void)
{
	static const double scale[3] = { 1.65, 1.0, 0.5 };
	double s[3][3];

	soft_iron_turned(scale, s);
	for (int site = 0; site < 3; site++)
		for (int drive = 0; drive < 2; drive++) {
			struct calib_identifiability id;
			struct calib_fit_options fopt;
			struct calib_fit_result res;
			struct error_info err;

			record(drive ? SIM_MOTION_DRIVE : SIM_MOTION_SPIN, 5.0, sites[site], s);
			calib_fit_identifiability((const double (*)[3])raw, N, &id);
			calib_fit_options_defaults(&fopt);
			CHECK_INT_EQ(calib_fit_auto((const double (*)[3])raw, N, &fopt, &res, &err), 0);
			printf("%s at %.0f uT/%.0f through 3.3:1: %s (%s)\n", drive ? "drive" : "spin", sites[site][0],
			       sites[site][1], calib_method_name(res.method), id.reason);
			CHECK_INT_EQ(id.richest, CALIB_METHOD_PLANAR);
			CHECK_INT_EQ(res.method, CALIB_METHOD_PLANAR);
		}
}

/* A cap of half-angle cap_deg about +z of a 50 uT field through s, plus the hard iron. */
static void cap_fill(double cap_deg, const double s[3][3])
{
	double cap_cos = cos(cap_deg * RAD_PER_DEG);

	for (int i = 0; i < N; i++) {
		/* the simulator's keyed noise: channels 0, 1 place the direction, 2..4 are the axes' noise */
		double z = cap_cos + (1.0 - cap_cos) * sim_noise_uniform(CAP_SEED, (uint64_t)i, 0);
		double phi = 2.0 * M_PI * sim_noise_uniform(CAP_SEED, (uint64_t)i, 1), rho = sqrt(1.0 - z * z);
		double f[3] = { 50.0 * rho * cos(phi), 50.0 * rho * sin(phi), 50.0 * z }, m[3];

		mat3_mul_vec(s, f, m);
		for (int a = 0; a < 3; a++)
			raw[i][a] = m[a] + hard_ut[a] + 0.3 * sim_noise_gaussian(CAP_SEED, (uint64_t)i, 2u + (uint32_t)a);
	}
}

static void check_caps(void)
{
	static const double diag[3][3] = { { 1.1, 0, 0 }, { 0, 0.92, 0 }, { 0, 0, 1.0 } };
	static const double ident[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
	static const double two_to_one[3] = { 1.4, 1.0, 0.7 };
	struct calib_identifiability id, clean;
	double s[3][3];

	cap_fill(50.0, diag);
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	printf("50 deg cap: %s\n", id.reason);
	CHECK_INT_EQ(id.richest, CALIB_METHOD_SPHERE);
	CHECK(!id.corrected);
	cap_fill(60.0, diag);
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	printf("60 deg cap: %s\n", id.reason);
	CHECK_INT_EQ(id.richest, CALIB_METHOD_DIAGONAL);
	CHECK(!id.corrected);

	cap_fill(80.0, ident);
	calib_fit_identifiability((const double (*)[3])raw, N, &clean);
	soft_iron_turned(two_to_one, s);
	cap_fill(80.0, s);
	calib_fit_identifiability((const double (*)[3])raw, N, &id);
	printf("80 deg cap: clean %.4f, through 2:1 %.4f: %s\n", clean.direction_eig[0], id.direction_eig[0], id.reason);
	CHECK(id.corrected);
	CHECK_NEAR(id.direction_eig[0], clean.direction_eig[0], CAP_EIG_TOL);
	CHECK(id.direction_eig[0] < 0.1); /* a cap, not a sphere's 1/3 */
}

int main(void)
{
	check_tumbles();
	check_rings();
	check_caps();
	return check_exit();
}
