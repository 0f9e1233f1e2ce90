/* bench_hard_iron: what hard-iron tracking (engine/hard_iron_tracker.h) does against the
 * simulator's truth (a table, not a test; issue 15 item 4(a), 4(b)).
 *
 * The world is sim_world's: the drive (turns up to ~30 deg/s, tilts up to 0.5 deg: driving
 * level) at three sites (51 uT/66 deg, 42 uT/-13 deg, 25 uT/-65 deg), datasheet noise
 * (0.3 uT, 0.02 m/s^2) and twice that, at 50, 100 and 400 Hz. The board's calibration is
 * exact when the run starts (identity, the site's field and dip as its references), the
 * engine has the default configuration and the site's reference, once with tracking off
 * (today) and once on. Scenarios:
 *
 *   step     at 120 s the hard iron steps by 5 uT (a payload added), the run ends at 300 s
 *   magnet   at 120 s a 20 uT field passes for 2 s (a magnet carried by), ends at 300 s
 *   visit    the step's 5 uT for 10 s only (iron the robot drives past), ends at 300 s
 *   warmup   the LSM303AGR without its temperature compensation: its offset moves by
 *            agr_uncomp_tempco_ut_per_c (0.1 uT/C here, on each axis, as sim_lsm303_regs
 *            adds it) while the board warms by 20 C from 60 s on (exponentially, 150 s),
 *            to 600 s
 *   residual no event, but a calibration that is not exact: 2 % of soft iron and 0.5 deg of
 *            misalignment it does not know of (what a real fit leaves, bench_calibration),
 *            600 s: what tracking must not "correct"
 *   residual5 the same with 5 % of soft iron (a poor fit): what the start-up detector (it judges
 *            against one level for all headings until a fit has decided) mistakes for a step
 *   early    the step 10 s after the start, before the heading sectors have baselines, to 300 s
 *   boot     the step there from the first sample (the calibration 5 uT off at power-on)
 *
 * Columns: pre: mean |error| of the valid samples in the 30 s before the event (before the
 * step; for warmup the first 60 s); err: mean |error| in the last 30 s; worst: the largest
 * difference between a published heading and its clean twin's (the same world and noise
 * without the event, tilt-compensated with the engine's accel low-pass, ungated: what the
 * event does, without the noise every heading has), after the event (when tracking, after
 * the step is detected: "det" is that delay, s); >2: share of those published samples more
 * than 2 deg from their twin; back: seconds after the event until every later 5-s window's
 * mean |error| is within 0.5 deg of pre ("-" never); valid: share of samples after the event
 * published valid; dUT: |applied correction - true offset change| at the end, uT; det, acc:
 * steps seen, corrections accepted; state: the tracker's at the end; us: CPU per sample in
 * heading_engine_step (off - on is the tracker's cost); dec: seconds from the event to the first
 * correction accepted; t180: seconds from the event until the true heading has covered 180 deg
 * (6 of 12 sectors of 30 deg); clean: the same engine (tracking as the row says) on the clean
 * twin, its share published valid after the event (what tracking costs when nothing happened).
 *
 * usage: bench_hard_iron [--rate HZ] [--site 51|42|25] [--noise 1|2] [--scenario NAME] */
#include <math.h>
#include <stdio.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>

#include "bench_sites.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"

#define EVENT_S 120.0
#define WINDOW_S 5.0
#define BACK_DEG 0.5
#define TEMPCO_UT_PER_C 0.1
#define WARMUP_C 20.0
#define WARMUP_TAU_S 150.0
#define WARMUP_START_S 60.0
/* "early": the step 10 s after start, before the heading sectors have baselines (a payload
 * added while the robot was off looks the same) */
#define EARLY_S 10.0
/* "boot": the step there from the first sample (the calibration wrong by 5 uT at power-on);
 * its "event" is 2 s in, the first moment the tracker could judge */
#define BOOT_S 2.0

enum scenario { SC_STEP, SC_MAGNET, SC_VISIT, SC_WARMUP, SC_RESIDUAL, SC_EARLY, SC_BOOT, SC_RESIDUAL5, SC_COUNT };
static const char *const scenario_names[SC_COUNT] = { "step",  "magnet", "visit", "warmup",
						      "residual", "early", "boot",  "residual5" };
static const double scenario_end_s[SC_COUNT] = { 300.0, 300.0, 300.0, 600.0, 600.0, 300.0, 300.0, 600.0 };


struct result {
	double engine_us;         /* CPU per sample in heading_engine_step */
	double pre_deg, end_deg, worst_deg, over2, back_s, detect_s, valid, offset_error_ut;
	double decide_s;          /* from the event to the first correction accepted */
	double turn180_s;         /* from the event until the true heading has covered 180 deg */
	double clean_valid;       /* the same engine on the clean twin: its share published */
	unsigned long detections, accepted;
	const char *state;
};

/* The offset change the world has at t (what the tracker should learn). */
static void offset_change_at(enum scenario sc, double t_s, double out_ut[3])
{
	/* 5 uT, mostly horizontal: the worst for the heading */
	static const double step_dir[3] = { 0.6, -0.7, 0.3 };
	double k;

	memset(out_ut, 0, 3 * sizeof(double));
	if ((sc == SC_STEP && t_s >= EVENT_S) || (sc == SC_EARLY && t_s >= EARLY_S) ||
	    sc == SC_BOOT || (sc == SC_VISIT && t_s >= EVENT_S && t_s < EVENT_S + 10.0)) {
		k = 5.0 / vec3_norm(step_dir);
		vec3_scale(step_dir, k, out_ut);
	} else if (sc == SC_WARMUP && t_s >= WARMUP_START_S) {
		k = TEMPCO_UT_PER_C * WARMUP_C * (1.0 - exp(-(t_s - WARMUP_START_S) / WARMUP_TAU_S));
		out_ut[0] = out_ut[1] = out_ut[2] = k;
	}
}

/* clean: the twin without the event */
static void world_at(enum scenario sc, bool clean, const struct sim_params *base, double t_s,
		     struct sim_world_state *w)
{
	static const double magnet_dir[3] = { 0.5, 0.4, -0.77 };
	struct sim_params p = *base;
	double change[3];

	if (clean) {
		sim_world_at(&p, t_s, w);
		return;
	}
	offset_change_at(sc, t_s, change);
	vec3_add(p.hard_iron_ut, change, p.hard_iron_ut);
	if (sc == SC_MAGNET && t_s >= EVENT_S && t_s < EVENT_S + 2.0)
		for (int i = 0; i < 3; i++)
			p.hard_iron_ut[i] += 20.0 * magnet_dir[i] / vec3_norm(magnet_dir);
	sim_world_at(&p, t_s, w);
}

static void run(enum scenario sc, const struct bench_field_site *site, double noise, double rate_hz, bool tracking,
		struct result *r)
{
	struct heading_engine_config cfg;
	struct heading_engine engine, clean_engine;
	struct heading_reference ref;
	struct calibration cal;
	struct sim_params p;
	double inc = site->inclination_deg * RAD_PER_DEG, end_s = scenario_end_s[sc];
	double event_s = sc == SC_WARMUP || sc == SC_RESIDUAL || sc == SC_RESIDUAL5 ? WARMUP_START_S
			 : sc == SC_EARLY		     ? EARLY_S
			 : sc == SC_BOOT		     ? BOOT_S
							     : EVENT_S;
	unsigned turned = 0;
	long clean_valid = 0;
	double pre_from_s = fmax(event_s - 30.0, 2.0);
	double pre_sum = 0.0, end_sum = 0.0, win_sum = 0.0, win_end = event_s + WINDOW_S, last_bad_win = event_s;
	struct heading_filter_lowpass twin_lowpass;
	long judged = 0, judged_over = 0;
	long pre_n = 0, end_n = 0, win_n = 0, win_all = 0, after_n = 0, after_valid = 0;
	long n = (long)llround(end_s * rate_hz);
	double detected_s = NAN, applied[3], change[3], d[3], engine_s = 0.0;

	memset(r, 0, sizeof(*r));
	sim_params_defaults(&p);
	p.motion = SIM_MOTION_DRIVE;
	p.drive_tilt_deg = 0.5;
	p.seed = 23;
	p.part = sc == SC_WARMUP ? SIM_PART_LSM303AGR : SIM_PART_LSM303DLHC;
	p.mag_noise_ut *= noise;
	p.accel_noise_mps2 *= noise;
	p.earth_field_ned_ut[0] = site->field_ut * cos(inc);
	p.earth_field_ned_ut[2] = site->field_ut * sin(inc);
	if (sc == SC_RESIDUAL || sc == SC_RESIDUAL5) {
		static const double soft[3][3] = { { 1.02, -0.01, 0.005 }, { -0.01, 0.985, 0.01 },
						   { 0.005, 0.01, 1.01 } };
		static const double soft5[3][3] = { { 1.05, -0.02, 0.005 }, { -0.02, 0.95, 0.01 },
						    { 0.005, 0.01, 1.01 } };

		memcpy(p.soft_iron, sc == SC_RESIDUAL ? soft : soft5, sizeof(soft));
		p.misalignment_deg[0] = 0.3;
		p.misalignment_deg[1] = -0.4;
	}
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = site->field_ut;
	ref.inclination_deg = site->inclination_deg;
	calibration_identity(&cal);
	cal.has_mag = true;
	cal.field_reference_ut = site->field_ut;
	cal.has_dip_reference = true;
	cal.dip_reference_deg = site->inclination_deg;
	heading_engine_config_defaults(&cfg);
	cfg.hard_iron.enabled = tracking;
	heading_engine_init(&engine, &cfg, &cal, &ref);
	heading_engine_init(&clean_engine, &cfg, &cal, &ref);
	r->decide_s = r->turn180_s = NAN;
	heading_filter_lowpass_reset(&twin_lowpass);
	r->worst_deg = 0.0;

	for (long i = 1; i <= n; i++) {
		double t = i / rate_hz, err, twin_accel[3], twin_err = NAN;
		struct sim_world_state w, twin;
		struct tilt_solution twin_tilt;
		struct timespec c0, c1;
		struct sample s;
		struct heading_output out;

		world_at(sc, false, &p, t, &w);
		world_at(sc, true, &p, t, &twin);
		heading_filter_lowpass_step(&twin_lowpass, cfg.accel_lowpass_hz, 1.0, t, twin.accel_mps2, twin_accel);
		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, w.mag_ut, sizeof(s.mag_ut));
		clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
		heading_engine_step(&engine, &s, false, &out);
		clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
		engine_s += (double)(c1.tv_sec - c0.tv_sec) + 1e-9 * (double)(c1.tv_nsec - c0.tv_nsec);
		memcpy(s.accel_mps2, twin.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, twin.mag_ut, sizeof(s.mag_ut));
		{
			struct heading_output clean_out;

			heading_engine_step(&clean_engine, &s, false, &clean_out);
			clean_valid += t >= event_s && clean_out.valid;
			/* no "before" when the change was there from the start: the clean twin's error */
			if (sc == SC_BOOT && t >= event_s && clean_out.valid) {
				pre_sum += fabs(angle_diff_deg(clean_out.heading_mag_deg, twin.heading_deg));
				pre_n++;
			}
		}
		if (t >= event_s && isnan(r->decide_s) && engine.hard_iron.accepted > 0)
			r->decide_s = t - event_s;
		if (t >= event_s && isnan(r->turn180_s)) {
			int c = 0;

			turned |= 1u << ((int)floor(angle_wrap_360_deg(w.heading_deg) / 30.0) % 12);
			for (int k = 0; k < 12; k++)
				c += (turned >> k) & 1u;
			if (c >= 6)
				r->turn180_s = t - event_s;
		}
		if (tracking && isnan(detected_s) && t >= event_s && engine.hard_iron.detections > 0)
			detected_s = t;
		err = out.valid ? fabs(angle_diff_deg(out.heading_mag_deg, w.heading_deg)) : NAN;
		if (out.valid && tilt_compensate(twin.mag_ut, twin_accel, &twin_tilt) == 0)
			twin_err = fabs(angle_diff_deg(out.heading_mag_deg, twin_tilt.heading_deg));
		if (t >= pre_from_s && t < event_s && out.valid) {
			pre_sum += err;
			pre_n++;
		}
		if (t < event_s)
			continue;
		after_n++;
		after_valid += out.valid;
		if (t >= end_s - 30.0 && out.valid) {
			end_sum += err;
			end_n++;
		}
		/* before the detection the error is today's; after it nothing wrong may pass */
		if (isfinite(twin_err) && (sc != SC_STEP || !tracking || !isnan(detected_s))) {
			judged++;
			judged_over += twin_err > 2.0;
			r->worst_deg = fmax(r->worst_deg, twin_err);
		}
		if (out.valid) {
			win_sum += err;
			win_n++;
		}
		win_all++;
		if (getenv("BENCH_TRACE") && fmod(t + 1e-9, 0.5) < 1.0 / rate_hz && tracking) {
			const struct hard_iron_tracker *h = &engine.hard_iron;

			fprintf(stderr, "t %.0f %s cov %.0f est %.2f %.2f %.2f sig %.2f %.2f %.2f app %.2f %.2f %.2f valid %d rej %x err %.2f back %.1f %x fast %.2f %.2f\n",
				t, hard_iron_state_name(h->state), h->coverage_deg, h->estimate_ut[0], h->estimate_ut[1],
				h->estimate_ut[2], h->sigma_ut[0], h->sigma_ut[1], h->sigma_ut[2], h->applied_ut[0],
				h->applied_ut[1], h->applied_ut[2], out.valid, out.reject, err, h->back_s, h->back_sectors, h->fast_ut[0], h->fast_ut[1]);
		}
		if (t >= win_end) {
			/* a window is back when half of it is published, within 0.5 deg of before */
			if (2 * win_n < win_all || win_sum / win_n > pre_sum / fmax(1.0, (double)pre_n) + BACK_DEG)
				last_bad_win = win_end;
			win_sum = 0.0;
			win_n = 0;
			win_all = 0;
			win_end += WINDOW_S;
		}
	}
	r->engine_us = 1e6 * engine_s / (double)n;
	r->pre_deg = pre_n ? pre_sum / pre_n : NAN;
	r->end_deg = end_n ? end_sum / end_n : NAN;
	r->back_s = last_bad_win >= end_s - WINDOW_S ? NAN : last_bad_win - event_s;
	r->detect_s = detected_s - event_s;
	r->over2 = judged ? (double)judged_over / judged : 0.0;
	r->valid = after_n ? (double)after_valid / after_n : NAN;
	r->clean_valid = after_n ? (double)clean_valid / after_n : NAN;
	offset_change_at(sc, end_s, change);
	hard_iron_tracker_correct(&engine.hard_iron, (double[3]){ 0, 0, 0 }, applied);
	vec3_scale(applied, -1.0, applied);
	vec3_sub(applied, change, d);
	r->offset_error_ut = vec3_norm(d);
	r->detections = engine.hard_iron.detections;
	r->accepted = engine.hard_iron.accepted;
	r->state = hard_iron_state_name(engine.hard_iron.state);
}

/* seconds, "-" for never */
static void format_s(char *buf, size_t size, double v_s, int decimals)
{
	if (isnan(v_s))
		snprintf(buf, size, "-");
	else
		snprintf(buf, size, "%.*f", decimals, v_s);
}

static void print_row(const char *label, const struct result *r)
{
	char back[16], det[16], dec[16], t180[16];

	format_s(back, sizeof(back), r->back_s, 0);
	format_s(det, sizeof(det), r->detect_s, 1);
	format_s(dec, sizeof(dec), r->decide_s, 1);
	format_s(t180, sizeof(t180), r->turn180_s, 1);
	printf("%-34s %6.2f %6.2f %6.2f %5.1f%% %5s %5s %5s %5s %6.1f%% %6.1f%% %5.2f %3lu %3lu %-8s %5.2f\n", label,
	       r->pre_deg, r->end_deg, r->worst_deg, 100.0 * r->over2, back, det, dec, t180, 100.0 * r->valid,
	       100.0 * r->clean_valid, r->offset_error_ut, r->detections, r->accepted, r->state, r->engine_us);
}

int main(int argc, char **argv)
{
	static const double rates[] = { 50.0, 100.0, 400.0 };
	static const double noises[] = { 1.0, 2.0 };
	double only_rate = 0.0, only_noise = 0.0;
	const char *only_site = NULL, *only_scenario = NULL;

	for (int i = 1; i + 1 < argc; i += 2) {
		if (strcmp(argv[i], "--rate") == 0)
			only_rate = atof(argv[i + 1]);
		else if (strcmp(argv[i], "--site") == 0)
			only_site = argv[i + 1];
		else if (strcmp(argv[i], "--noise") == 0)
			only_noise = atof(argv[i + 1]);
		else if (strcmp(argv[i], "--scenario") == 0)
			only_scenario = argv[i + 1];
		else {
			fprintf(stderr, "usage: bench_hard_iron [--rate HZ] [--site 51|42|25] [--noise 1|2] "
					"[--scenario step|magnet|visit|warmup|residual|early|boot|residual5]\n");
			return 2;
		}
	}
	printf("%-34s %6s %6s %6s %6s %5s %5s %5s %5s %7s %7s %5s %3s %3s %-8s %5s\n",
	       "scenario site noise rate tracking", "pre", "err", "worst", ">2", "back", "det", "dec", "t180", "valid",
	       "clean", "dUT", "det", "acc", "state", "us");
	for (int sc = 0; sc < SC_COUNT; sc++) {
		if (only_scenario && strcmp(only_scenario, scenario_names[sc]) != 0)
			continue;
		for (size_t si = 0; si < BENCH_FIELD_SITE_COUNT; si++) {
			if (only_site && strncmp(only_site, bench_field_sites[si].name, strlen(only_site)) != 0)
				continue;
			for (size_t ni = 0; ni < 2; ni++) {
				if (only_noise > 0.0 && only_noise != noises[ni])
					continue;
				for (size_t ri = 0; ri < 3; ri++) {
					if (only_rate > 0.0 && only_rate != rates[ri])
						continue;
					for (int tr = 0; tr < 2; tr++) {
						struct result r;
						char label[64];

						run((enum scenario)sc, &bench_field_sites[si], noises[ni], rates[ri], tr != 0, &r);
						snprintf(label, sizeof(label), "%s %s x%.0f %.0fHz %s", scenario_names[sc],
							 bench_field_sites[si].name, noises[ni], rates[ri], tr ? "on" : "off");
						print_row(label, &r);
					}
				}
			}
		}
	}
	return 0;
}
