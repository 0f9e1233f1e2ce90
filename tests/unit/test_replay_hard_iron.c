/* test_replay_hard_iron: `headingd replay` tracks a hard-iron change offline as the daemon does
 * live (issue 15 item 1): the same policy ([tracking] hard_iron = auto tracks after a planar
 * calibration: config_hard_iron_apply) and the tracker's outcome on stderr.
 *
 * The recording: the simulator's level drive (tilts up to 0.5 deg, turns up to ~31 deg/s) at
 * 51 uT / 66 deg, datasheet noise, 100 Hz, written as `headingd record` writes it (with the
 * truth columns), on a clean board with its exact planar calibration (identity, the site's
 * field and dip as its reference); a payload adds STEP_UT (5 uT, in the plane) at STEP_AT_S.
 * Against the truth columns:
 * - tracked (no --config: auto): the mean |error| of the valid headings in the last 30 s is
 *   within 0.5 deg of the mean before the step (30 s before it), >= 99 % of them valid; back
 *   within 60 s of the step (the target: from then every 5-s window is at least half
 *   valid and its mean |error| within 0.5 deg of the one before the step); stderr says
 *   "applied" and an offset change within 0.3 uT of STEP_UT per axis (bench_hard_iron: 0.06
 *   uT off);
 * - [tracking] hard_iron = off: the error in the last 30 s stays > 5 deg (12.5 in
 *   bench_hard_iron's "today"), and stderr says the tracker was off. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "replay_run.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_file.h"
#include "headingd/recording/raw_csv_write.h"
#include "headingd/sim/sim_world.h"

#define RATE_HZ 100.0
#define STEP_AT_S 90.0
#define DURATION_S 180.0
#define FIELD_UT 51.0
#define INCLINATION_DEG 66.0
#define OFFSET_TOL_UT 0.3
#define WINDOW_S 5.0
#define WINDOWS 18   /* (DURATION_S - STEP_AT_S) / WINDOW_S */

static const double STEP_UT[3] = { 3.0, -4.0, 0.0 };

static void drive_params(struct sim_params *p)
{
	double inc = INCLINATION_DEG * RAD_PER_DEG;

	sim_params_defaults(p);
	p->seed = 11;
	p->motion = SIM_MOTION_DRIVE;
	p->drive_tilt_deg = 0.5;
	p->earth_field_ned_ut[0] = FIELD_UT * cos(inc);
	p->earth_field_ned_ut[2] = FIELD_UT * sin(inc);
	memcpy(p->hard_iron_step_ut, STEP_UT, sizeof(p->hard_iron_step_ut));
	p->hard_iron_step_at_s = STEP_AT_S;
}

/* The drive as `headingd record` writes it. 0 or -1. */
static int record_drive(const char *path)
{
	struct sim_params p;
	FILE *f = fopen(path, "w");
	int rc;

	if (!f)
		return -1;
	drive_params(&p);
	fprintf(f, "# the simulated level drive with a 5 uT hard-iron step (test_replay_hard_iron)\n");
	rc = raw_csv_write_header_lines(f, true, NULL, 0);
	for (long k = 1; rc == 0 && (double)k / RATE_HZ < DURATION_S; k++) {
		struct sim_world_state w;
		struct sample s = { 0 };

		sim_world_at(&p, (double)k / RATE_HZ, &w);
		s.t_s = w.t_s;
		memcpy(s.accel_mps2, w.accel_mps2, sizeof(s.accel_mps2));
		memcpy(s.mag_ut, w.mag_ut, sizeof(s.mag_ut));
		s.has_accel = s.has_mag = true;
		rc = raw_csv_write_row_lines(f, &s, &(struct raw_truth){ w.heading_deg, w.pitch_deg, w.roll_deg }, 0, 0);
	}
	return fclose(f) == 0 && rc == 0 ? 0 : -1;
}

/* The clean board's exact calibration, as a planar fit would save it. */
static void write_planar_calibration(const char *path)
{
	struct calibration cal;
	struct calib_file_meta meta;
	struct error_info err;

	calibration_identity(&cal);
	cal.has_mag = true;
	cal.field_reference_ut = FIELD_UT;
	cal.has_dip_reference = true;
	cal.dip_reference_deg = INCLINATION_DEG;
	memset(&meta, 0, sizeof(meta));
	snprintf(meta.method, sizeof(meta.method), "planar");
	snprintf(meta.sensor_part, sizeof(meta.sensor_part), "lsm303dlhc");
	meta.sample_count = 1000;
	CHECK_INT_EQ(calib_file_write_path(path, &cal, &meta, &err), 0);
}

struct tally {
	int status;
	long pre_n, end_n, end_counted;
	double pre_sum_deg, end_sum_deg;
	long win_n[WINDOWS], win_valid[WINDOWS];   /* 5-s windows from the step */
	double win_sum_deg[WINDOWS];
	char err[4096];
};

/* One replayed heading into the tally. */
static void tally_line(json_t *o, void *ctx)
{
	struct tally *t = ctx;
	double tt = json_number_value(json_object_get(o, "t"));
	bool valid = json_is_true(json_object_get(o, "valid"));
	double err_deg = valid ? fabs(angle_diff_deg(json_number_value(json_object_get(o, "heading_mag")),
						     json_number_value(json_object_get(o, "true_heading_mag"))))
			       : 0.0;
	int w = (int)floor((tt - STEP_AT_S) / WINDOW_S);

	if (!o)
		return;
	if (w >= 0 && w < WINDOWS) {
		t->win_n[w]++;
		t->win_valid[w] += valid;
		t->win_sum_deg[w] += err_deg;
	}
	if (tt >= STEP_AT_S - 30.0 && tt < STEP_AT_S && valid) {
		t->pre_sum_deg += err_deg;
		t->pre_n++;
	}
	if (tt >= DURATION_S - 30.0) {
		t->end_counted++;
		if (valid) {
			t->end_sum_deg += err_deg;
			t->end_n++;
		}
	}
}

static void replay(const char *csv, const char *cal, const char *conf, struct tally *t)
{
	char args[1024];

	memset(t, 0, sizeof(*t));
	snprintf(args, sizeof(args), "--input '%s' --calibration '%s' %s%s%s", csv, cal, conf ? "--config '" : "",
		 conf ? conf : "", conf ? "'" : "");
	t->status = replay_run(args, tally_line, t, t->err, sizeof(t->err));
}

int main(void)
{
	char dir[] = "/tmp/test_replay_hard_iron_XXXXXX", csv[128], cal[128], conf[128], rm[200];
	struct tally on, off;
	const char *s;
	double change[3];
	FILE *f;

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	snprintf(csv, sizeof(csv), "%s/drive.csv", dir);
	snprintf(cal, sizeof(cal), "%s/calibration.json", dir);
	snprintf(conf, sizeof(conf), "%s/off.conf", dir);
	CHECK_INT_EQ(record_drive(csv), 0);
	write_planar_calibration(cal);
	f = fopen(conf, "w");
	CHECK(f != NULL);
	if (f) {
		fputs("[tracking]\nhard_iron = off\n", f);
		fclose(f);
	}

	replay(csv, cal, NULL, &on);
	CHECK_INT_EQ(on.status, 0);
	CHECK(on.pre_n > 2900 && on.end_counted > 2900);
	double pre = on.pre_n ? on.pre_sum_deg / (double)on.pre_n : NAN;
	double end = on.end_n ? on.end_sum_deg / (double)on.end_n : NAN;
	double back_s = 0.0;
	for (int w = 0; w < WINDOWS; w++)
		if (2 * on.win_valid[w] < on.win_n[w] || !(on.win_sum_deg[w] / (double)on.win_valid[w] <= pre + 0.5))
			back_s = (w + 1) * WINDOW_S;
	printf("tracked: pre %.3f deg, end %.3f deg (%ld of %ld valid), back %.0f s after the step\n", pre, end,
	       on.end_n, on.end_counted, back_s);
	printf("stderr: %s", on.err);
	CHECK_NEAR(end, pre, 0.5);
	CHECK_MSG(on.end_n >= 0.99 * (double)on.end_counted, "valid %ld of %ld", on.end_n, on.end_counted);
	CHECK_MSG(back_s <= 60.0, "back %.0f s after the step", back_s);
	s = strstr(on.err, "hard iron: applied, offset change ");
	CHECK_MSG(s != NULL, "stderr: %s", on.err);
	if (s && sscanf(s, "hard iron: applied, offset change %lf, %lf, %lf", &change[0], &change[1], &change[2]) == 3)
		for (int i = 0; i < 3; i++)
			CHECK_NEAR(change[i], STEP_UT[i], OFFSET_TOL_UT);
	else
		CHECK_MSG(false, "no offset change in: %s", on.err);

	replay(csv, cal, conf, &off);
	CHECK_INT_EQ(off.status, 0);
	double off_end = off.end_n ? off.end_sum_deg / (double)off.end_n : NAN;
	printf("off: end %.3f deg; stderr: %s", off_end, off.err);
	CHECK_MSG(off_end > 5.0, "with tracking off the error after the step is %.3f deg", off_end);
	CHECK_MSG(strstr(off.err, "hard iron: off ([tracking] hard_iron = off, calibration planar)") != NULL,
		  "stderr: %s", off.err);

	snprintf(rm, sizeof(rm), "rm -rf '%s'", dir);
	if (system(rm) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
