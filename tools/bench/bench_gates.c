/* bench_gates: how well the gates separate disturbed from clean samples on simulated
 * drive data (a table, not a test).
 *
 * For each scenario the simulator runs twice with the same seed: once with the
 * disturbance (disruptor pulses, linear acceleration, vibration) and once without. The
 * noise is keyed by seed and time, so both runs see identical noise, and the difference
 * of the two ungated tilt headings (same accel low-pass as the engine) is what the
 * disturbance alone does to the heading. A sample "needs catching" when that exceeds
 * 2 deg; it is "caught" when the engine marks it invalid. False rejections are invalid
 * samples in the clean run. Targets (issue 3): catch >= 99 %, false rejections <= 1 %.
 *
 * On top of the simulator the bench can put the robot on a tilted plane (a slope that
 * changes with time, the robot turning on it about its own z axis, as a wheeled robot
 * does) and add a linear acceleration fixed in the world (north-south or east-west) or
 * the centripetal acceleration of the drive's turns; both runs of a scenario get the
 * same slope, only the disturbed one the accelerations.
 *
 * A second table looks at the accelerometer low-pass alone: heading error against the
 * simulator's truth, ungated, for several corners. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/engine/heading_engine.h"
#include "headingd/sim/sim_world.h"
#include "headingd/engine/tilt.h"
#include "headingd/base/vec3.h"

#define BENCH_RATE_HZ 100.0
#define BENCH_DURATION_S 120.0
#define BENCH_THRESHOLD_DEG 2.0
#define BENCH_WORLD_ACCEL_HZ 0.5
#define BENCH_SAMPLES 12000L  /* BENCH_DURATION_S * BENCH_RATE_HZ */

enum slope { SLOPE_NONE, SLOPE_RAMPS };
enum world_accel { WA_NONE, WA_NORTH, WA_EAST, WA_CENTRIPETAL, WA_DRIVE };

struct scenario {
	const char *name;
	double drive_tilt_deg;
	double disruptor_ut[3];
	double disruptor_period_s, disruptor_duty;
	bool flag_disruptor;      /* the daemon knows (GPIO line) */
	double linear_accel_mps2; /* the simulator's (body frame, mostly fore-aft) */
	double vibration_mps2;
	enum slope slope;
	enum world_accel world_accel;
	double world_accel_mps2;  /* N/E: amplitude at 0.5 Hz; centripetal: speed, m/s;
	                           * drive: fore-aft amplitude at 0.5 Hz about 1 m/s, + centripetal */
	double mount_tilt_deg;    /* the board sits rolled by this much, uncorrected */
	double step_ut[3];        /* a field that appears at step_from_s (> 0) and stays, body frame */
	double step_from_s;
};

struct result {
	long samples, need, caught, clean_rejected, clean_total, over_rejected, undisturbed;
	long published_bad;       /* disturbed run: valid, yet > 2 deg from the clean twin */
	long samples_mid, published_bad_mid; /* the same from BENCH_MID_RUN_S on */
	double worst_missed_deg;
	long need_mid, caught_mid; /* from BENCH_MID_RUN_S on: past the first pulse (on from t = 0,
	                            * before anything was trusted) and the warm-up */
	double step_held_s;       /* a step: from its onset to the first valid heading after it */
};

#define BENCH_MID_RUN_S 2.0

/* Slope of the plane under the robot, radians, and its downhill azimuth: onto a 10 deg
 * ramp in 1 s at 20 s, off it at 50 s; up a 6 deg hill gently (over 20 s) from 70 s,
 * down from 100 s. The robot keeps turning all the while. */
static double slope_rad(enum slope sl, double t_s, double *azimuth_rad)
{
	double s = 0.0;

	*azimuth_rad = 30.0 * RAD_PER_DEG;
	if (sl != SLOPE_RAMPS)
		return 0.0;
	if (t_s >= 20.0 && t_s < 50.0)
		s = 10.0 * fmin(1.0, t_s - 20.0);
	else if (t_s >= 50.0 && t_s < 51.0)
		s = 10.0 * (51.0 - t_s);
	else if (t_s >= 70.0 && t_s < 100.0)
		s = 6.0 * fmin(1.0, (t_s - 70.0) / 20.0);
	else if (t_s >= 100.0 && t_s < 120.0)
		s = 6.0 * fmax(0.0, 1.0 - (t_s - 100.0) / 20.0);
	return s * RAD_PER_DEG;
}

/* NED vector -> FLU body vector for the simulator's pose tilted by the slope. */
static void to_body(const double r_sim[3][3], const double slope[3][3], const double v_ned[3], double out[3])
{
	double w[3], frd[3];

	mat3_mul_vec_transposed(slope, v_ned, w);
	mat3_mul_vec_transposed(r_sim, w, frd);
	out[0] = frd[0];
	out[1] = -frd[1];
	out[2] = -frd[2];
}

/* The simulator's world, then the slope and the world-fixed accelerations. */
/* The robot's yaw rate, counterclockwise seen from above (motion.h), deg/s: the simulated
 * drive's heading is clockwise. */
static double yaw_rate_ccw_dps(const struct sim_params *p, double t_s)
{
	struct sim_world_state w0, w1;

	sim_world_at(p, t_s - 0.005, &w0);
	sim_world_at(p, t_s + 0.005, &w1);
	return -angle_diff_deg(w1.heading_deg, w0.heading_deg) / 0.01;
}

/* Speed along body x: the clean twin turns on the spot; the centripetal scenario drives at
 * world_accel_mps2 m/s; the driving one at 1 m/s + the integral of A sin(w t). */
static double drive_speed_mps(const struct scenario *sc, bool disturbed, double t_s)
{
	double w = 2.0 * M_PI * BENCH_WORLD_ACCEL_HZ;

	if (!disturbed)
		return 0.0;
	if (sc->world_accel == WA_CENTRIPETAL)
		return sc->world_accel_mps2;
	if (sc->world_accel == WA_DRIVE)
		return 1.0 + sc->world_accel_mps2 / w * (1.0 - cos(w * t_s));
	return 0.0;
}

static void world_at(const struct sim_params *p, const struct scenario *sc, bool disturbed, double t_s,
		     struct sim_world_state *w)
{
	static const double rest_ned[3] = { 0.0, 0.0, -STANDARD_GRAVITY_MPS2 };
	double r_sim[3][3], a[3][3], b[3][3], bt[3][3], slope[3][3], az, s, extra[3] = { 0, 0, 0 };
	double accel_rest[3], mag_clean[3], f_ned[3] = { 0, 0, 0 };

	sim_world_at(p, t_s, w);
	s = slope_rad(sc->slope, t_s, &az);
	mat3_from_euler_zyx(w->roll_deg * RAD_PER_DEG, w->pitch_deg * RAD_PER_DEG,
			    w->geo_heading_deg * RAD_PER_DEG, r_sim);
	/* slope = Rz(az) Ry(s) Rz(az)^T: the plane tilted about the horizontal axis across az */
	mat3_from_euler_zyx(0.0, s, az, a);
	mat3_from_euler_zyx(0.0, 0.0, az, b);
	mat3_transpose(b, bt);
	mat3_mul(a, bt, slope);

	if (disturbed && sc->world_accel == WA_NORTH)
		f_ned[0] = sc->world_accel_mps2 * sin(2.0 * M_PI * BENCH_WORLD_ACCEL_HZ * t_s);
	if (disturbed && sc->world_accel == WA_EAST)
		f_ned[1] = sc->world_accel_mps2 * sin(2.0 * M_PI * BENCH_WORLD_ACCEL_HZ * t_s);
	to_body(r_sim, slope, rest_ned, accel_rest);
	to_body(r_sim, slope, p->earth_field_ned_ut, mag_clean);
	to_body(r_sim, slope, f_ned, extra);
	if (disturbed && (sc->world_accel == WA_CENTRIPETAL || sc->world_accel == WA_DRIVE)) {
		/* v * yaw rate toward the inside of the turn (body right for a right turn), and
		 * driving, the change of speed along body x */
		extra[1] += drive_speed_mps(sc, true, t_s) * yaw_rate_ccw_dps(p, t_s) * RAD_PER_DEG;
		if (sc->world_accel == WA_DRIVE)
			extra[0] += sc->world_accel_mps2 * sin(2.0 * M_PI * BENCH_WORLD_ACCEL_HZ * t_s);
	}
	for (int i = 0; i < 3; i++) {
		w->accel_mps2[i] += accel_rest[i] - w->accel_clean_mps2[i] + extra[i];
		w->mag_ut[i] += mag_clean[i] - w->mag_clean_ut[i];
		w->accel_clean_mps2[i] = accel_rest[i];
		w->mag_clean_ut[i] = mag_clean[i];
	}
	if (disturbed && sc->step_from_s > 0.0 && t_s >= sc->step_from_s)
		for (int i = 0; i < 3; i++)
			w->mag_ut[i] += sc->step_ut[i];
	if (sc->mount_tilt_deg != 0.0) {
		/* the sensor rolled against the robot: its z is not the yaw axis */
		double m[3][3], v[3];

		mat3_from_euler_zyx(sc->mount_tilt_deg * RAD_PER_DEG, 0.0, 0.0, m);
		mat3_mul_vec_transposed(m, w->accel_mps2, v);
		memcpy(w->accel_mps2, v, sizeof(v));
		mat3_mul_vec_transposed(m, w->mag_ut, v);
		memcpy(w->mag_ut, v, sizeof(v));
		mat3_mul_vec_transposed(m, w->accel_clean_mps2, v);
		memcpy(w->accel_clean_mps2, v, sizeof(v));
		mat3_mul_vec_transposed(m, w->mag_clean_ut, v);
		memcpy(w->mag_clean_ut, v, sizeof(v));
	}
}

static void sample_from_world(const struct sim_world_state *w, struct sample *s)
{
	memset(s, 0, sizeof(*s));
	s->t_s = w->t_s;
	s->has_accel = s->has_mag = true;
	memcpy(s->accel_mps2, w->accel_mps2, sizeof(s->accel_mps2));
	memcpy(s->mag_ut, w->mag_ut, sizeof(s->mag_ut));
}

/* A site and a noise level; NULL = the simulator's defaults (49 uT / 66 deg, 0.3 uT). */
struct bench_site {
	const char *name;
	double field_ut, inclination_deg, mag_noise_ut;
};

static void sim_for_site(const struct scenario *sc, bool disturbed, const struct bench_site *site,
			 struct sim_params *p)
{
	sim_params_defaults(p);
	if (site) {
		p->earth_field_ned_ut[0] = site->field_ut * cos(site->inclination_deg * RAD_PER_DEG);
		p->earth_field_ned_ut[1] = 0.0;
		p->earth_field_ned_ut[2] = site->field_ut * sin(site->inclination_deg * RAD_PER_DEG);
		p->mag_noise_ut = site->mag_noise_ut;
	}
	p->motion = SIM_MOTION_DRIVE;
	p->seed = 7;
	p->drive_tilt_deg = sc->drive_tilt_deg;
	if (!disturbed)
		return;
	memcpy(p->disruptor_ut, sc->disruptor_ut, sizeof(p->disruptor_ut));
	p->disruptor_period_s = sc->disruptor_period_s;
	p->disruptor_duty = sc->disruptor_duty;
	p->linear_accel_mps2 = sc->linear_accel_mps2;
	p->vibration_mps2 = sc->vibration_mps2;
}

static void sim_for(const struct scenario *sc, bool disturbed, struct sim_params *p)
{
	sim_for_site(sc, disturbed, NULL, p);
}

static void reference_for(const struct sim_params *p, struct heading_reference *ref)
{
	memset(ref, 0, sizeof(*ref));
	ref->has_location = true;
	ref->total_field_ut = vec3_norm(p->earth_field_ned_ut);
	ref->inclination_deg = atan2(p->earth_field_ned_ut[2], hypot(p->earth_field_ned_ut[0],
								    p->earth_field_ned_ut[1])) * DEG_PER_RAD;
}

/* The robot's odometry: reports at hz (0 = none) whose yaw rate is the truth times (1 + scale),
 * plus bias_dps, plus white noise of noise_dps (1 sigma per report). */
struct odometry {
	double hz, scale, bias_dps, noise_dps;
};

/* A standard normal deviate from a fixed sequence (xorshift64, Box-Muller): the same in both runs. */
static double odometry_gauss(uint64_t *state)
{
	double u[2];

	for (int i = 0; i < 2; i++) {
		*state ^= *state << 13;
		*state ^= *state >> 7;
		*state ^= *state << 17;
		u[i] = ((double)(*state >> 11) + 0.5) / 9007199254740992.0;
	}
	return sqrt(-2.0 * log(u[0])) * cos(2.0 * M_PI * u[1]);
}

/* odo: the robot reports its speed and yaw rate (motion.h), in both runs (the clean twin's
 * speed is 0: it turns on the spot); NULL or hz 0: no odometry. */
static void run_at(const struct scenario *sc, const struct bench_site *site, const struct heading_engine_config *cfg,
		   const struct odometry *odo, struct result *r)
{
	double next_report_s = 0.0, odometry_hz = odo ? odo->hz : 0.0;
	uint64_t odometry_rng = 0x2545F4914F6CDD1Dull;
	struct sim_params dist, clean;
	struct heading_reference ref;
	struct heading_engine e_dist, e_clean;
	struct heading_filter_lowpass lp_dist, lp_clean;
	long n = (long)(BENCH_DURATION_S * BENCH_RATE_HZ);

	memset(r, 0, sizeof(*r));
	r->step_held_s = NAN;
	sim_for_site(sc, false, site, &clean);
	sim_for_site(sc, true, site, &dist);
	reference_for(&clean, &ref);
	heading_engine_init(&e_dist, cfg, NULL, &ref);
	heading_engine_init(&e_clean, cfg, NULL, &ref);
	heading_filter_lowpass_reset(&lp_dist);
	heading_filter_lowpass_reset(&lp_clean);

	for (long i = 0; i < n; i++) {
		double t = i / BENCH_RATE_HZ, a_d[3], a_c[3];
		struct sim_world_state wd, wc;
		struct sample sd, scl;
		struct heading_output od, oc;
		struct tilt_solution td, tc;
		double effect;
		bool bad;

		world_at(&dist, sc, true, t, &wd);
		world_at(&clean, sc, false, t, &wc);
		if (odometry_hz > 0.0 && t + 1e-9 >= next_report_s) {
			double yaw = yaw_rate_ccw_dps(&dist, t) * (1.0 + odo->scale) + odo->bias_dps +
				     odo->noise_dps * odometry_gauss(&odometry_rng);

			heading_engine_set_motion(&e_dist, &(struct motion_input){ t, drive_speed_mps(sc, true, t), yaw, t });
			heading_engine_set_motion(&e_clean, &(struct motion_input){ t, drive_speed_mps(sc, false, t), yaw, t });
			next_report_s += 1.0 / odometry_hz;
		}
		sample_from_world(&wd, &sd);
		sample_from_world(&wc, &scl);
		heading_engine_step(&e_dist, &sd, sc->flag_disruptor && wd.disruptor_on, &od);
		heading_engine_step(&e_clean, &scl, false, &oc);
		if (sc->step_from_s > 0.0 && t >= sc->step_from_s && od.valid && isnan(r->step_held_s))
			r->step_held_s = t - sc->step_from_s;

		/* what the disturbance does to the (ungated) heading the engine would compute */
		heading_filter_lowpass_step(&lp_dist, cfg->accel_lowpass_hz, 1.0, t, wd.accel_mps2, a_d);
		heading_filter_lowpass_step(&lp_clean, cfg->accel_lowpass_hz, 1.0, t, wc.accel_mps2, a_c);
		if (tilt_compensate(wd.mag_ut, a_d, &td) != 0 || tilt_compensate(wc.mag_ut, a_c, &tc) != 0)
			continue;
		effect = fabs(angle_diff_deg(td.heading_deg, tc.heading_deg));

		r->samples++;
		bad = od.valid && fabs(angle_diff_deg(od.heading_mag_deg, tc.heading_deg)) > BENCH_THRESHOLD_DEG;
		r->published_bad += bad;
		r->samples_mid += t >= BENCH_MID_RUN_S;
		r->published_bad_mid += bad && t >= BENCH_MID_RUN_S;
		r->clean_total++;
		r->clean_rejected += !oc.valid;
		if (effect > BENCH_THRESHOLD_DEG) {
			r->need++;
			r->need_mid += t >= BENCH_MID_RUN_S;
			r->caught_mid += t >= BENCH_MID_RUN_S && !od.valid;
			if (!od.valid)
				r->caught++;
			else if (effect > r->worst_missed_deg)
				r->worst_missed_deg = effect;
		} else {
			r->undisturbed++;
			r->over_rejected += !od.valid;
		}
	}
}

static void run(const struct scenario *sc, const struct heading_engine_config *cfg, double odometry_hz,
		struct result *r)
{
	const struct odometry odo = { odometry_hz, 0.0, 0.0, 0.0 };

	run_at(sc, NULL, cfg, &odo, r);
}

static void format_share(char *buf, size_t len, long part, long whole)
{
	if (whole)
		snprintf(buf, len, "%6.2f %%", 100.0 * (double)part / (double)whole);
	else
		snprintf(buf, len, "%8s", "-");
}

static void print_row(const char *config, const struct scenario *sc, const struct result *r)
{
	char caught[32], mid[32];

	format_share(caught, sizeof(caught), r->caught, r->need);
	format_share(mid, sizeof(mid), r->caught_mid, r->need_mid);
	printf("%-12s %-40s %7ld %s %s %10.1f %8.2f %% %9.2f %% %8.2f %% %8.2f %%\n", config, sc->name, r->need, caught,
	       mid, r->worst_missed_deg, 100.0 * (double)r->clean_rejected / (double)r->clean_total,
	       r->undisturbed ? 100.0 * (double)r->over_rejected / (double)r->undisturbed : 0.0,
	       100.0 * (double)r->published_bad / (double)r->samples,
	       r->samples_mid ? 100.0 * (double)r->published_bad_mid / (double)r->samples_mid : 0.0);
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* The low-pass alone: ungated heading error against the truth. */
static void lowpass_row(const struct scenario *sc, double corner_hz)
{
	static double err[BENCH_SAMPLES];
	struct sim_params p;
	struct heading_filter_lowpass lp;
	long n = (long)(BENCH_DURATION_S * BENCH_RATE_HZ), m = 0, over = 0;
	double sq = 0.0;

	sim_for(sc, true, &p);
	heading_filter_lowpass_reset(&lp);
	for (long i = 0; i < n; i++) {
		double t = i / BENCH_RATE_HZ, a[3];
		struct sim_world_state w;
		struct tilt_solution ts;

		world_at(&p, sc, true, t, &w);
		heading_filter_lowpass_step(&lp, corner_hz, 1.0, t, w.accel_mps2, a);
		if (t < 5.0 || tilt_compensate(w.mag_ut, a, &ts) != 0)
			continue;
		/* truth of the tilted plane: the heading of the clean vectors */
		struct tilt_solution truth;
		if (tilt_compensate(w.mag_clean_ut, w.accel_clean_mps2, &truth) != 0)
			continue;
		err[m] = fabs(angle_diff_deg(ts.heading_deg, truth.heading_deg));
		sq += err[m] * err[m];
		over += err[m] > BENCH_THRESHOLD_DEG;
		m++;
	}
	qsort(err, (size_t)m, sizeof(err[0]), compare_double);
	printf("%-40s %6.1f Hz %8.2f %8.2f %8.2f %8.2f %%\n", sc->name, corner_hz, sqrt(sq / (double)m),
	       err[(long)(0.95 * (double)(m - 1))], err[m - 1], 100.0 * (double)over / (double)m);
}

int main(void)
{
	static const struct scenario scenarios[] = {
		{"clean drive, tilt 0.5", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"clean drive, tilt 1", 1.0, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"clean drive, tilt 2", 2.0, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"clean drive, tilt 5 (sim default)", 5.0, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"clean drive 0.5 over ramps and hills", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_RAMPS, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"disruptor 20 uT pulses, flagged", 0.5, {12.0, -14.0, 8.0}, 5.0, 0.2, true, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"disruptor 20 uT pulses, unflagged", 0.5, {12.0, -14.0, 8.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"disruptor 5 uT pulses, unflagged", 0.5, {3.0, -3.5, 2.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"body accel 0.5 m/s^2 (sim, 0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0.5, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"body accel 2 m/s^2 (sim, 0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 2.0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"N-S accel 0.5 m/s^2 (0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NORTH, 0.5, 0, {0, 0, 0}, 0},
		{"E-W accel 0.5 m/s^2 (0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_EAST, 0.5, 0, {0, 0, 0}, 0},
		{"N-S accel 2 m/s^2 (0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NORTH, 2.0, 0, {0, 0, 0}, 0},
		{"E-W accel 2 m/s^2 (0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_EAST, 2.0, 0, {0, 0, 0}, 0},
		{"E-W accel 0.5 m/s^2 on ramps and hills", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_RAMPS, WA_EAST, 0.5, 0, {0, 0, 0}, 0},
		{"centripetal, 1 m/s in the drive's turns", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_CENTRIPETAL, 1.0, 0, {0, 0, 0}, 0},
		{"driving: 1 m/s +- 0.5 m/s^2 (0.5 Hz), turns", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_DRIVE, 0.5, 0, {0, 0, 0}, 0},
		{"driving as above, on ramps and hills", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_RAMPS, WA_DRIVE, 0.5, 0, {0, 0, 0}, 0},
		{"clean drive 0.5, board rolled 1 deg", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 1.0, {0, 0, 0}, 0},
		{"vibration 2 m/s^2 (25 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 2.0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		{"mixed: flagged pulses + 2 m/s^2 + vib", 0.5, {12.0, -14.0, 8.0}, 5.0, 0.2, true, 2.0, 1.0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
		/* the noise estimate inflated: vibration tilts the apparent vertical, so the dip
		 * (and the heading) scatter far more than the magnetometer's noise */
		{"5 uT pulses + vibration 2 m/s^2 (25 Hz)", 0.5, {3.0, -3.5, 2.0}, 5.0, 0.2, false, 0, 2.0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
	};
	const size_t n_sc = sizeof(scenarios) / sizeof(scenarios[0]);
	struct heading_engine_config cfgs[10];
	const char *names[10] = { "default", "default+tilt", "tight", "tight+tilt", "tight+t 1Hz", "default+odo",
				  "def+tilt+odo", "fixed (old)", "no ceiling", "no warm-up" };
	/* odometry: the robot's speed and yaw rate at 50 Hz ([motion] channel) */
	const double odometry_hz[10] = { 0, 0, 0, 0, 0, 50.0, 50.0, 0, 0, 0 };

	heading_engine_config_defaults(&cfgs[0]);
	cfgs[1] = cfgs[0];
	cfgs[1].gates.tilt_enabled = true;
	cfgs[2] = cfgs[0];
	/* a ground robot: |a| noise after the low-pass is ~0.01 m/s^2, so 0.1 is still 10 sigma */
	cfgs[2].gates.gravity_tolerance_mps2 = 0.1;
	cfgs[2].gates.field_tolerance_pct = 5.0;
	cfgs[2].gates.dip_tolerance_deg = 2.0;
	cfgs[3] = cfgs[2];
	cfgs[3].gates.tilt_enabled = true;
	cfgs[4] = cfgs[3];
	cfgs[4].accel_lowpass_hz = 1.0;
	cfgs[5] = cfgs[0];
	cfgs[6] = cfgs[1];
	/* the gates before issue 12: fixed tolerances, a full hold-off after any firing */
	cfgs[7] = cfgs[0];
	cfgs[7].gates.noise_sigmas = 0.0;
	cfgs[7].gates.holdoff_floor_s = cfgs[7].gates.holdoff_s;
	cfgs[7].gates.noise_max_factor = 0.0;
	cfgs[7].gates.warmup_heading_tolerance_deg = 0.0;
	cfgs[7].gates.shift_sigmas = 0.0;
	cfgs[7].gates.jump_hold_s = 0.0;
	/* default without the ceiling on the noise-aware tolerances, and without the warm-up gate */
	cfgs[8] = cfgs[0];
	cfgs[8].gates.noise_max_factor = 0.0;
	cfgs[9] = cfgs[0];
	cfgs[9].gates.warmup_heading_tolerance_deg = 0.0;

	printf("bench_gates: simulated drive, %.0f s at %.0f Hz, noise 0.3 uT / 0.02 m/s^2, threshold %.1f deg\n",
	       BENCH_DURATION_S, BENCH_RATE_HZ, BENCH_THRESHOLD_DEG);
	printf("default = field 15 %%, dip 5 deg, gravity 0.6 m/s^2, local field 4 %% and dip 2 deg (20 s averages); "
	       "tight = field 5 %%, dip 2 deg, gravity 0.1 m/s^2\n");
	printf("+tilt = tilt gate on (%.1f deg of heading, %.0f s); 1Hz = accel low-pass 1 Hz instead of 5 Hz\n",
	       cfgs[1].gates.tilt_heading_tolerance_deg, cfgs[1].gates.tilt_time_constant_s);
	printf("+odo = the robot's odometry (speed, yaw rate) at 50 Hz taken out of the accelerometer ([motion])\n");
	printf("fixed (old) = default without the noise-aware tolerances, the shift detector and the jump hold, and with a "
	       "full hold-off after any firing\n");
	printf("no ceiling = default with noise_max_factor 0; no warm-up = default with warmup_heading_tolerance_deg 0\n");
	printf("tilt N = the drive's own pitch/roll amplitude, degrees (0.5 unless named)\n");
	printf("targets: caught >= 99 %% of samples moved > 2 deg, false rejections (clean twin run) <= 1 %%\n\n");
	printf("%-12s %-40s %7s %8s %8s %10s %10s %11s %10s %10s\n", "config", "scenario", ">2deg", "caught", "mid-run",
	       "worst miss", "false rej", "over-rej", "bad out", "bad mid");
	for (int c = 0; c < 10; c++) {
		for (size_t i = 0; i < n_sc; i++) {
			struct result r;

			run(&scenarios[i], &cfgs[c], odometry_hz[c], &r);
			print_row(names[c], &scenarios[i], &r);
		}
		printf("\n");
	}
	printf("over-rej: disturbed-run samples rejected although the disturbance moved them <= 2 deg "
	       "(includes the hold-off after each event).\n");
	printf("bad out: disturbed-run samples published valid yet > 2 deg from the clean twin: what a user "
	       "would get wrong (with odometry the moved samples are corrected, not caught); bad mid: the same "
	       "from %.0f s on (the pulses are on from t = 0, before any heading was trusted).\n\n", BENCH_MID_RUN_S);

	/* The magnetic disturbances across sites and noise: the same scenarios, default gates. */
	{
		static const struct bench_site sites[] = {
			{ "51/66 0.3", 51.0, 66.0, 0.3 }, { "51/66 0.6", 51.0, 66.0, 0.6 },
			{ "42/-13 0.3", 42.0, -13.0, 0.3 }, { "42/-13 0.6", 42.0, -13.0, 0.6 },
			{ "25/-65 0.3", 25.0, -65.0, 0.3 }, { "25/-65 0.6", 25.0, -65.0, 0.6 },
		};
		static const struct scenario across[] = {
			{"clean drive, tilt 0.5", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"disruptor 5 uT pulses, unflagged", 0.5, {3.0, -3.5, 2.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"5 uT pulses horizontal (body y)", 0.5, {0.0, 5.0, 0.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"disruptor 20 uT pulses, unflagged", 0.5, {12.0, -14.0, 8.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"E-W accel 0.5 m/s^2 (0.5 Hz)", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_EAST, 0.5, 0, {0, 0, 0}, 0},
			{"driving: 1 m/s +- 0.5 m/s^2 (0.5 Hz), turns", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_DRIVE, 0.5, 0, {0, 0, 0}, 0},
		};
		/* none; exact at 50 Hz; 50 Hz with 1 deg/s of bias, 1 deg/s of noise and 3 % of scale error */
		static const struct odometry odos[] = { { 0, 0, 0, 0 }, { 50.0, 0, 0, 0 }, { 50.0, 0.03, 1.0, 1.0 } };
		static const char *const odo_names[] = { "no odometry", "odometry exact (50 Hz)",
							 "odometry 1 deg/s bias + 1 deg/s noise + 3 % scale (50 Hz)" };

		for (size_t o = 0; o < sizeof(odos) / sizeof(odos[0]); o++) {
			printf("magnetic disturbances across sites (field uT / inclination deg, mag noise uT per axis), "
			       "default gates, %s\n", odo_names[o]);
			printf("%-12s %-40s %7s %8s %8s %10s %10s %11s %10s %10s\n", "site noise", "scenario", ">2deg", "caught",
			       "mid-run", "worst miss", "false rej", "over-rej", "bad out", "bad mid");
			for (size_t k = 0; k < sizeof(sites) / sizeof(sites[0]); k++) {
				for (size_t i = 0; i < sizeof(across) / sizeof(across[0]); i++) {
					struct result r;

					run_at(&across[i], &sites[k], &cfgs[0], &odos[o], &r);
					print_row(sites[k].name, &across[i], &r);
				}
			}
			printf("\n");
		}
	}

	/* The yaw gate's hold: how long a disturbance across the field that comes to stay is held,
	 * and what the hold costs on the pulses, for several [motion] yaw_hold_s. */
	{
		static const struct bench_site sites[] = {
			{ "51/66 0.6", 51.0, 66.0, 0.6 }, { "42/-13 0.3", 42.0, -13.0, 0.3 }, { "25/-65 0.6", 25.0, -65.0, 0.6 },
		};
		static const struct scenario held[] = {
			{"5 uT pulses horizontal (body y)", 0.5, {0.0, 5.0, 0.0}, 5.0, 0.2, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"5 uT horizontal, 3 s in 10 s", 0.5, {0.0, 5.0, 0.0}, 10.0, 0.3, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0, {0, 0, 0}, 0},
			{"5 uT step across (body y) at 10 s, stays", 0.5, {0, 0, 0}, 0, 0, false, 0, 0, SLOPE_NONE, WA_NONE, 0, 0,
			 {0.0, 5.0, 0.0}, 10.0},
		};
		static const double holds_s[] = { 0.5, 1.0, 2.0, 4.0 };
		const struct odometry none = { 0, 0, 0, 0 }, noisy = { 50.0, 0.03, 1.0, 1.0 };

		printf("the yaw gate's hold (yaw_hold_s), odometry with 1 deg/s bias + 1 deg/s noise + 3 %% scale; "
		       "held: from the step's onset to the first valid heading\n");
		printf("%-6s %-12s %-40s %7s %8s %8s %11s %10s %8s\n", "hold", "site noise", "scenario", ">2deg", "caught",
		       "mid-run", "over-rej", "bad out", "held");
		for (size_t k = 0; k < sizeof(sites) / sizeof(sites[0]); k++) {
			for (size_t i = 0; i < sizeof(held) / sizeof(held[0]); i++) {
				for (size_t h = 0; h <= sizeof(holds_s) / sizeof(holds_s[0]); h++) {
					struct heading_engine_config cfg = cfgs[0];
					struct result r;
					char hold[16], caught[32], mid[32];

					/* the step: the local gates see it as the robot turns, whatever the hold */
					if (held[i].step_from_s > 0.0 && h < sizeof(holds_s) / sizeof(holds_s[0]) &&
					    holds_s[h] != cfgs[0].yaw_gate.hold_s)
						continue;
					if (h < sizeof(holds_s) / sizeof(holds_s[0])) {
						cfg.yaw_gate.hold_s = holds_s[h];
						snprintf(hold, sizeof(hold), "%.1f s", holds_s[h]);
					} else {
						snprintf(hold, sizeof(hold), "no odo");
					}
					run_at(&held[i], &sites[k], &cfg, h < sizeof(holds_s) / sizeof(holds_s[0]) ? &noisy : &none,
					       &r);
					format_share(caught, sizeof(caught), r.caught, r.need);
					format_share(mid, sizeof(mid), r.caught_mid, r.need_mid);
					printf("%-6s %-12s %-40s %7ld %s %s %9.2f %% %8.2f %% %6.2f s\n", hold, sites[k].name,
					       held[i].name, r.need, caught, mid,
					       r.undisturbed ? 100.0 * (double)r.over_rejected / (double)r.undisturbed : 0.0,
					       100.0 * (double)r.published_bad / (double)r.samples, r.step_held_s);
				}
			}
		}
		printf("\n");
	}

	printf("accel low-pass alone (no gates): heading error vs truth, deg, from 5 s on\n");
	printf("%-40s %9s %8s %8s %8s %9s\n", "scenario", "corner", "rms", "p95", "max", ">2deg");
	{
		static const double corners[] = { 5.0, 2.0, 1.0, 0.5, 0.2 };
		static const size_t pick[] = { 0, 3, 4, 9, 11 };  /* rows of scenarios[] */

		for (size_t k = 0; k < sizeof(pick) / sizeof(pick[0]); k++)
			for (size_t j = 0; j < sizeof(corners) / sizeof(corners[0]); j++)
				lowpass_row(&scenarios[pick[k]], corners[j]);
	}
	return 0;
}
