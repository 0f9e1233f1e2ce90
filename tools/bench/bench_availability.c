/* bench_availability: how many clean samples the daemon publishes valid, and how many of
 * those are wrong (a table, not a test; issue 12 item 8).
 *
 * The sensor is the register-level simulator read through the LSM303 driver, as the daemon
 * reads it: a board with hard and soft iron and a small magnetometer-to-accelerometer
 * misalignment, at three sites (51 uT/66 deg, 42 uT/-13 deg, 25 uT/-65 deg), both parts
 * (DLHC, AGR) at datasheet noise (0.3 uT, 0.02 m/s^2) and twice that, polled at 50, 100 and
 * 400 Hz (mag ODR = poll rate rounded up, capped at the part's fastest; accel ODR >= poll
 * rate). The board is first calibrated as `headingd calibrate` does it: a calib_session fed
 * by a simulated tumble (or, planar, a level turn on the spot) until its goal, then
 * calib_pipeline with the daemon's options (the site's WMM field and inclination, max
 * residual 3 %). Then the heading engine with the default configuration and the site's
 * reference (as with [location]) runs through clean scenarios:
 *
 *   static   20 s at rest, pitch 4, roll -3
 *   spin15   30 s of turning at 15 deg/s, pitch 14, roll -9
 *   spin40   20 s at 40 deg/s, pitch -6, roll 15
 *   drive    60 s of the simulator's drive (turns up to ~30 deg/s), tilts up to 0.5 deg
 *   vib      the drive with tilts up to 3 deg and 0.5 m/s^2 of 25 Hz vibration
 *   ramps    60 s of the drive onto a 10 deg ramp (1 s) and off it, then a 6 deg hill
 *
 * valid: share of the samples after the first 2 s of each scenario published valid.
 * wrong: share of the valid samples more than 2 deg from the truth of the sample read: on
 * clean data that is the sensor's own noise (at 25 uT and 0.3 uT one sample's heading
 * scatters by ~1.6 deg), which no gate can remove. sys>2: share of 1-s windows (at least
 * half of them valid) whose mean error exceeds 2 deg: the systematic error, calibration's
 * and tilt's. p95, p95_1s: the 95th percentile of |error| of the valid samples and of the
 * 1-s window means (the settled error, noise averaged). What the gates let through wrong, against a clean twin with the same noise,
 * is bench_gates' "bad out" column. heldok: share of the invalid samples whose own heading
 * (calibrated, tilt-compensated, unfiltered) was within 2 deg of the truth: held back
 * although right. noise: per-sample heading scatter at rest (the
 * standard deviation about its mean). lag: at 30 deg/s level, the mean of (truth at the
 * poll - published) over whole turns, divided by the rate: sample age + filtering.
 * The disturbance catch is bench_gates' table.
 *
 * usage: bench_availability [--rate HZ] [--site 51|42|25] [--part dlhc|agr] [--noise 1|2]
 *                           [--calib tumble|planar] [--no-lag]
 * each option narrows the grid (default: all of it). A rejected fit's verdict goes to stderr;
 * BENCH_FIT_REASON=1 prints every fit's reason there too. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_sites.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/calib/calib_session.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/base/vec3.h"

#define BENCH_SETTLE_S 2.0
#define BENCH_WRONG_DEG 2.0
#define BENCH_COLLECT_TIMEOUT_S 180.0
#define BENCH_LAG_RATE_DPS 30.0

enum scenario_id { SC_STATIC, SC_SPIN15, SC_SPIN40, SC_DRIVE, SC_VIB, SC_RAMPS, SC_COUNT };

static const char *const scenario_names[SC_COUNT] = { "static", "spin15", "spin40", "drive", "vib", "ramps" };
static const double scenario_duration_s[SC_COUNT] = { 20.0, 30.0, 20.0, 60.0, 60.0, 60.0 };


struct cell {
	const struct bench_field_site *site;
	enum sim_part part;
	double noise_scale;
	bool planar;
	double rate_hz;
};

/* Absolute errors of a cell's valid samples and of its 1-s window means, for the p95s. */
struct error_sink {
	double *sample_deg, *window_deg;
	size_t n_sample, n_window, cap;
};

static void sink_add(double *v, size_t *n, size_t cap, double x)
{
	if (*n < cap)
		v[(*n)++] = fabs(x);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static double p95_of(double *v, size_t n)
{
	if (!n)
		return NAN;
	qsort(v, n, sizeof(v[0]), cmp_double);
	return v[(size_t)(0.95 * (double)(n - 1))];
}

struct tally {
	long counted, valid, wrong;
	long windows, windows_off;   /* 1-s windows with a mean; those > 2 deg off */
	long held_right;             /* invalid samples whose own heading was within 2 deg */
	long reject[HEADING_REJECT_COUNT];
	double noise_deg;   /* static only */
};

static void site_field_ned(const struct bench_field_site *s, double ned[3])
{
	double inc = s->inclination_deg * RAD_PER_DEG;

	ned[0] = s->field_ut * cos(inc);
	ned[1] = 0.0;
	ned[2] = s->field_ut * sin(inc);
}

/* The board: the iron of a small robot (a hard iron larger than the weakest site's field,
 * soft iron up to ~8 %), the site's field, the noise. */
static void board_params(const struct cell *c, struct sim_params *p)
{
	static const double soft[3][3] = { { 1.06, -0.04, 0.03 }, { -0.04, 0.95, 0.05 }, { 0.03, 0.05, 1.02 } };
	static const double hard_ut[3] = { -32.0, 27.0, 21.0 }, misalign_deg[3] = { -0.2, 0.35, 0.25 };

	sim_params_defaults(p);
	p->part = c->part;
	p->seed = 11;
	memcpy(p->hard_iron_ut, hard_ut, sizeof(hard_ut));
	memcpy(p->soft_iron, soft, sizeof(soft));
	memcpy(p->misalignment_deg, misalign_deg, sizeof(misalign_deg));
	p->mag_noise_ut *= c->noise_scale;
	p->accel_noise_mps2 *= c->noise_scale;
	site_field_ned(c->site, p->earth_field_ned_ut);
}

static void reference_for(const struct bench_field_site *s, struct heading_reference *ref)
{
	memset(ref, 0, sizeof(*ref));
	ref->has_location = true;
	ref->total_field_ut = s->field_ut;
	ref->inclination_deg = s->inclination_deg;
}

struct rig {
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	double t_s;
};

static int rig_open(struct rig *r, const struct sim_params *p, double rate_hz)
{
	struct lsm303_settings settings;
	struct error_info err;

	memset(r, 0, sizeof(*r));
	r->sim = sim_lsm303_create(p, SIM_CLOCK_VIRTUAL);
	if (!r->sim)
		return -ENOMEM;
	sim_lsm303_bus(r->sim, &r->bus);
	lsm303_settings_defaults(&settings);
	/* as the daemon's sensor_link: mag ODR from the poll rate; accel at least as fast */
	settings.accel_odr_hz = rate_hz > 100.0 ? rate_hz : 100.0;
	settings.mag_odr_hz = rate_hz;
	settings.mag_range_gauss = 1.9;
	if (lsm303_open(&r->dev, &r->bus, &settings, &err) < 0) {
		fprintf(stderr, "bench_availability: %s\n", err.text);
		sim_lsm303_destroy(r->sim);
		return -EIO;
	}
	return 0;
}

static void rig_close(struct rig *r)
{
	sim_lsm303_destroy(r->sim);
}

static int rig_poll(struct rig *r, double rate_hz, struct sample *s)
{
	int rc;

	r->t_s += 1.0 / rate_hz;
	sim_lsm303_set_time(r->sim, r->t_s);
	rc = lsm303_sample_read(&r->dev, s, NULL);
	s->t_s = r->t_s;
	return rc;
}

/* `headingd calibrate`: a session fed until its goal, then the daemon's pipeline. */
static int calibrate(const struct cell *c, struct calibration *cal, char *method, size_t method_len)
{
	struct sim_params p;
	struct calib_session_config scfg;
	struct calib_session session;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *res;
	struct error_info err;
	struct rig rig;
	double next_refresh = 0.5;
	int rc = -1;

	board_params(c, &p);
	if (c->planar) {
		p.motion = SIM_MOTION_SPIN;
		p.spin_rate_dps = 20.0;
	} else {
		p.motion = SIM_MOTION_TUMBLE;
		p.tumble_rate_dps = 60.0;
	}
	if (rig_open(&rig, &p, c->rate_hz) < 0)
		return -1;
	calib_session_config_defaults(&scfg);
	scfg.planar = c->planar;
	scfg.field_radius_ut = c->site->field_ut;
	if (calib_session_init(&session, &scfg) < 0) {
		rig_close(&rig);
		return -1;
	}
	while (rig.t_s < BENCH_COLLECT_TIMEOUT_S) {
		struct sample s;

		if (rig_poll(&rig, c->rate_hz, &s) == 0)
			calib_session_offer(&session, &s);
		if (rig.t_s >= next_refresh) {
			next_refresh += 0.5;
			calib_session_refresh(&session);
			if (calib_session_goal_reached(&session))
				break;
		}
	}
	res = calloc(1, sizeof(*res));
	calib_pipeline_options_defaults(&opt);
	opt.method = c->planar ? CALIB_METHOD_PLANAR : CALIB_METHOD_AUTO;
	opt.max_residual_pct = 3.0;   /* [calibration] max_residual_pct's default */
	opt.expected_field_ut = c->site->field_ut;
	opt.inclination_deg = c->site->inclination_deg;
	opt.sensor_part = c->part == SIM_PART_LSM303AGR ? "LSM303AGR" : "LSM303DLHC";
	if (res && calib_pipeline_run(session.samples, session.count, &opt, res, &err) == 0) {
		snprintf(method, method_len, "%s%s", calib_method_name(res->fit.method),
			 res->quality.accepted ? "" : "(rejected)");
		if (res->quality.accepted) {
			*cal = res->calibration;
			rc = 0;
		} else {
			fprintf(stderr, "bench_availability: fit rejected: %s\n", res->quality.reasons);
		}
		if (getenv("BENCH_FIT_REASON"))
			fprintf(stderr, "bench_availability: %s\n", res->fit.reason);
	} else {
		snprintf(method, method_len, "failed");
	}
	free(res);
	calib_session_free(&session);
	rig_close(&rig);
	return rc;
}

/* Slope under the ramps scenario, radians, downhill towards azimuth 30 deg. */
static double ramp_slope_rad(double t_s)
{
	double s = 0.0;

	if (t_s >= 10.0 && t_s < 30.0)
		s = 10.0 * fmin(1.0, t_s - 10.0);
	else if (t_s >= 30.0 && t_s < 31.0)
		s = 10.0 * (31.0 - t_s);
	else if (t_s >= 35.0 && t_s < 50.0)
		s = 6.0 * fmin(1.0, (t_s - 35.0) / 10.0);
	else if (t_s >= 50.0 && t_s < 60.0)
		s = 6.0 * fmax(0.0, 1.0 - (t_s - 50.0) / 10.0);
	return s * RAD_PER_DEG;
}

/* The drive's pose put on the slope: R = slope * R_drive, back to a static pose. */
static void ramp_pose(const struct sim_params *drive, double t_s, struct sim_params *out)
{
	struct sim_trajectory traj;
	struct sim_pose pose;
	double a[3][3], b[3][3], bt[3][3], slope[3][3], tilted[3][3], az = 30.0 * RAD_PER_DEG;

	sim_world_trajectory(drive, &traj);
	sim_motion_pose_at(&traj, t_s, &pose);
	mat3_from_euler_zyx(0.0, ramp_slope_rad(t_s), az, a);
	mat3_from_euler_zyx(0.0, 0.0, az, b);
	mat3_transpose(b, bt);
	mat3_mul(a, bt, slope);
	mat3_mul(slope, pose.r_ned_from_frd, tilted);
	*out = *drive;
	out->motion = SIM_MOTION_STATIC;
	/* ZYX Euler angles of the tilted pose */
	out->heading_deg = atan2(tilted[1][0], tilted[0][0]) * DEG_PER_RAD;
	out->pitch_deg = asin(fmax(-1.0, fmin(1.0, -tilted[2][0]))) * DEG_PER_RAD;
	out->roll_deg = atan2(tilted[2][1], tilted[2][2]) * DEG_PER_RAD;
}

static void scenario_params(enum scenario_id sc, const struct cell *c, struct sim_params *p)
{
	board_params(c, p);
	switch (sc) {
	case SC_STATIC:
		p->motion = SIM_MOTION_STATIC;
		p->heading_deg = 37.0;
		p->pitch_deg = 4.0;
		p->roll_deg = -3.0;
		break;
	case SC_SPIN15:
		p->motion = SIM_MOTION_SPIN;
		p->spin_rate_dps = 15.0;
		p->pitch_deg = 14.0;
		p->roll_deg = -9.0;
		break;
	case SC_SPIN40:
		p->motion = SIM_MOTION_SPIN;
		p->spin_rate_dps = 40.0;
		p->pitch_deg = -6.0;
		p->roll_deg = 15.0;
		break;
	case SC_DRIVE:
	case SC_RAMPS:
		p->motion = SIM_MOTION_DRIVE;
		p->drive_tilt_deg = 0.5;
		break;
	case SC_VIB:
		p->motion = SIM_MOTION_DRIVE;
		p->drive_tilt_deg = 3.0;
		p->vibration_mps2 = 0.5;
		break;
	default:
		break;
	}
}

static void run_scenario(enum scenario_id sc, const struct cell *c, const struct calibration *cal,
			 struct tally *t, struct error_sink *sink)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine engine;
	struct sim_params p, posed;
	struct rig rig;
	double sum_s = 0.0, sum_c = 0.0, sq = 0.0, win_sum = 0.0, win_end_s = BENCH_SETTLE_S + 1.0;
	long n_static = 0, win_n = 0, win_all = 0;

	memset(t, 0, sizeof(*t));
	scenario_params(sc, c, &p);
	if (rig_open(&rig, &p, c->rate_hz) < 0)
		return;
	heading_engine_config_defaults(&cfg);
	reference_for(c->site, &ref);
	heading_engine_init(&engine, &cfg, cal, &ref);
	while (rig.t_s < scenario_duration_s[sc]) {
		struct heading_output out;
		struct sim_world_state truth;
		struct sample s;
		double err;

		if (sc == SC_RAMPS) {
			ramp_pose(&p, rig.t_s + 1.0 / c->rate_hz, &posed);
			sim_lsm303_set_params(rig.sim, &posed);
		}
		if (rig_poll(&rig, c->rate_hz, &s) != 0)
			continue;
		heading_engine_step(&engine, &s, false, &out);
		if (rig.t_s < BENCH_SETTLE_S)
			continue;
		sim_lsm303_truth_read(rig.sim, 0x1E, &truth);
		if (rig.t_s >= win_end_s) {
			/* a window with at least half its samples valid has a mean to judge */
			if (win_n * 2 >= win_all && win_n > 0) {
				t->windows++;
				t->windows_off += fabs(win_sum / (double)win_n) > BENCH_WRONG_DEG;
				sink_add(sink->window_deg, &sink->n_window, sink->cap, win_sum / (double)win_n);
			}
			win_sum = 0.0;
			win_n = win_all = 0;
			win_end_s += 1.0;
		}
		win_all++;
		t->counted++;
		if (!out.valid) {
			double m_cal[3], a_cal[3];
			struct tilt_solution own;

			for (unsigned b = 0; b < HEADING_REJECT_COUNT; b++)
				t->reject[b] += (out.reject >> b) & 1u;
			/* what the sample itself would have said (calibrated, unfiltered accel) */
			calibration_apply_mag(cal, s.mag_ut, m_cal);
			calibration_apply_accel(cal, s.accel_mps2, a_cal);
			if (tilt_compensate(m_cal, a_cal, &own) == 0 &&
			    fabs(angle_diff_deg(own.heading_deg, truth.heading_deg)) <= BENCH_WRONG_DEG)
				t->held_right++;
			continue;
		}
		t->valid++;
		err = angle_diff_deg(out.heading_mag_deg, truth.heading_deg);
		t->wrong += fabs(err) > BENCH_WRONG_DEG;
		sink_add(sink->sample_deg, &sink->n_sample, sink->cap, err);
		win_sum += err;
		win_n++;
		if (sc == SC_STATIC) {
			/* scatter about the mean direction (the calibration's error is a constant here) */
			sum_s += sin(err * RAD_PER_DEG);
			sum_c += cos(err * RAD_PER_DEG);
			sq += err * err;
			n_static++;
		}
	}
	if (sc == SC_STATIC && n_static > 1) {
		double mean = atan2(sum_s, sum_c) * DEG_PER_RAD;

		t->noise_deg = sqrt(fmax(0.0, sq / (double)n_static - mean * mean));
	}
	rig_close(&rig);
}

/* Level spin at 30 deg/s for 4 whole turns after 2 s: mean lag of the published heading
 * behind the world at the poll, seconds. */
static double measure_lag_s(const struct cell *c, const struct calibration *cal)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine engine;
	struct sim_params p;
	struct rig rig;
	double end_s = BENCH_SETTLE_S + 4.0 * 360.0 / BENCH_LAG_RATE_DPS, sum = 0.0;
	long n = 0;

	board_params(c, &p);
	p.motion = SIM_MOTION_SPIN;
	p.spin_rate_dps = BENCH_LAG_RATE_DPS;
	if (rig_open(&rig, &p, c->rate_hz) < 0)
		return NAN;
	heading_engine_config_defaults(&cfg);
	reference_for(c->site, &ref);
	heading_engine_init(&engine, &cfg, cal, &ref);
	while (rig.t_s < end_s) {
		struct heading_output out;
		struct sim_world_state now;
		struct sample s;

		if (rig_poll(&rig, c->rate_hz, &s) != 0)
			continue;
		heading_engine_step(&engine, &s, false, &out);
		if (rig.t_s < BENCH_SETTLE_S || !out.valid)
			continue;
		sim_world_at(&p, rig.t_s, &now);
		sum += angle_diff_deg(now.heading_deg, out.heading_mag_deg);
		n++;
	}
	rig_close(&rig);
	return n ? sum / (double)n / BENCH_LAG_RATE_DPS : NAN;
}

/* The reject bit behind most of the invalid samples, with its share of them. */
static void top_reject(const struct tally *all, char *buf, size_t len)
{
	long invalid = all->counted - all->valid, best = 0;
	unsigned best_bit = 0;

	if (invalid <= 0) {
		snprintf(buf, len, "-");
		return;
	}
	for (unsigned b = 0; b < HEADING_REJECT_COUNT; b++)
		if (all->reject[b] > best) {
			best = all->reject[b];
			best_bit = b;
		}
	snprintf(buf, len, "%s %.0f%%", heading_reject_name(best_bit), 100.0 * (double)best / (double)invalid);
}

struct options {
	double rate_hz;       /* 0 = all */
	int site;             /* -1 = all */
	int part;             /* -1 = all */
	double noise_scale;   /* 0 = all */
	int planar;           /* -1 = all */
	bool lag;
};

static int parse_options(int argc, char **argv, struct options *o)
{
	*o = (struct options){ 0.0, -1, -1, 0.0, -1, true };
	for (int i = 1; i < argc; i++) {
		const char *v = i + 1 < argc ? argv[i + 1] : NULL;

		if (!strcmp(argv[i], "--no-lag")) {
			o->lag = false;
			continue;
		}
		if (!v)
			return -1;
		if (!strcmp(argv[i], "--rate"))
			o->rate_hz = atof(v);
		else if (!strcmp(argv[i], "--site"))
			o->site = !strcmp(v, "51") ? 0 : !strcmp(v, "42") ? 1 : !strcmp(v, "25") ? 2 : -2;
		else if (!strcmp(argv[i], "--part"))
			o->part = !strcmp(v, "dlhc") ? SIM_PART_LSM303DLHC : !strcmp(v, "agr") ? SIM_PART_LSM303AGR : -2;
		else if (!strcmp(argv[i], "--noise"))
			o->noise_scale = atof(v);
		else if (!strcmp(argv[i], "--calib"))
			o->planar = !strcmp(v, "planar") ? 1 : !strcmp(v, "tumble") ? 0 : -2;
		else
			return -1;
		if (o->site == -2 || o->part == -2 || o->planar == -2 || o->rate_hz < 0.0 || o->noise_scale < 0.0)
			return -1;
		i++;
	}
	return 0;
}

int main(int argc, char **argv)
{
	static const double rates[] = { 50.0, 100.0, 400.0 };
	static const enum sim_part parts[] = { SIM_PART_LSM303DLHC, SIM_PART_LSM303AGR };
	static const double noise[] = { 1.0, 2.0 };
	struct options o;
	struct error_sink sink = { NULL, NULL, 0, 0, 400 * 400 };
	double worst_valid = 100.0, worst_wrong = 0.0;
	long cells = 0, cells_missed = 0;

	if (parse_options(argc, argv, &o) < 0) {
		fprintf(stderr, "usage: bench_availability [--rate HZ] [--site 51|42|25] [--part dlhc|agr] "
				"[--noise 1|2] [--calib tumble|planar] [--no-lag]\n");
		return 2;
	}
	sink.sample_deg = malloc(sink.cap * sizeof(double));
	sink.window_deg = malloc(sink.cap * sizeof(double));
	if (!sink.sample_deg || !sink.window_deg) {
		fprintf(stderr, "bench_availability: out of memory\n");
		return 1;
	}
	printf("bench_availability: clean data, default gates, the site's WMM reference; valid = %% of samples "
	       "after the first %.0f s published valid;\nwrong = %% published valid yet > %.0f deg from the "
	       "truth; noise = per-sample heading sd at rest, deg; lag at %.0f deg/s, ms\n",
	       BENCH_SETTLE_S, BENCH_WRONG_DEG, BENCH_LAG_RATE_DPS);
	printf("sys>2 = %% of 1-s windows whose mean error > %.0f deg; p95 = of the valid samples' |error|, p95_1s = of the "
	       "1-s means', deg; targets: valid >= 99 %% in every cell "
	       "(published-wrong <= 0.5 %%: bench_gates' bad out)\n\n", BENCH_WRONG_DEG);
	printf("%-6s %-4s %-3s %-6s %4s %-18s", "site", "part", "nx", "calib", "Hz", "fit");
	for (int sc = 0; sc < SC_COUNT; sc++)
		printf(" %7s", scenario_names[sc]);
	printf(" %7s %7s %6s %6s %6s %6s %7s  %s\n", "wrong", "sys>2", "p95", "p95_1s", "noise", "lag_ms", "heldok",
	       "most invalid");

	for (size_t si = 0; si < BENCH_FIELD_SITE_COUNT; si++)
		for (size_t pi = 0; pi < 2; pi++)
			for (size_t ni = 0; ni < 2; ni++)
				for (int planar = 0; planar < 2; planar++)
					for (size_t ri = 0; ri < 3; ri++) {
						struct cell c = { &bench_field_sites[si], parts[pi], noise[ni], planar, rates[ri] };
						struct calibration cal;
						struct tally all, t;
						char method[48], top[48];
						double noise_deg = NAN, lag_ms = NAN;

						if ((o.site >= 0 && (size_t)o.site != si) ||
						    (o.part >= 0 && o.part != (int)parts[pi]) ||
						    (o.noise_scale > 0.0 && o.noise_scale != noise[ni]) ||
						    (o.planar >= 0 && o.planar != planar) ||
						    (o.rate_hz > 0.0 && o.rate_hz != rates[ri]))
							continue;
						printf("%-6s %-4s %-3.0f %-6s %4.0f ", bench_field_sites[si].name,
						       parts[pi] == SIM_PART_LSM303AGR ? "AGR" : "DLHC", noise[ni],
						       planar ? "planar" : "tumble", rates[ri]);
						if (calibrate(&c, &cal, method, sizeof(method)) < 0) {
							printf("%-18s (no accepted calibration)\n", method);
							fflush(stdout);
							cells++;
							cells_missed++;
							continue;
						}
						printf("%-18s", method);
						memset(&all, 0, sizeof(all));
						sink.n_sample = sink.n_window = 0;
						for (int sc = 0; sc < SC_COUNT; sc++) {
							double v;

							run_scenario((enum scenario_id)sc, &c, &cal, &t, &sink);
							v = t.counted ? 100.0 * (double)t.valid / (double)t.counted : 0.0;
							printf(" %7.2f", v);
							if (v < worst_valid)
								worst_valid = v;
							cells_missed += v < 99.0;
							cells++;
							if (sc == SC_STATIC)
								noise_deg = t.noise_deg;
							all.counted += t.counted;
							all.valid += t.valid;
							all.wrong += t.wrong;
							all.windows += t.windows;
							all.windows_off += t.windows_off;
							all.held_right += t.held_right;
							for (unsigned b = 0; b < HEADING_REJECT_COUNT; b++)
								all.reject[b] += t.reject[b];
						}
						if (o.lag && !planar && noise[ni] == 1.0)
							lag_ms = 1000.0 * measure_lag_s(&c, &cal);
						top_reject(&all, top, sizeof(top));
						{
							double wrong = all.valid ? 100.0 * (double)all.wrong / (double)all.valid : 0.0;
							double off = all.windows ? 100.0 * (double)all.windows_off /
											   (double)all.windows : 0.0;

							if (off > worst_wrong)
								worst_wrong = off;
							long held = all.counted - all.valid;

							printf(" %7.2f %7.2f %6.2f %6.2f %6.2f %6.1f %7.1f  %s\n", wrong, off,
							       p95_of(sink.sample_deg, sink.n_sample),
							       p95_of(sink.window_deg, sink.n_window), noise_deg, lag_ms,
							       held ? 100.0 * (double)all.held_right / (double)held : 0.0, top);
						}
						fflush(stdout);
					}
	printf("\nworst valid %.2f %%, worst sys>2 %.2f %% of windows; %ld of %ld scenario cells below 99 %% valid\n",
	       worst_valid, worst_wrong, cells_missed, cells);
	free(sink.sample_deg);
	free(sink.window_deg);
	return 0;
}
