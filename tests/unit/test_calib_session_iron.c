/* test_calib_session_iron: recalibration progress through strong soft iron, against the
 * simulator's true orientation coverage.
 *
 * `headingd calibrate` shows the share of the sphere's equal-area cells that the field's
 * direction has visited. Taken about a sphere's centre, a long ellipsoid's directions bunch
 * along its long axis: a whole tumble through 3.3:1 iron read 0.81-0.85 after 60 s (goal
 * 0.9) while the same tumble without iron is past the goal in a fraction of that. The
 * progress must follow what the robot did, not what its iron does to the raw vectors:
 *   - a tumble at 51 uT/66, 42 uT/-13 and 25 uT/-65 through 3.3:1 and 2:1 iron (axes turned
 *     away from the sensor's), 0.3 and 0.6 uT noise, 100 Hz, refreshed every 0.5 s as the
 *     daemon does: the goal is reached no later than TIME_FACTOR times (plus TIME_SLACK_S)
 *     the time the same tumble takes without soft iron, and by GOAL_BY_S at the latest;
 *   - the progress does not run ahead of the truth: past AHEAD_FROM it exceeds the coverage
 *     of the TRUE field directions in the body frame (the simulator's clean field, no iron)
 *     by at most AHEAD_TOL, and when it reaches the goal the truth is at TRUTH_AT_GOAL_MIN;
 *   - caps (60 and 80 deg half-angle about the field, 0.25 and 0.41 of the sphere) through the
 *     same iron never reach the goal, and end within CAP_AHEAD_TOL of their true coverage.
 *   - the refreshes' cost: the ellipsoid fit (about 1 ms here, 10 ms on a Pi, in the daemon's
 *     loop) runs again only once the kept samples grew by SHAPE_REFIT_SHARE (at least
 *     SHAPE_REFIT_MIN of them): a client asking "progress" again and again (4 requests a turn)
 *     runs none, and a 60 s tumble's 120 refreshes run at most FITS_MAX.
 * Ground truth: the simulator's clean body-frame field (mag_clean_ut) and its own cells. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_session.h"
#include "headingd/calib/sphere_coverage.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"
#include "soft_iron_turned.h"

#define RATE_HZ 100.0
#define REFRESH_S 0.5
#define RUN_S 95.0
#define GOAL_BY_S 90.0
#define TIME_FACTOR 1.1
#define TIME_SLACK_S 1.0
#define TRUTH_AT_GOAL_MIN 0.8
/* At 25 uT with twice the datasheet's noise the progress runs up to 0.10 ahead of the truth
 * without any iron (noise scatters the frontier's samples into neighbouring cells). */
#define AHEAD_TOL 0.15
#define AHEAD_FROM 0.5
#define CAP_AHEAD_TOL 0.1

static const double sites[3][2] = { { 51.0, 66.0 }, { 42.0, -13.0 }, { 25.0, -65.0 } };
static const double hard_ut[3] = { 20.0, -15.0, 8.0 };

struct progress {
	double goal_s;        /* first refresh at the goal; NAN if never */
	double truth_at_goal; /* the true coverage then */
	double worst_ahead;   /* largest progress - true coverage over the refreshes past AHEAD_FROM */
	double final;         /* progress at the end */
	double truth_final;   /* the true coverage at the end */
};

/* A tumble (or, cap_deg > 0, the field's direction kept within cap_deg of its start by
 * swinging the robot back and forth) through soft iron s. */
static void run(const double site[2], const double s[3][3], double noise_ut, double cap_deg, struct progress *pr)
{
	struct calib_session_config cfg;
	struct calib_session session;
	struct sphere_coverage truth;
	struct sim_params p;
	double inc = site[1] * RAD_PER_DEG, next_refresh_s = REFRESH_S, first[3] = { 0, 0, 0 };
	long n = (long)(RUN_S * RATE_HZ);

	sim_params_defaults(&p);
	p.motion = SIM_MOTION_TUMBLE;
	p.earth_field_ned_ut[0] = site[0] * cos(inc);
	p.earth_field_ned_ut[1] = 0.0;
	p.earth_field_ned_ut[2] = site[0] * sin(inc);
	p.mag_noise_ut = noise_ut;
	memcpy(p.soft_iron, s, sizeof(p.soft_iron));
	memcpy(p.hard_iron_ut, hard_ut, sizeof(hard_ut));
	calib_session_config_defaults(&cfg);
	cfg.field_radius_ut = site[0];
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);
	sphere_coverage_init(&truth, cfg.cells);
	pr->goal_s = NAN;
	pr->truth_at_goal = NAN;
	pr->worst_ahead = -1.0;
	for (long i = 0; i < n; i++) {
		double t = (double)i / RATE_HZ;
		struct sim_world_state w;
		struct sample smp;

		sim_world_at(&p, t, &w);
		if (cap_deg > 0.0) {
			/* the cap: keep only the samples whose true direction is within cap_deg of the
			 * first one's (the robot swung, never turned over) */
			double u[3] = { 0, 0, 0 };

			vec3_normalize(w.mag_clean_ut, u);
			if (i == 0)
				memcpy(first, u, sizeof(first));
			if (acos(fmin(1.0, vec3_dot(u, first))) > cap_deg * RAD_PER_DEG)
				continue;
		}
		memset(&smp, 0, sizeof(smp));
		smp.t_s = t;
		smp.has_mag = smp.has_accel = true;
		memcpy(smp.mag_ut, w.mag_ut, sizeof(w.mag_ut));
		memcpy(smp.accel_mps2, w.accel_mps2, sizeof(w.accel_mps2));
		if (calib_session_offer(&session, &smp))
			sphere_coverage_add(&truth, w.mag_clean_ut);
		if (t + 1e-9 >= next_refresh_s) {
			double progress, ahead;

			next_refresh_s += REFRESH_S;
			calib_session_refresh(&session);
			progress = calib_session_coverage(&session);
			ahead = progress - sphere_coverage_fraction(&truth, 1);
			if (progress >= AHEAD_FROM && ahead > pr->worst_ahead)
				pr->worst_ahead = ahead;
			if (isnan(pr->goal_s) && calib_session_goal_reached(&session)) {
				pr->goal_s = t;
				pr->truth_at_goal = sphere_coverage_fraction(&truth, 1);
			}
		}
	}
	pr->final = calib_session_coverage(&session);
	pr->truth_final = sphere_coverage_fraction(&truth, 1);
	calib_session_free(&session);
}

/* A 3.3:1 tumble at 42 uT / -13, 0.6 uT, 60 s, refreshed every 0.5 s, and after each refresh
 * 20 more with no new sample. Expected fits: the first at 200 samples, then one each time the
 * count has grown by a tenth: log(count / 200) / log(1.1) + 1, 38 for 6000 samples; FITS_MAX 45. */
#define FITS_MAX 45u
static void test_refit_cost(void)
{
	static const double scale[3] = { 1.65, 1.0, 0.5 };
	struct calib_session_config cfg;
	struct calib_session session;
	struct sim_params p;
	double s[3][3], inc = -13.0 * RAD_PER_DEG, next_refresh_s = REFRESH_S;
	unsigned long repeat_fits = 0;

	soft_iron_turned(scale, s);
	sim_params_defaults(&p);
	p.motion = SIM_MOTION_TUMBLE;
	p.earth_field_ned_ut[0] = 42.0 * cos(inc);
	p.earth_field_ned_ut[1] = 0.0;
	p.earth_field_ned_ut[2] = 42.0 * sin(inc);
	p.mag_noise_ut = 0.6;
	memcpy(p.soft_iron, s, sizeof(p.soft_iron));
	memcpy(p.hard_iron_ut, hard_ut, sizeof(hard_ut));
	calib_session_config_defaults(&cfg);
	cfg.field_radius_ut = 42.0;
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);
	for (long i = 0; i < (long)(60.0 * RATE_HZ); i++) {
		double t = (double)i / RATE_HZ;
		struct sim_world_state w;
		struct sample smp;

		sim_world_at(&p, t, &w);
		memset(&smp, 0, sizeof(smp));
		smp.t_s = t;
		smp.has_mag = smp.has_accel = true;
		memcpy(smp.mag_ut, w.mag_ut, sizeof(w.mag_ut));
		memcpy(smp.accel_mps2, w.accel_mps2, sizeof(w.accel_mps2));
		calib_session_offer(&session, &smp);
		if (t + 1e-9 >= next_refresh_s) {
			unsigned long before;
			double progress;

			next_refresh_s += REFRESH_S;
			calib_session_refresh(&session);
			progress = calib_session_coverage(&session);
			before = session.shape_fits;
			for (int q = 0; q < 20; q++) {
				calib_session_refresh(&session);
				CHECK(calib_session_coverage(&session) == progress);
			}
			repeat_fits += session.shape_fits - before;
		}
	}
	printf("refit cost: %zu samples kept, %lu ellipsoid fits in 120 refreshes, %lu in 2400 repeated ones; "
	       "progress %.3f\n", session.count, session.shape_fits, repeat_fits, calib_session_coverage(&session));
	CHECK_MSG(repeat_fits == 0, "%lu fits for progress asked again with no new sample", repeat_fits);
	CHECK_MSG(session.shape_fits >= 1 && session.shape_fits <= FITS_MAX, "%lu ellipsoid fits", session.shape_fits);
	CHECK(session.shape_corrected);
	CHECK(calib_session_goal_reached(&session));
	calib_session_free(&session);
}

int main(void)
{
	test_refit_cost();
	static const double scales[2][3] = { { 1.65, 1.0, 0.5 }, { 1.4, 1.0, 0.7 } };
	static const char *const names[2] = { "3.3:1", "2:1" };
	static const double noises_ut[2] = { 0.3, 0.6 };
	static const double identity[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };

	for (int site = 0; site < 3; site++) {
		struct progress plains[2];

		for (int q = 0; q < 2; q++)
			run(sites[site], identity, noises_ut[q], 0.0, &plains[q]);
		for (int k = 0; k < 2; k++) {
			double s[3][3];

			soft_iron_turned(scales[k], s);
			for (int q = 0; q < 2; q++) {
				struct progress plain = plains[q], iron, cap60, cap80;

				run(sites[site], s, noises_ut[q], 0.0, &iron);
				run(sites[site], s, noises_ut[q], 60.0, &cap60);
				run(sites[site], s, noises_ut[q], 80.0, &cap80);
				printf("%.0f uT/%.0f %s noise %.1f: goal at %.1f s (no iron %.1f s), true coverage then %.3f (%.3f), "
				       "final %.3f, ahead of the truth by %.3f (%.3f) at most; caps 60/80 deg: final %.3f / %.3f, "
				       "true %.3f / %.3f\n",
				       sites[site][0], sites[site][1], names[k], noises_ut[q], iron.goal_s, plain.goal_s,
				       iron.truth_at_goal, plain.truth_at_goal, iron.final, iron.worst_ahead, plain.worst_ahead,
				       cap60.final, cap80.final, cap60.truth_final, cap80.truth_final);
				CHECK_MSG(!isnan(plain.goal_s), "no iron: goal never reached");
				CHECK_MSG(!isnan(iron.goal_s) && iron.goal_s <= GOAL_BY_S &&
						  iron.goal_s <= TIME_FACTOR * plain.goal_s + TIME_SLACK_S,
					  "%s: goal at %.1f s, without iron %.1f s", names[k], iron.goal_s, plain.goal_s);
				CHECK_MSG(iron.worst_ahead <= AHEAD_TOL && plain.worst_ahead <= AHEAD_TOL,
					  "progress ahead of the true coverage by %.3f (no iron %.3f)", iron.worst_ahead,
					  plain.worst_ahead);
				CHECK_MSG(iron.truth_at_goal >= TRUTH_AT_GOAL_MIN && plain.truth_at_goal >= TRUTH_AT_GOAL_MIN,
					  "the goal with a true coverage of %.3f (no iron %.3f)", iron.truth_at_goal,
					  plain.truth_at_goal);
				CHECK_MSG(isnan(cap60.goal_s) && isnan(cap80.goal_s), "a cap reached the goal (%.3f / %.3f)",
					  cap60.final, cap80.final);
				CHECK_MSG(cap60.final <= cap60.truth_final + CAP_AHEAD_TOL &&
						  cap80.final <= cap80.truth_final + CAP_AHEAD_TOL,
					  "a cap's progress %.3f / %.3f against its true coverage %.3f / %.3f", cap60.final,
					  cap80.final, cap60.truth_final, cap80.truth_final);
			}
		}
	}
	return check_exit();
}
