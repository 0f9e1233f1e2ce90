/* test_calib_planar: planar calibration at every latitude, against the simulated truth.
 *
 * A level ground robot turns on the spot through two full circles at three sites
 * (42 uT / -13 deg, 51 uT / 66 deg, 25 uT / -65 deg) with a hard iron that has a -17 uT z
 * component and some in-plane soft iron, 0.4 uT noise per axis (LSM303AGR datasheet). Then it
 * drives level, turning at 10 deg/s, and the daemon's engine (default gates) runs on the
 * calibration. Ground truth: the iron put in, the site's field and inclination, the heading.
 *   With a [location]: the offset along the plane normal comes from the WMM's vertical field:
 *     z offset within 0.3 uT of -17 + (z gain - 1) x the vertical field (a 4 % z gain the
 *     ring cannot see is in the iron too), the calibrated dip within 0.5 deg of the inclination and
 *     |B| within 1 % of the field; driving: >= 99 % of the samples after the first 2 s valid,
 *     the field and dip gates on <= 0.5 % of them, the 1-s mean heading error p95 <= 1 deg.
 *     The report says "wmm". On a 10 deg ramp the 1-s mean error p95 stays <= 2 deg.
 *   Without one: the gate references come from the recording ("recording" in the report):
 *     the field and dip gates fire no more than the noise predicts for the field they see
 *     (which keeps the z iron: there is no way to know it), and >= 99 % valid where the
 *     noise cannot reach the tolerance. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/engine/heading_engine.h"

#define RATE_HZ 50.0
#define NOISE_UT 0.4

static const double hard_iron_ut[3] = { 8.0, -5.0, -17.0 };
static const double soft_iron_diag[3] = { 1.06, 0.95, 1.04 }; /* z: a gain the ring cannot see */

static uint64_t rng = 0x2545F4914F6CDD1Dull;

static double gaussian(void)
{
	double u[2];

	for (int k = 0; k < 2; k++) {
		rng ^= rng << 13;
		rng ^= rng >> 7;
		rng ^= rng << 17;
		u[k] = ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
	}
	return sqrt(-2.0 * log(u[0])) * cos(2.0 * M_PI * u[1]);
}

/* A body (FLU) at this magnetic heading and pitch (nose up), through the host's iron, with
 * noise. */
static void body_sample(double t_s, double heading_deg, double pitch_deg, double field_ut, double incl_deg,
			struct sample *s)
{
	double i_rad = incl_deg * RAD_PER_DEG, r[3][3], frd[3], up_frd[3];
	double field_ned[3] = { field_ut * cos(i_rad), 0.0, field_ut * sin(i_rad) };
	double up_ned[3] = { 0.0, 0.0, -STANDARD_GRAVITY_MPS2 };

	/* R: body FRD -> NED; a reading is R^T times the world vector, then FRD -> FLU. */
	mat3_from_euler_zyx(0.0, pitch_deg * RAD_PER_DEG, heading_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, field_ned, frd);
	mat3_mul_vec_transposed(r, up_ned, up_frd);
	memset(s, 0, sizeof(*s));
	s->t_s = t_s;
	s->has_mag = s->has_accel = true;
	for (int a = 0; a < 3; a++) {
		double sign = a == 0 ? 1.0 : -1.0;

		s->mag_ut[a] = soft_iron_diag[a] * sign * frd[a] + hard_iron_ut[a] + NOISE_UT * gaussian();
		s->accel_mps2[a] = sign * up_frd[a] + 0.01 * gaussian();
	}
}

static void level_sample(double t_s, double heading_deg, double field_ut, double incl_deg, struct sample *s)
{
	body_sample(t_s, heading_deg, 0.0, field_ut, incl_deg, s);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

enum { TURN_N = (int)(2 * 36 * RATE_HZ / 5), DRIVE_N = (int)(60 * RATE_HZ) };
static struct sample turn[TURN_N];
static double errors[DRIVE_N];

/* Level driving on the calibration. The site field and dip gates (15 %, 5 deg, referenced to
 * the WMM or the calibration) are what a z hard iron left in fools: they run at their
 * defaults. The rate gate and the local field/dip gates are off here: their allowances do
 * not yet follow the sensor's noise, which at 25 uT and 0.4 uT noise alone trips them (items
 * 1 and 2 of the same issue, not this test's subject). Errors are of 1-s means (50 samples): the calibration's
 * systematic error, not the per-sample noise (printed beside it). */
static void drive(const struct calibration *cal, const struct heading_reference *ref, double field_ut,
		  double incl_deg, double pitch_deg, double max_mean_err_deg, const char *label)
{
	struct heading_engine_config cfg;
	struct heading_engine *engine = malloc(sizeof(*engine));
	size_t counted = 0, valid = 0, field_dip = 0, n_err = 0, n_raw = 0, in_sec = 0;
	double sec_sum = 0.0;
	static double raw_err[DRIVE_N];

	if (!engine)
		return;
	heading_engine_config_defaults(&cfg);
	cfg.gates.rate_enabled = false;
	cfg.gates.local_enabled = false;
	heading_engine_init(engine, &cfg, cal, ref);
	for (int i = 0; i < DRIVE_N; i++) {
		double t = i / RATE_HZ, truth = fmod(40.0 + 10.0 * t, 360.0);
		struct sample s;
		struct heading_output out;

		body_sample(t, truth, pitch_deg, field_ut, incl_deg, &s);
		heading_engine_step(engine, &s, false, &out);
		if (t < 2.0)
			continue;
		counted++;
		field_dip += (out.reject & (HEADING_REJECT_FIELD | HEADING_REJECT_DIP)) != 0;
		if (out.valid) {
			double e = angle_diff_deg(out.heading_mag_deg, truth);

			valid++;
			raw_err[n_raw++] = fabs(e);
			sec_sum += e;
			if (++in_sec == (size_t)RATE_HZ) {
				errors[n_err++] = fabs(sec_sum / RATE_HZ);
				sec_sum = 0.0;
				in_sec = 0;
			}
		}
	}
	qsort(errors, n_err, sizeof(errors[0]), cmp_double);
	qsort(raw_err, n_raw, sizeof(raw_err[0]), cmp_double);
	double p95 = n_err ? errors[(size_t)(0.95 * (double)(n_err - 1))] : NAN;
	double raw_p95 = n_raw ? raw_err[(size_t)(0.95 * (double)(n_raw - 1))] : NAN;
	double share = counted ? 100.0 * (double)valid / (double)counted : 0.0;
	double fd_share = counted ? 100.0 * (double)field_dip / (double)counted : 100.0;

	printf("  %s, pitch %.0f deg: driving %.2f %% valid, field/dip gates %.2f %%, 1-s mean error p95 %.3f deg "
	       "(per sample %.3f deg)\n", label, pitch_deg, share, fd_share, p95, raw_p95);
	/* The dip the gates see has noise NOISE_UT / |B seen| rad: they may fire as often as that
	 * predicts for the 5 deg tolerance (twice it, plus 0.5 %), never more. Where the noise
	 * cannot reach the tolerance, >= 99 % valid. Without a location a z hard iron stays in
	 * the field the gates see (at 25 uT / -65 deg, 12 uT of the 25), so the noise is larger. */
	double seen_ut = cal->field_reference_ut, sigma_deg = NOISE_UT / seen_ut * DEG_PER_RAD;
	double predicted_pct = 100.0 * erfc(cfg.gates.dip_tolerance_deg / (sigma_deg * sqrt(2.0)));

	printf("    |B| seen %.2f uT, dip noise %.2f deg: noise predicts %.3f %% of dip firings\n", seen_ut, sigma_deg,
	       predicted_pct);
	CHECK_MSG(fd_share <= 2.0 * predicted_pct + 0.5, "%s: field/dip gates on %.2f %% of the samples", label,
		  fd_share);
	if (predicted_pct < 0.01)
		CHECK_MSG(share >= 99.0, "%s: %.2f %% valid", label, share);
	CHECK_MSG(p95 <= max_mean_err_deg, "%s, pitch %.0f: 1-s mean error p95 %.3f deg > %.1f", label, pitch_deg,
		  p95, max_mean_err_deg);
	free(engine);
}

static void site(double field_ut, double incl_deg)
{
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *res = calloc(1, sizeof(*res));
	struct error_info err;
	struct heading_reference ref = { .has_location = true, .inclination_deg = incl_deg,
					 .total_field_ut = field_ut };

	if (!res)
		return;
	for (int i = 0; i < TURN_N; i++)
		level_sample(i / RATE_HZ, fmod(5.0 * i / RATE_HZ * 10.0, 360.0),
			     field_ut, incl_deg, &turn[i]);
	printf("site %.0f uT / %+.0f deg:\n", field_ut, incl_deg);

	/* With the site's field and inclination ([location]). */
	calib_pipeline_options_defaults(&opt);
	opt.expected_field_ut = field_ut;
	opt.inclination_deg = incl_deg;
	CHECK_MSG(calib_pipeline_run(turn, TURN_N, &opt, res, &err) == 0, "%s", err.text);
	CHECK_INT_EQ(res->fit.method, CALIB_METHOD_PLANAR);
	CHECK_MSG(res->quality.accepted, "%s", res->quality.reasons);
	CHECK(res->planar_reference && !strcmp(res->planar_reference, "wmm"));
	CHECK(strstr(res->meta.method_reason, "from the WMM vertical field") != NULL);
	CHECK(strstr(res->meta.method_reason, "the vertical picks up") != NULL);
	printf("  wmm: offset (%.3f, %.3f, %.3f) uT (truth (%.1f, %.1f, %.1f))\n", res->calibration.mag.offset[0],
	       res->calibration.mag.offset[1], res->calibration.mag.offset[2], hard_iron_ut[0], hard_iron_ut[1],
	       hard_iron_ut[2]);
	/* The ring cannot see the z gain: the offset that makes the level vertical right is the
	 * iron plus what the gain adds to the vertical field, h_z + (g_z - 1) v_z. */
	double v_z_ut = -field_ut * sin(incl_deg * RAD_PER_DEG), want_z = hard_iron_ut[2] + (soft_iron_diag[2] - 1.0) * v_z_ut;

	printf("  wmm: z offset %.3f uT, wanted %.3f (iron %.1f, z gain %.2f)\n", res->calibration.mag.offset[2], want_z,
	       hard_iron_ut[2], soft_iron_diag[2]);
	CHECK_NEAR(res->calibration.mag.offset[2], want_z, 0.3);
	/* This iron has no coupling of the horizontal field into z: the fitted one is noise,
	 * within 4 sigma (test_calib_planar_couple pins a real one). */
	printf("  wmm: coupling (%.4f, %.4f) +- (%.4f, %.4f)\n", res->planar_coupling.coupling[0],
	       res->planar_coupling.coupling[1], res->planar_coupling.sigma[0], res->planar_coupling.sigma[1]);
	CHECK(res->planar_coupling.applied);
	CHECK(fabs(res->planar_coupling.coupling[0]) <= 4.0 * res->planar_coupling.sigma[0] + 1e-4);
	CHECK(fabs(res->planar_coupling.coupling[1]) <= 4.0 * res->planar_coupling.sigma[1] + 1e-4);
	{
		double dip_sum = 0.0, field_sum = 0.0;

		for (int i = 0; i < TURN_N; i++) {
			double m[3];

			calibration_apply_mag(&res->calibration, turn[i].mag_ut, m);
			dip_sum += calib_dip_deg(m, turn[i].accel_mps2);
			field_sum += vec3_norm(m);
		}
		CHECK_NEAR(dip_sum / TURN_N, incl_deg, 0.5);
		CHECK_NEAR(field_sum / TURN_N, field_ut, 0.01 * field_ut);
	}
	drive(&res->calibration, &ref, field_ut, incl_deg, 0.0, 1.0, "wmm");
	/* On a 10 deg ramp the unscaled normal axis and the tilt see iron the ring could not:
	 * bounded at 2 deg (README). */
	drive(&res->calibration, &ref, field_ut, incl_deg, 10.0, 2.0, "wmm");

	/* No [location]: the references come from the recording. */
	calib_pipeline_options_defaults(&opt);
	CHECK_MSG(calib_pipeline_run(turn, TURN_N, &opt, res, &err) == 0, "%s", err.text);
	CHECK(res->planar_reference && !strcmp(res->planar_reference, "recording"));
	CHECK(res->calibration.has_dip_reference);
	CHECK(strstr(res->meta.method_reason, "taken from the recording") != NULL);
	drive(&res->calibration, NULL, field_ut, incl_deg, 0.0, 1.0, "recording");
	free(res);
}

int main(void)
{
	site(42.0, -13.0);
	site(51.0, 66.0);
	site(25.0, -65.0);
	return check_exit();
}
