/* bench_recalibration: the daemon's recalibration path, offline and deterministic (not a
 * timed test).
 *
 * The register-level simulator on its virtual clock plays a deliberately miscalibrated
 * LSM303DLHC (the sensor of tests/accuracy/test_recalibration.sh: 40 uT of hard iron, rotated soft
 * iron up to ~10 %, 0.5 deg of magnetometer-to-accelerometer misalignment) tumbling at
 * 60 deg/s; the driver polls it at 100 Hz with ODRs 400/220 Hz, as `headingd run` does, and
 * every reading is offered to a calib_session, as `headingd calibrate` makes the daemon
 * do, until the session's goal is reached. The samples go through calib_pipeline (the
 * daemon's fit) and the result is scored like the live test: a slow spin at 12/-8 deg of
 * tilt through the heading engine with default gates, 36 windows of 1 s, the error of each
 * window's mean heading against the simulator's truth of the outputs as read.
 *
 * Each row is one session configuration (angular spacing between kept samples, the most
 * samples kept) over several simulator seeds: time to reach the goal, samples kept, the
 * estimated against the true misalignment, and the live error. Targets (issue 3, after
 * ellipsoid calibration): systematic p95 <= 0.3 deg and max <= 0.5 deg.
 * usage: bench_recalibration            the table
 *        bench_recalibration --check    the defaults only, each seed against the targets
 *                                       (exit 1 on a miss; tests/accuracy/test_recalibration_accuracy.sh) */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/calib/calib_pipeline.h"
#include "headingd/calib/calib_session.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/base/vec3.h"

enum { WINDOWS = 36, RATE_HZ = 100, SEEDS = 6 };

#define POLL_PERIOD_S (1.0 / RATE_HZ)
#define COLLECT_TIMEOUT_S 120.0
#define TARGET_P95_DEG 0.3
#define TARGET_MAX_DEG 0.5

struct session_variant {
	const char *name;
	double min_spacing_deg;
	size_t max_samples;
};

struct run_result {
	bool ok;
	double collect_s;
	size_t samples;
	double align_deg;
	double rms_deg, p95_deg, max_deg;
};

static void sensor_params(struct sim_params *p, uint64_t seed)
{
	static const double soft[3][3] = { { 1.08, 0.05, 0.02 }, { 0.05, 0.93, -0.04 }, { 0.02, -0.04, 1.01 } };

	sim_params_defaults(p);
	p->part = SIM_PART_LSM303DLHC;
	p->motion = SIM_MOTION_TUMBLE;
	p->seed = seed;
	p->tumble_rate_dps = 60.0;
	p->spin_rate_dps = 20.0;
	p->pitch_deg = 12.0;
	p->roll_deg = -8.0;
	p->hard_iron_ut[0] = 40.0;
	p->hard_iron_ut[1] = -25.0;
	p->hard_iron_ut[2] = 30.0;
	memcpy(p->soft_iron, soft, sizeof(soft));
	p->misalignment_deg[0] = 0.3;
	p->misalignment_deg[1] = -0.25;
	p->misalignment_deg[2] = 0.3;
	p->mag_noise_ut = 0.3;
	/* Roughly WMM2025 at Nashua, NH in 2026 (the test's site): north, east, down. */
	p->earth_field_ned_ut[0] = 19.6;
	p->earth_field_ned_ut[1] = -4.85;
	p->earth_field_ned_ut[2] = 47.5;
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static double true_misalignment_deg(const struct sim_params *p)
{
	const double *m = p->misalignment_deg;

	return sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
}

/* Advance the virtual clock by one poll period and read, as the daemon's timer does. */
static int poll_once(struct lsm303 *dev, struct sim_lsm303 *sim, double *t, struct sample *s)
{
	int rc;

	*t += POLL_PERIOD_S;
	sim_lsm303_set_time(sim, *t);
	rc = lsm303_sample_read(dev, s, NULL);
	/* The driver stamps readings with CLOCK_MONOTONIC; here time is the simulator's. */
	s->t_s = *t;
	return rc;
}

static int collect(struct lsm303 *dev, struct sim_lsm303 *sim, double *t, const struct session_variant *v,
		   struct calib_session *session, double *collect_s)
{
	struct calib_session_config cfg;
	double start = *t, next_refresh = *t + 0.5;
	struct sample s;

	calib_session_config_defaults(&cfg);
	cfg.min_spacing_deg = v->min_spacing_deg;
	cfg.max_samples = v->max_samples;
	cfg.field_radius_ut = 51.6;
	if (calib_session_init(session, &cfg) < 0)
		return -ENOMEM;
	while (*t - start < COLLECT_TIMEOUT_S) {
		if (poll_once(dev, sim, t, &s) == 0)
			calib_session_offer(session, &s);
		if (*t >= next_refresh) {
			next_refresh += 0.5;
			calib_session_refresh(session);
			if (calib_session_goal_reached(session))
				break;
		}
	}
	*collect_s = *t - start;
	return 0;
}

/* 36 windows of 1 s of slow spin: |mean error| per window against the truth as read. */
static void score_live(struct lsm303 *dev, struct sim_lsm303 *sim, double *t, const struct sim_params *spin,
		       const struct calibration *cal, struct run_result *res)
{
	struct heading_engine_config cfg;
	struct heading_engine engine;
	double means[WINDOWS];
	int windows = 0;

	heading_engine_config_defaults(&cfg);
	heading_engine_init(&engine, &cfg, cal, NULL);
	sim_lsm303_set_params(sim, spin);
	/* Let the accelerometer low-pass and the gates' hold-off settle first. */
	for (double end = *t + 2.0; *t < end;) {
		struct heading_output out;
		struct sample s;

		if (poll_once(dev, sim, t, &s) == 0)
			heading_engine_step(&engine, &s, false, &out);
	}
	while (windows < WINDOWS) {
		double sum = 0.0;
		int n = 0;

		for (int k = 0; k < RATE_HZ; k++) {
			struct heading_output out;
			struct sim_world_state truth;
			struct sample s;

			if (poll_once(dev, sim, t, &s) != 0)
				continue;
			heading_engine_step(&engine, &s, false, &out);
			sim_lsm303_truth_read(sim, 0x1E, &truth);
			if (!out.valid)
				continue;
			sum += angle_wrap_360_deg(out.heading_mag_deg - truth.heading_deg + 180.0) - 180.0;
			n++;
		}
		if (n > RATE_HZ / 2)
			means[windows++] = fabs(sum / n);
	}
	qsort(means, WINDOWS, sizeof(double), compare_double);
	res->rms_deg = 0.0;
	for (int i = 0; i < WINDOWS; i++)
		res->rms_deg += means[i] * means[i];
	res->rms_deg = sqrt(res->rms_deg / WINDOWS);
	res->p95_deg = means[(int)ceil(0.95 * WINDOWS) - 1];
	res->max_deg = means[WINDOWS - 1];
}

static struct run_result run_one(const struct session_variant *v, uint64_t seed)
{
	struct run_result res = { 0 };
	struct sim_params tumble, spin;
	struct lsm303_settings settings;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result fit;
	struct calib_session session;
	struct error_info err;
	struct sim_lsm303 *sim;
	struct lsm303 dev;
	struct bus bus;
	double t = 0.0;

	sensor_params(&tumble, seed);
	spin = tumble;
	spin.motion = SIM_MOTION_SPIN;
	sim = sim_lsm303_create(&tumble, SIM_CLOCK_VIRTUAL);
	if (!sim)
		return res;
	sim_lsm303_bus(sim, &bus);
	lsm303_settings_defaults(&settings);
	settings.accel_odr_hz = 400.0;
	settings.mag_odr_hz = 220.0;
	if (lsm303_open(&dev, &bus, &settings, &err) < 0) {
		fprintf(stderr, "bench_recalibration: %s\n", err.text);
		sim_lsm303_destroy(sim);
		return res;
	}
	if (collect(&dev, sim, &t, v, &session, &res.collect_s) == 0) {
		calib_pipeline_options_defaults(&opt);
		opt.expected_field_ut = 51.6;
		opt.inclination_deg = 66.6;
		opt.sensor_part = "LSM303DLHC";
		res.samples = session.count;
		if (calib_pipeline_run(session.samples, session.count, &opt, &fit, &err) == 0 &&
		    fit.quality.accepted) {
			res.align_deg = fit.aligned ? fit.alignment.angle_deg : 0.0;
			score_live(&dev, sim, &t, &spin, &fit.calibration, &res);
			res.ok = true;
		}
		calib_session_free(&session);
	}
	sim_lsm303_destroy(sim);
	return res;
}

/* --check: the session defaults, every seed against the targets; exit 1 when one misses. */
static int check_defaults(void)
{
	struct calib_session_config defaults;
	struct session_variant v = { "defaults", 0.0, 0 };
	struct sim_params p;
	int failed = 0;

	calib_session_config_defaults(&defaults);
	v.min_spacing_deg = defaults.min_spacing_deg;
	v.max_samples = defaults.max_samples;
	sensor_params(&p, 1);
	for (uint64_t seed = 1; seed <= SEEDS; seed++) {
		struct run_result r = run_one(&v, seed);
		bool ok = r.ok && r.p95_deg <= TARGET_P95_DEG && r.max_deg <= TARGET_MAX_DEG;

		printf("%s: seed %llu: %zu samples in %.1f s, alignment %.3f deg (true %.3f), live error "
		       "rms %.3f p95 %.3f max %.3f deg (targets p95 <= %.1f, max <= %.1f)\n",
		       ok ? "PASS" : "FAIL", (unsigned long long)seed, r.samples, r.collect_s, r.align_deg,
		       true_misalignment_deg(&p), r.rms_deg, r.p95_deg, r.max_deg, TARGET_P95_DEG, TARGET_MAX_DEG);
		failed += !ok;
	}
	return failed ? 1 : 0;
}

int main(int argc, char **argv)
{
	static const struct session_variant variants[] = {
		{ "2.5 deg, 4000 (before)", 2.5, 4000 },
		{ "1.0 deg, 8000", 1.0, 8000 },
		{ "0.7 deg, 8000 (default)", 0.7, 8000 },
		{ "0.5 deg, 8000", 0.5, 8000 },
	};
	struct sim_params p;

	if (argc > 1 && strcmp(argv[1], "--check") == 0)
		return check_defaults();

	sensor_params(&p, 1);
	printf("bench_recalibration: DLHC tumbling at 60 deg/s, polled at %d Hz (ODR 400/220), "
	       "misalignment %.2f deg; live score: spin at 12/-8 deg tilt, %d x 1 s\n",
	       RATE_HZ, true_misalignment_deg(&p), WINDOWS);
	printf("targets: systematic p95 <= 0.3 deg, max <= 0.5 deg; rms and p95 are means over the seeds, "
	       "max and worst95 the worst seed\n\n");
	printf("%-24s %5s %9s %8s %10s %8s %8s %8s %8s\n", "session", "seeds", "collect_s", "samples", "align_deg",
	       "rms", "p95", "max", "worst95");
	for (size_t v = 0; v < sizeof(variants) / sizeof(variants[0]); v++) {
		double collect_s = 0, samples = 0, align = 0, rms = 0, p95 = 0, max = 0, worst_p95 = 0;
		int ok = 0;

		for (uint64_t seed = 1; seed <= SEEDS; seed++) {
			struct run_result r = run_one(&variants[v], seed);

			if (!r.ok)
				continue;
			ok++;
			collect_s += r.collect_s;
			samples += (double)r.samples;
			align += r.align_deg;
			rms += r.rms_deg;
			p95 += r.p95_deg;
			if (r.p95_deg > worst_p95)
				worst_p95 = r.p95_deg;
			if (r.max_deg > max)
				max = r.max_deg;
		}
		if (ok == 0) {
			printf("%-24s no accepted fit\n", variants[v].name);
			continue;
		}
		printf("%-24s %5d %9.1f %8.0f %10.3f %8.3f %8.3f %8.3f %8.3f\n", variants[v].name, ok, collect_s / ok,
		       samples / ok, align / ok, rms / ok, p95 / ok, max, worst_p95);
	}
	return 0;
}
