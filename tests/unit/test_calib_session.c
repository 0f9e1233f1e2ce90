/* calib_session: lingering adds nothing, a full tumble reaches the goal, guidance names the
 * missing direction. Ground truth: directions generated here. */
#include "check.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "headingd/calib/calib_session.h"
#include "headingd/base/vec3.h"

static struct sample field_sample(const double dir[3], const double offset[3], double radius)
{
	struct sample s;

	memset(&s, 0, sizeof(s));
	s.has_mag = true;
	for (int i = 0; i < 3; i++)
		s.mag_ut[i] = offset[i] + radius * dir[i];
	return s;
}

static double lcg_gaussian(uint64_t *state)
{
	double u1, u2;

	*state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
	u1 = ((double)(*state >> 11) + 1.0) / 9007199254740993.0;
	*state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
	u2 = (double)(*state >> 11) / 9007199254740992.0;
	return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

/* 200 s of one pose at 100 Hz with the simulator's sensor noise (0.3 uT per axis, Box-Muller
 * from a fixed LCG): the noise cloud fills in the first seconds (14 samples at 0.7 deg, a
 * 0.63 uT chord in a 0.3 uT cloud) and afterwards only its rare Gaussian tails add any (12
 * more in 190 s, against ~60 per second while tumbling): lingering cannot weigh on the fit. */
static void lingering_with_noise(void)
{
	struct calib_session_config cfg;
	struct calib_session session;
	const double pose[3] = { 20.0, -5.0, 47.0 };
	uint64_t state = 12345;
	size_t after_10s = 0;

	calib_session_config_defaults(&cfg);
	cfg.field_radius_ut = 51.6;
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);
	for (int i = 0; i < 20000; i++) {
		struct sample s;

		memset(&s, 0, sizeof(s));
		s.has_mag = true;
		for (int a = 0; a < 3; a++)
			s.mag_ut[a] = pose[a] + 0.3 * lcg_gaussian(&state);
		calib_session_offer(&session, &s);
		if (i == 999)
			after_10s = session.count;
	}
	fprintf(stderr, "lingering: %zu kept after 10 s, %zu after 200 s\n", after_10s, session.count);
	CHECK_MSG(session.count <= 40, "lingering kept %zu samples", session.count);
	CHECK_MSG(session.count - after_10s <= 15, "lingering kept %zu samples after the first 10 s",
		  session.count - after_10s);
	calib_session_free(&session);
}

/* Planar mode, 0.6 uT of noise (twice the datasheet's), 400 Hz, refreshed every 0.5 s as
 * `headingd calibrate` does. A robot standing still 10 s: its noise cloud's azimuths about
 * the cloud's own middle fill every sector (the box-centre count reached the goal in 0.5 s,
 * and a 17 %-of-a-turn recording was fitted): no coverage at all. Then it turns at 20 deg/s
 * on a 10.6 uT ring (25 uT / -65 deg): after a quarter turn the progress shows a quarter to
 * a half (a short arc's circle is pulled towards it), the goal not before three quarters of
 * a turn (the fit's own check needs 75 %) and by the end of 20 s (400 deg). */
static void planar_still_is_no_turn(void)
{
	struct calib_session_config cfg;
	struct calib_session session;
	const double centre[3] = { -32.0, 27.0, -1.6 };
	uint64_t state = 777;
	double max_still = 0.0, quarter = 0.0;
	bool goal_early = false;

	calib_session_config_defaults(&cfg);
	cfg.planar = true;
	cfg.field_radius_ut = 25.0;
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);
	for (int i = 1; i <= 400 * 30; i++) {
		double t = i / 400.0, az = t < 10.0 ? 0.0 : 20.0 * (t - 10.0) * RAD_PER_DEG;
		struct sample s;

		memset(&s, 0, sizeof(s));
		s.has_mag = true;
		s.mag_ut[0] = centre[0] + 10.6 * cos(az) + 0.6 * lcg_gaussian(&state);
		s.mag_ut[1] = centre[1] + 10.6 * sin(az) + 0.6 * lcg_gaussian(&state);
		s.mag_ut[2] = centre[2] + 0.6 * lcg_gaussian(&state);
		calib_session_offer(&session, &s);
		if (i % 200)
			continue;
		calib_session_refresh(&session);
		if (t <= 10.0)
			max_still = fmax(max_still, calib_session_coverage(&session));
		if (fabs(t - 14.5) < 1e-9)
			quarter = calib_session_coverage(&session);
		if (t < 23.5 && calib_session_goal_reached(&session))
			goal_early = true;
	}
	fprintf(stderr, "planar: still %.3f at most, %.3f after a quarter turn, %.3f after 20 s of turning "
		"(ring %.2f uT, noise %.2f)\n", max_still, quarter, calib_session_coverage(&session),
		session.ring_radius_ut, session.noise_ut);
	CHECK_MSG(max_still == 0.0, "a still robot covered %.3f of a turn", max_still);
	CHECK_MSG(quarter > 0.2 && quarter <= 0.5, "a quarter turn shows %.3f", quarter);
	CHECK(!goal_early);
	CHECK(calib_session_goal_reached(&session));
	CHECK_NEAR(session.ring_radius_ut, 10.6, 0.2);
	calib_session_free(&session);
}

int main(void)
{
	struct calib_session_config cfg;
	struct calib_session session;
	const double offset[3] = { 40.0, -25.0, 60.0 };
	double up[3] = { 0, 0, 1 };
	char guidance[256];

	calib_session_config_defaults(&cfg);
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);

	/* 1000 samples in one pose (tiny jitter): one kept. */
	for (int i = 0; i < 1000; i++) {
		double d[3] = { 0.001 * sin(i), 0.001 * cos(i), 1.0 };
		struct sample s;

		vec3_normalize(d, d);
		s = field_sample(d, offset, 48.0);
		calib_session_offer(&session, &s);
	}
	CHECK_INT_EQ(session.count, 1);
	lingering_with_noise();
	planar_still_is_no_turn();
	calib_session_refresh(&session);
	CHECK(!calib_session_goal_reached(&session));
	calib_session_guidance(&session, guidance, sizeof(guidance));
	CHECK(strlen(guidance) > 0);

	/* Only the upper hemisphere: coverage near one half, goal not reached. */
	for (int i = 0; i < 4000; i++) {
		double z = (i + 0.5) / 4000.0, phi = i * 2.399963229728653;
		double r = sqrt(1 - z * z), d[3] = { r * cos(phi), r * sin(phi), z };
		struct sample s = field_sample(d, offset, 48.0);

		calib_session_offer(&session, &s);
	}
	calib_session_refresh(&session);
	/* the sphere-fit centre must sit at the true offset even from half a sphere */
	CHECK_NEAR(session.centre_ut[0], offset[0], 0.5);
	CHECK_NEAR(session.centre_ut[1], offset[1], 0.5);
	CHECK_NEAR(session.centre_ut[2], offset[2], 0.5);
	CHECK_MSG(calib_session_coverage(&session) > 0.4 && calib_session_coverage(&session) < 0.65,
		  "half sphere coverage %.3f", calib_session_coverage(&session));
	CHECK(!calib_session_goal_reached(&session));
	calib_session_guidance(&session, guidance, sizeof(guidance));
	CHECK_MSG(strstr(guidance, "-z axis") != NULL, "guidance: %s", guidance); /* the lower half is missing */

	/* The lower hemisphere too: goal reached, no guidance left. */
	for (int i = 0; i < 4000; i++) {
		double z = -(i + 0.5) / 4000.0, phi = i * 2.399963229728653;
		double r = sqrt(1 - z * z), d[3] = { r * cos(phi), r * sin(phi), z };
		struct sample s = field_sample(d, offset, 48.0);

		calib_session_offer(&session, &s);
	}
	calib_session_refresh(&session);
	CHECK_MSG(calib_session_goal_reached(&session), "coverage %.3f", calib_session_coverage(&session));
	calib_session_guidance(&session, guidance, sizeof(guidance));
	CHECK_INT_EQ(strlen(guidance), 0);
	CHECK(session.count < cfg.max_samples);
	(void)up;
	calib_session_free(&session);

	/* Planar: a full circle of azimuths reaches the goal in planar mode only. */
	cfg.planar = true;
	CHECK_INT_EQ(calib_session_init(&session, &cfg), 0);
	for (int i = 0; i < 720; i++) {
		double a = i * 0.5 * RAD_PER_DEG, d[3] = { 0.42 * cos(a), 0.42 * sin(a), -0.9 };
		struct sample s;

		vec3_normalize(d, d);
		s = field_sample(d, offset, 48.0);
		calib_session_offer(&session, &s);
	}
	calib_session_refresh(&session);
	CHECK_MSG(calib_session_goal_reached(&session), "planar coverage %.3f", calib_session_coverage(&session));
	calib_session_free(&session);
	return check_exit();
}
