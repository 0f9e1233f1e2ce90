/* test_hard_iron_tracker: hard-iron tracking (engine/hard_iron_tracker.h) inside the heading
 * engine against the simulator's truth, at the targets (issue 15 item 4(a), (b)).
 *
 * Ground truth: sim_world's drive (level: tilts up to 0.5 deg) with an exact calibration of
 * the board as it was; the offset change the world gets is known, and so is the heading of
 * a clean twin (the same world and noise without the event, tilt-compensated with the
 * engine's accel low-pass): published - twin is what the event still does to the heading.
 * bench_hard_iron prints the whole grid; this pins a few cells with tolerances. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/engine/hard_iron_tracker.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/engine/tilt.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"

enum event { EV_NONE, EV_STEP, EV_MAGNET, EV_WARMUP, EV_VISIT, EV_BOOT };

struct run {
	enum event event;
	double field_ut, inclination_deg, noise, rate_hz, event_s, end_s;
	bool tracking;
	/* results */
	double pre_deg;            /* mean |error| of the valid samples in the 30 s before the event */
	double late_deg;           /* ... from event + 60 s to the end */
	double worst_after_detect_deg; /* largest |published - twin| once the step was seen */
	long over2, judged;        /* published samples > 2 deg from the twin (after the event) */
	double detect_s;           /* event -> first detection (NaN: none) */
	double accept_s;           /* event -> first correction accepted (NaN: none) */
	double valid_late;         /* share published valid from event + 60 s */
	double applied_error_ut;   /* |correction - true change| at the end */
	unsigned long detections, accepted, dismissed;
};

static void change_at(const struct run *r, double t_s, double out_ut[3])
{
	memset(out_ut, 0, 3 * sizeof(double));
	if ((r->event == EV_STEP && t_s >= r->event_s) || r->event == EV_BOOT ||
	    (r->event == EV_VISIT && t_s >= r->event_s && t_s < r->event_s + 10.0)) {
		/* 5 uT, mostly horizontal */
		out_ut[0] = 5.0 * 0.6 / 0.9695;
		out_ut[1] = 5.0 * -0.7 / 0.9695;
		out_ut[2] = 5.0 * 0.3 / 0.9695;
	} else if (r->event == EV_WARMUP && t_s >= r->event_s) {
		/* the AGR without its temperature compensation: 0.1 uT/C on each axis
		 * (sim_lsm303_regs), 20 C of warming with a 150 s time constant */
		out_ut[0] = out_ut[1] = out_ut[2] = 2.0 * (1.0 - exp(-(t_s - r->event_s) / 150.0));
	}
}

static void run_drive(struct run *r)
{
	struct heading_engine_config cfg;
	struct heading_engine engine;
	struct heading_reference ref;
	struct heading_filter_lowpass twin_lp;
	struct calibration cal;
	struct sim_params p;
	double inc = r->inclination_deg * RAD_PER_DEG, pre_sum = 0.0, late_sum = 0.0, change[3], applied[3];
	long pre_n = 0, late_n = 0, late_all = 0, late_valid = 0, n = (long)llround(r->end_s * r->rate_hz);

	sim_params_defaults(&p);
	p.motion = SIM_MOTION_DRIVE;
	p.drive_tilt_deg = 0.5;
	p.seed = 31;
	p.mag_noise_ut *= r->noise;
	p.accel_noise_mps2 *= r->noise;
	p.earth_field_ned_ut[0] = r->field_ut * cos(inc);
	p.earth_field_ned_ut[2] = r->field_ut * sin(inc);
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = r->field_ut;
	ref.inclination_deg = r->inclination_deg;
	calibration_identity(&cal);
	cal.has_mag = true;
	cal.field_reference_ut = r->field_ut;
	cal.has_dip_reference = true;
	cal.dip_reference_deg = r->inclination_deg;
	heading_engine_config_defaults(&cfg);
	cfg.hard_iron.enabled = r->tracking;
	heading_engine_init(&engine, &cfg, &cal, &ref);
	heading_filter_lowpass_reset(&twin_lp);
	r->worst_after_detect_deg = 0.0;
	r->over2 = r->judged = 0;
	r->detect_s = r->accept_s = NAN;

	for (long i = 1; i <= n; i++) {
		double t = i / r->rate_hz, a[3], err;
		struct sim_world_state w, twin;
		struct sim_params q = p;
		struct tilt_solution tt;
		struct sample s;
		struct heading_output out;

		sim_world_at(&p, t, &twin);
		change_at(r, t, change);
		vec3_add(q.hard_iron_ut, change, q.hard_iron_ut);
		if (r->event == EV_MAGNET && t >= r->event_s && t < r->event_s + 2.0) {
			q.hard_iron_ut[0] += 12.0;
			q.hard_iron_ut[1] += 9.6;
			q.hard_iron_ut[2] -= 12.6;
		}
		sim_world_at(&q, t, &w);
		memset(&s, 0, sizeof(s));
		s.t_s = t;
		s.has_accel = s.has_mag = true;
		memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, w.mag_ut, sizeof(s.mag_ut));
		heading_engine_step(&engine, &s, false, &out);
		heading_filter_lowpass_step(&twin_lp, cfg.accel_lowpass_hz, 1.0, t, twin.accel_mps2, a);
		if (isnan(r->detect_s) && engine.hard_iron.detections > 0)
			r->detect_s = t - r->event_s;
		if (isnan(r->accept_s) && engine.hard_iron.accepted > 0)
			r->accept_s = t - r->event_s;
		err = out.valid ? fabs(angle_diff_deg(out.heading_mag_deg, w.heading_deg)) : NAN;
		if (out.valid && t >= r->event_s - 30.0 && t < r->event_s) {
			pre_sum += err;
			pre_n++;
		}
		if (t >= r->event_s + 60.0) {
			late_all++;
			late_valid += out.valid;
			if (out.valid) {
				late_sum += err;
				late_n++;
			}
		}
		if (t >= r->event_s && out.valid && tilt_compensate(twin.mag_ut, a, &tt) == 0) {
			double d = fabs(angle_diff_deg(out.heading_mag_deg, tt.heading_deg));

			r->judged++;
			r->over2 += d > 2.0;
			if (!isnan(r->detect_s))
				r->worst_after_detect_deg = fmax(r->worst_after_detect_deg, d);
		}
	}
	r->pre_deg = pre_n ? pre_sum / pre_n : NAN;
	r->late_deg = late_n ? late_sum / late_n : NAN;
	r->valid_late = late_all ? (double)late_valid / late_all : NAN;
	change_at(r, r->end_s, change);
	hard_iron_tracker_correct(&engine.hard_iron, (const double[3]){ 0.0, 0.0, 0.0 }, applied);
	for (int k = 0; k < 3; k++)
		applied[k] = -applied[k] - change[k];
	r->applied_error_ut = vec3_norm(applied);
	r->detections = engine.hard_iron.detections;
	r->accepted = engine.hard_iron.accepted;
	r->dismissed = engine.hard_iron.dismissed;
}

static struct run run_timed(enum event ev, double field_ut, double inc_deg, double noise, bool tracking,
			    double event_s, double end_s)
{
	struct run r;

	memset(&r, 0, sizeof(r));
	r.event = ev;
	r.field_ut = field_ut;
	r.inclination_deg = inc_deg;
	r.noise = noise;
	r.rate_hz = 100.0;
	r.event_s = event_s;
	r.end_s = end_s;
	r.tracking = tracking;
	run_drive(&r);
	return r;
}

static struct run run_of(enum event ev, double field_ut, double inc_deg, double noise, bool tracking)
{
	return run_timed(ev, field_ut, inc_deg, noise, tracking, ev == EV_WARMUP ? 60.0 : 120.0,
			 ev == EV_WARMUP ? 600.0 : 240.0);
}

/* (a) a 5 uT step while driving level: today the error grows by several degrees and stays;
 * tracked, it is back within 0.5 deg of the pre-step error within 60 s, nothing published is
 * more than 2 deg off once the step is seen, and the correction is the step. */
static void test_step(double field_ut, double inc_deg, double noise)
{
	struct run off = run_of(EV_STEP, field_ut, inc_deg, noise, false);
	struct run on = run_of(EV_STEP, field_ut, inc_deg, noise, true);

	printf("step %.0f uT x%.0f: today late %.2f deg (pre %.2f); tracked late %.2f, detect %.1f s, "
	       "worst after %.2f, valid %.1f %%, correction error %.2f uT\n",
	       field_ut, noise, off.late_deg, off.pre_deg, on.late_deg, on.detect_s, on.worst_after_detect_deg,
	       100.0 * on.valid_late, on.applied_error_ut);
	CHECK_MSG(off.late_deg > off.pre_deg + 3.0, "today's error %.2f should grow by several deg from %.2f",
		  off.late_deg, off.pre_deg);
	CHECK_MSG(on.late_deg < on.pre_deg + 0.5, "tracked %.2f vs pre %.2f", on.late_deg, on.pre_deg);
	CHECK_MSG(on.detect_s >= 0.0 && on.detect_s < 10.0, "detected after %.1f s", on.detect_s);
	CHECK_MSG(on.worst_after_detect_deg <= 2.0, "worst after detection %.2f deg", on.worst_after_detect_deg);
	CHECK_MSG(on.applied_error_ut < 0.3, "correction off the step by %.2f uT", on.applied_error_ut);
	CHECK_MSG(on.valid_late > 0.97, "valid after recovery %.3f", on.valid_late);
	CHECK_INT_EQ(on.detections, 1);
}

/* The same step 10 s after the start, before the heading sectors have baselines (a payload
 * added while the robot was off looks the same), or there from the first sample (boot: its
 * "event" at 2 s, when the tracker first judges). Before the start-up level, it was followed
 * as a drift: applied after ~55 s with up to 12.7 deg published meanwhile at 51 uT, never
 * decided at 25 uT. Now it is seen within seconds, held, decided once half a turn (the drive
 * turns through 180 deg in ~10 s) has the coverage, and the correction is the step. */
static void test_early(enum event ev, double field_ut, double inc_deg, double noise, double max_over2)
{
	double event_s = ev == EV_BOOT ? 2.0 : 10.0;
	struct run off = run_timed(ev, field_ut, inc_deg, noise, false, event_s, 130.0);
	struct run on = run_timed(ev, field_ut, inc_deg, noise, true, event_s, 130.0);
	double share;

	share = on.judged ? (double)on.over2 / (double)on.judged : 1.0;
	printf("%s %.0f uT x%.0f: today late %.2f deg; tracked late %.2f, detect %.1f s, accept %.1f s, "
	       "> 2 deg %.2f %%, worst after detection %.2f deg, valid late %.1f %%, correction error %.2f uT\n",
	       ev == EV_BOOT ? "boot" : "early", field_ut, noise, off.late_deg, on.late_deg, on.detect_s, on.accept_s,
	       100.0 * share, on.worst_after_detect_deg, 100.0 * on.valid_late, on.applied_error_ut);
	CHECK_MSG(off.late_deg > 3.0, "today's error %.2f should be several deg", off.late_deg);
	CHECK_MSG(on.detect_s >= 0.0 && on.detect_s < 10.0, "detected after %.1f s", on.detect_s);
	CHECK_MSG(on.accept_s >= on.detect_s && on.accept_s < 25.0, "accepted after %.1f s", on.accept_s);
	CHECK_MSG(share < max_over2, "%.2f %% published > 2 deg off", 100.0 * share);
	CHECK_MSG(on.applied_error_ut < 0.3, "correction off the step by %.2f uT", on.applied_error_ut);
	CHECK_MSG(on.valid_late > 0.97, "valid after recovery %.3f", on.valid_late);
	/* the clean drive's error at datasheet noise: 0.7 deg at 51 uT, 1.3 at 25 (bench_hard_iron) */
	CHECK_MSG(on.late_deg < 0.7 * noise * 51.0 * cos(66.0 * RAD_PER_DEG) /
					(field_ut * cos(inc_deg * RAD_PER_DEG)) + 0.5,
		  "tracked late %.2f deg", on.late_deg);
	if (ev == EV_STEP) {
		CHECK_MSG(on.worst_after_detect_deg <= 2.0, "worst after detection %.2f deg",
			  on.worst_after_detect_deg);
		CHECK_INT_EQ(on.detections, 1);
	}
}

/* A 20 uT magnet passing for 2 s: nothing learnt, nothing detected, availability as today. */
static void test_magnet(double field_ut, double inc_deg)
{
	struct run off = run_of(EV_MAGNET, field_ut, inc_deg, 1.0, false);
	struct run on = run_of(EV_MAGNET, field_ut, inc_deg, 1.0, true);

	CHECK_INT_EQ(on.detections, 0);
	CHECK_INT_EQ(on.accepted, 0);
	CHECK_MSG(on.applied_error_ut < 0.05, "learnt %.2f uT from a magnet", on.applied_error_ut);
	CHECK_NEAR(on.valid_late, off.valid_late, 0.001);
	CHECK_NEAR(on.late_deg, off.late_deg, 0.02);
}

/* (b) the AGR's uncompensated temperature drift over a 20 C warm-up (3.5 uT): followed while
 * published (no hold), within 0.2 uT at the end; today up to 8 deg at 51 uT, 16 at 25. */
static void test_warmup(double field_ut, double inc_deg, double max_over2)
{
	struct run off = run_of(EV_WARMUP, field_ut, inc_deg, 1.0, false);
	struct run on = run_of(EV_WARMUP, field_ut, inc_deg, 1.0, true);
	double share_off = (double)off.over2 / (double)off.judged, share_on = (double)on.over2 / (double)on.judged;

	printf("warmup %.0f uT: > 2 deg off %.1f %% today, %.1f %% tracked; late %.2f -> %.2f deg; "
	       "correction error %.2f uT\n",
	       field_ut, 100.0 * share_off, 100.0 * share_on, off.late_deg, on.late_deg, on.applied_error_ut);
	CHECK_MSG(share_off > 0.3, "today %.3f", share_off);
	CHECK_MSG(share_on < max_over2, "tracked %.3f", share_on);
	CHECK_MSG(on.late_deg < on.pre_deg + 0.2, "late %.2f vs pre %.2f", on.late_deg, on.pre_deg);
	CHECK_MSG(on.applied_error_ut < 0.2, "correction error %.2f uT", on.applied_error_ut);
	CHECK_INT_EQ(on.detections, 0);
	CHECK_MSG(on.valid_late > 0.99, "valid %.3f", on.valid_late);
}

/* The same 5 uT for 10 s only (iron the robot drove past and left): seen as a step, held,
 * then dismissed by the fresh fit once the field is back; nothing learnt, and after that
 * every sample published. */
static void test_visit(double field_ut, double inc_deg)
{
	struct run on = run_of(EV_VISIT, field_ut, inc_deg, 1.0, true);

	printf("visit %.0f uT: detections %lu, dismissed %lu, accepted %lu, valid late %.1f %%, learnt %.2f uT\n",
	       field_ut, on.detections, on.dismissed, on.accepted, 100.0 * on.valid_late, on.applied_error_ut);
	CHECK_INT_EQ(on.accepted, 0);
	CHECK_MSG(on.applied_error_ut < 0.05, "learnt %.2f uT", on.applied_error_ut);
	CHECK_INT_EQ(on.detections, on.dismissed);
	CHECK_MSG(on.valid_late > 0.97, "valid %.3f", on.valid_late);
	CHECK_MSG(on.late_deg < on.pre_deg + 0.2, "late %.2f vs pre %.2f", on.late_deg, on.pre_deg);
}

/* Nothing happens: tracking changes nothing that matters on a clean drive. */
static void test_clean(void)
{
	struct run off = run_of(EV_NONE, 51.0, 66.0, 2.0, false);
	struct run on = run_of(EV_NONE, 51.0, 66.0, 2.0, true);

	CHECK_INT_EQ(on.detections, 0);
	CHECK_INT_EQ(on.accepted, 0);
	CHECK_MSG(on.applied_error_ut < 0.05, "applied %.2f uT on a clean drive", on.applied_error_ut);
	CHECK_NEAR(on.late_deg, off.late_deg, 0.02);
}

/* The tracker alone: off does nothing, names, holding only while suspect and for hold_max_s. */
static void test_states(void)
{
	struct hard_iron_tracker_config cfg;
	struct hard_iron_tracker t;
	struct hard_iron_input in;
	double m[3] = { 20.0, 0.0, -45.0 }, out[3];

	hard_iron_tracker_config_defaults(&cfg);
	cfg.enabled = false;
	hard_iron_tracker_init(&t, &cfg);
	CHECK_INT_EQ(t.state, HARD_IRON_OFF);
	memset(&in, 0, sizeof(in));
	in.t_s = 1.0;
	memcpy(in.mag_ut, m, sizeof(m));
	in.accel_mps2[2] = 9.8;
	in.field_ut = 49.2;
	in.dip_deg = 66.0;
	in.trusted = true;
	hard_iron_tracker_update(&t, &in);
	CHECK(!t.has_estimate);
	hard_iron_tracker_correct(&t, m, out);
	CHECK_NEAR(out[0], m[0], 0.0);
	CHECK(!hard_iron_tracker_holding(&t, 1.0));
	CHECK(strcmp(hard_iron_state_name(HARD_IRON_SUSPECT), "suspect") == 0);
	CHECK(strcmp(hard_iron_state_name(HARD_IRON_APPLIED), "applied") == 0);

	cfg.enabled = true;
	hard_iron_tracker_set_config(&t, &cfg);
	CHECK_INT_EQ(t.state, HARD_IRON_TRACKING);
	t.state = HARD_IRON_SUSPECT;
	t.suspect_since_s = 10.0;
	CHECK(hard_iron_tracker_holding(&t, 10.0 + cfg.hold_max_s - 0.1));
	CHECK(!hard_iron_tracker_holding(&t, 10.0 + cfg.hold_max_s + 0.1));
	/* turned off: the correction goes with it */
	t.applied_ut[0] = 3.0;
	cfg.enabled = false;
	hard_iron_tracker_set_config(&t, &cfg);
	CHECK_INT_EQ(t.state, HARD_IRON_OFF);
	CHECK_NEAR(t.applied_ut[0], 0.0, 0.0);
}

int main(void)
{
	test_states();
	test_step(51.0, 66.0, 1.0);
	test_step(25.0, -65.0, 1.0);
	test_step(25.0, -65.0, 2.0);
	test_early(EV_STEP, 51.0, 66.0, 1.0, 0.01);
	test_early(EV_STEP, 42.0, -13.0, 1.0, 0.01);
	test_early(EV_STEP, 25.0, -65.0, 1.0, 0.01);
	test_early(EV_STEP, 25.0, -65.0, 2.0, 0.01);
	test_early(EV_BOOT, 51.0, 66.0, 1.0, 0.02);
	/* the half turn's decision is a few tenths of a uT off at 25 uT and twice the noise; the
	 * refinement that follows it leaves 3.5 % (bench_hard_iron: 1.2-1.7 %; 7-9.5 % without it) */
	test_early(EV_BOOT, 25.0, -65.0, 2.0, 0.06);
	test_magnet(51.0, 66.0);
	test_magnet(25.0, -65.0);
	test_warmup(51.0, 66.0, 0.01);
	test_warmup(25.0, -65.0, 0.08);
	test_visit(51.0, 66.0);
	test_visit(25.0, -65.0);
	test_clean();
	return check_exit();
}
