/* disruptor_drive.h: the simulated drive with a flagged motor that test_disruptor_model and
 * tools/bench/bench_disruptors share (issue 15 items 4c and 4d).
 *
 * The register-level simulator read through the LSM303 driver, as the daemon reads it: a
 * clean board (no iron: the engine runs uncalibrated, so what is measured is the motor's
 * effect alone; or, iron, a board with hard and soft iron and its exact calibration) at a site (|B|, inclination), DLHC or AGR, datasheet noise times a factor,
 * polled at a rate, on the simulator's drive (turns up to ~30 deg/s, tilts up to 2 deg). A
 * motor adds DISRUPTOR_DRIVE_MOTOR_UT (8 uT) in the sensor frame while on: 1.5 s of every
 * 5 s (30 %), and the [disruptors] line says so, read at the poll as the daemon reads its
 * GPIO line (the magnetometer's reading may be older than that). From change_at_s (if >= 0)
 * a second motor on the same line adds second_ut while the line is on.
 *
 * The engine: defaults, the site's reference (as with [location]), the line as line 0. */
#ifndef HEADINGD_TESTS_DISRUPTOR_DRIVE_H
#define HEADINGD_TESTS_DISRUPTOR_DRIVE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/recording/raw_csv_write.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"

#define DISRUPTOR_DRIVE_PERIOD_S 5.0
#define DISRUPTOR_DRIVE_DUTY 0.3
#define DISRUPTOR_DRIVE_SETTLE_S 2.0
#define DISRUPTOR_DRIVE_WRONG_DEG 2.0

static const double DISRUPTOR_DRIVE_MOTOR_UT[3] = { 4.6, -5.3, 3.8 };  /* |.| = 8.0 uT */

struct disruptor_drive_cell {
	double field_ut, inclination_deg;
	enum sim_part part;
	double noise_scale;
	double rate_hz;
	bool iron;   /* the board has hard and soft iron, and the engine its exact calibration */
};

/* The iron of a small robot (bench_availability's board, soft iron symmetric). */
static const double DISRUPTOR_DRIVE_HARD_UT[3] = { -32.0, 27.0, 21.0 };
static const double DISRUPTOR_DRIVE_SOFT[3][3] = { { 1.06, -0.04, 0.03 }, { -0.04, 0.95, 0.05 }, { 0.03, 0.05, 1.02 } };

struct disruptor_drive_plan {
	bool learn;               /* [disruptors] learn */
	double duration_s;
	double measure_from_s;    /* the tallies count from here (to change_at_s, or the end) */
	double change_at_s;       /* < 0: no second motor */
	double second_ut[3];
	uint64_t seed;
};

struct disruptor_drive_result {
	double learnt_at_s;       /* NaN: never */
	double learnt_field_ut[3];
	double learnt_sigma_ut;   /* worst-direction 1-sigma when first learnt */
	long counted, valid;      /* in the measure window */
	long on_counted, on_valid;
	long on_wrong, off_wrong; /* valid and more than 2 deg from the truth */
	double rms_on_deg, rms_off_deg;  /* of the valid samples, line on / off */
	/* after change_at_s */
	double dropped_at_s;      /* NaN: not dropped */
	double held_at_s;         /* first sample the disruptor gate held after the change */
	long changed_valid_wrong; /* valid and > 2 deg off between the change and held_at_s */
	double changed_worst_deg; /* the worst of those */
};

static inline bool disruptor_drive_line_on(double t_s)
{
	return fmod(t_s, DISRUPTOR_DRIVE_PERIOD_S) < DISRUPTOR_DRIVE_DUTY * DISRUPTOR_DRIVE_PERIOD_S;
}

static inline void disruptor_drive_params(const struct disruptor_drive_cell *c, uint64_t seed, struct sim_params *p)
{
	double inc = c->inclination_deg * RAD_PER_DEG;

	sim_params_defaults(p);
	p->part = c->part;
	p->seed = seed;
	p->motion = SIM_MOTION_DRIVE;
	p->drive_tilt_deg = 2.0;
	p->mag_noise_ut *= c->noise_scale;
	p->accel_noise_mps2 *= c->noise_scale;
	p->earth_field_ned_ut[0] = c->field_ut * cos(inc);
	p->earth_field_ned_ut[1] = 0.0;
	p->earth_field_ned_ut[2] = c->field_ut * sin(inc);
	if (c->iron) {
		memcpy(p->hard_iron_ut, DISRUPTOR_DRIVE_HARD_UT, sizeof(p->hard_iron_ut));
		memcpy(p->soft_iron, DISRUPTOR_DRIVE_SOFT, sizeof(p->soft_iron));
	}
	memcpy(p->disruptor_ut, DISRUPTOR_DRIVE_MOTOR_UT, sizeof(p->disruptor_ut));
	p->disruptor_period_s = DISRUPTOR_DRIVE_PERIOD_S;
	p->disruptor_duty = DISRUPTOR_DRIVE_DUTY;
}

/* The simulated part read through the driver, as the daemon reads it. */
struct disruptor_drive_rig {
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
};

static inline int disruptor_drive_open(const struct disruptor_drive_cell *c, uint64_t seed,
				       struct disruptor_drive_rig *rig)
{
	struct lsm303_settings settings;
	struct error_info err;

	disruptor_drive_params(c, seed, &rig->p);
	rig->sim = sim_lsm303_create(&rig->p, SIM_CLOCK_VIRTUAL);
	if (!rig->sim)
		return -1;
	sim_lsm303_bus(rig->sim, &rig->bus);
	lsm303_settings_defaults(&settings);
	settings.accel_odr_hz = c->rate_hz > 100.0 ? c->rate_hz : 100.0;
	settings.mag_odr_hz = c->rate_hz;
	settings.mag_range_gauss = 1.9;
	if (lsm303_open(&rig->dev, &rig->bus, &settings, &err) < 0) {
		fprintf(stderr, "disruptor_drive: %s\n", err.text);
		sim_lsm303_destroy(rig->sim);
		return -1;
	}
	return 0;
}

/* The drive as `headingd record` writes it: t, the readings, the truth and one disruptor_motor
 * column, for duration_s. 0 or -1. */
static inline int disruptor_drive_record(const struct disruptor_drive_cell *c, uint64_t seed, double duration_s,
					 const char *path)
{
	static const char *const names[1] = { "motor" };
	struct disruptor_drive_rig rig;
	FILE *f = fopen(path, "w");
	int rc = 0;

	if (!f || disruptor_drive_open(c, seed, &rig) < 0) {
		if (f)
			fclose(f);
		return -1;
	}
	fprintf(f, "# the simulated drive with a flagged motor (tests/unit/disruptor_drive.h)\n");
	rc = raw_csv_write_header_lines(f, true, names, 1);
	for (long k = 1; rc == 0 && (double)k / c->rate_hz < duration_s; k++) {
		double t = (double)k / c->rate_hz;
		struct sim_world_state truth;
		struct sample s;

		sim_lsm303_set_time(rig.sim, t);
		if (lsm303_sample_read(&rig.dev, &s, NULL) != 0 || !s.has_accel || !s.has_mag)
			continue;
		s.t_s = t;
		sim_lsm303_truth_read(rig.sim, 0x1E, &truth);
		rc = raw_csv_write_row_lines(f, &s,
					     &(struct raw_truth){ truth.heading_deg, truth.pitch_deg, truth.roll_deg },
					     disruptor_drive_line_on(t) ? 1u : 0u, 1);
	}
	sim_lsm303_destroy(rig.sim);
	return fclose(f) == 0 && rc == 0 ? 0 : -1;
}

/* 0, or -1 when the driver would not open the simulated part. */
static inline int disruptor_drive_run(const struct disruptor_drive_cell *c, const struct disruptor_drive_plan *plan,
				      struct disruptor_drive_result *r)
{
	struct heading_engine_config cfg;
	struct heading_reference ref;
	struct heading_engine *engine;
	struct disruptor_drive_rig rig;
	double t = 0.0, sq_on = 0.0, sq_off = 0.0;
	long n_on = 0, n_off = 0, k = 0;
	bool changed = false;
	int rc = 0;

	memset(r, 0, sizeof(*r));
	r->learnt_at_s = r->dropped_at_s = r->held_at_s = NAN;
	if (disruptor_drive_open(c, plan->seed, &rig) < 0)
		return -1;
	heading_engine_config_defaults(&cfg);
	cfg.disruptors.learn = plan->learn;
	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = c->field_ut;
	ref.inclination_deg = c->inclination_deg;
	engine = calloc(1, sizeof(*engine));
	if (!engine) {
		sim_lsm303_destroy(rig.sim);
		return -1;
	}
	if (c->iron) {
		/* the exact calibration: W = S^-1, b = h (the motor's field is then W d in the body) */
		struct calibration cal;

		calibration_identity(&cal);
		cal.has_mag = true;
		memcpy(cal.mag.offset, DISRUPTOR_DRIVE_HARD_UT, sizeof(cal.mag.offset));
		mat3_invert(DISRUPTOR_DRIVE_SOFT, cal.mag.matrix);
		cal.field_reference_ut = c->field_ut;
		heading_engine_init(engine, &cfg, &cal, &ref);
	} else {
		heading_engine_init(engine, &cfg, NULL, &ref);
	}

	while (t < plan->duration_s) {
		struct heading_output out;
		struct sim_world_state truth;
		const struct disruptor_model *m;
		struct sample s;
		bool on, measuring;
		double err_deg;

		t = (double)++k / c->rate_hz;
		if (!changed && plan->change_at_s >= 0.0 && t >= plan->change_at_s) {
			vec3_add(rig.p.disruptor_ut, plan->second_ut, rig.p.disruptor_ut);
			sim_lsm303_set_params(rig.sim, &rig.p);
			changed = true;
		}
		sim_lsm303_set_time(rig.sim, t);
		if (lsm303_sample_read(&rig.dev, &s, NULL) != 0)
			continue;
		s.t_s = t;
		on = disruptor_drive_line_on(t);
		heading_engine_step_lines(engine, &s, on ? 1u : 0u, &out);
		m = heading_engine_disruptor(engine, 0);
		if (isnan(r->learnt_at_s) && m->state == DISRUPTOR_MODEL_LEARNT) {
			r->learnt_at_s = t;
			memcpy(r->learnt_field_ut, m->field_ut, sizeof(r->learnt_field_ut));
			r->learnt_sigma_ut = m->worst_sigma_ut;
		}
		if (changed && isnan(r->dropped_at_s) && m->state == DISRUPTOR_MODEL_DROPPED)
			r->dropped_at_s = t;
		if (t < DISRUPTOR_DRIVE_SETTLE_S)
			continue;
		sim_lsm303_truth_read(rig.sim, 0x1E, &truth);
		err_deg = out.valid ? angle_diff_deg(out.heading_mag_deg, truth.heading_deg) : 0.0;
		if (changed) {
			/* held by the gate: the model is gone (a skipped switching is no hold) */
			if (isnan(r->held_at_s) && !out.valid && (out.reject & HEADING_REJECT_DISRUPTOR) &&
			    m->state != DISRUPTOR_MODEL_LEARNT)
				r->held_at_s = t;
			if (isnan(r->held_at_s) && out.valid && fabs(err_deg) > DISRUPTOR_DRIVE_WRONG_DEG) {
				r->changed_valid_wrong++;
				r->changed_worst_deg = fmax(r->changed_worst_deg, fabs(err_deg));
			}
			continue;
		}
		measuring = t >= plan->measure_from_s;
		if (!measuring)
			continue;
		r->counted++;
		r->on_counted += on;
		if (!out.valid)
			continue;
		r->valid++;
		r->on_valid += on;
		if (on) {
			sq_on += err_deg * err_deg;
			n_on++;
			r->on_wrong += fabs(err_deg) > DISRUPTOR_DRIVE_WRONG_DEG;
		} else {
			sq_off += err_deg * err_deg;
			n_off++;
			r->off_wrong += fabs(err_deg) > DISRUPTOR_DRIVE_WRONG_DEG;
		}
	}
	r->rms_on_deg = n_on ? sqrt(sq_on / (double)n_on) : NAN;
	r->rms_off_deg = n_off ? sqrt(sq_off / (double)n_off) : NAN;
	free(engine);
	sim_lsm303_destroy(rig.sim);
	return rc;
}

#endif
