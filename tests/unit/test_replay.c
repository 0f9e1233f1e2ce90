/* test_replay: `headingd replay` end to end. The test writes raw CSVs whose headings are
 * known exactly (noise-free field (20, 0, 45) uT NED seen by a body at a given heading,
 * pitch and roll, frames.h conventions), runs the binary and compares its JSON lines
 * against the ground truth (1e-3 deg), with and without a [location], and checks that a bad
 * line is reported with its line number. */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <jansson.h>
#include <lcm/eventlog.h>

#include "headingd_raw_sample_t.h"

#include "check.h"
#include "headingd/calib/calib_file.h"
#include "headingd/base/vec3.h"

#define TOL_DEG 1e-3

static const double field_ned_ut[3] = { 20.0, 0.0, 45.0 };

struct pose {
	double heading_deg, pitch_deg, roll_deg;
};

/* What a level-calibrated sensor in a body at this pose reads (FLU body frame). */
static void pose_readings(const struct pose *p, double accel_mps2[3], double mag_ut[3])
{
	double r[3][3];
	double up_force_ned[3] = { 0.0, 0.0, -STANDARD_GRAVITY_MPS2 }; /* specific force at rest points up */
	double frd[3];

	/* R: body FRD -> NED; readings are R^T * world vector, then FRD -> FLU. */
	mat3_from_euler_zyx(p->roll_deg * RAD_PER_DEG, p->pitch_deg * RAD_PER_DEG, p->heading_deg * RAD_PER_DEG, r);
	mat3_mul_vec_transposed(r, field_ned_ut, frd);
	mag_ut[0] = frd[0];
	mag_ut[1] = -frd[1];
	mag_ut[2] = -frd[2];
	mat3_mul_vec_transposed(r, up_force_ned, frd);
	accel_mps2[0] = frd[0];
	accel_mps2[1] = -frd[1];
	accel_mps2[2] = -frd[2];
}

static void write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");
	CHECK(f != NULL);
	if (!f)
		return;
	fputs(text, f);
	fclose(f);
}

/* The host's iron, as the sensor sees it: raw = S * m + b. */
static const double hard_iron_ut[3] = { 30.0, -15.0, 10.0 };
static const double soft_iron[3][3] = { { 1.10, 0.05, 0.0 }, { 0.05, 0.92, 0.02 }, { 0.0, 0.02, 1.0 } };

/* Write poses as a CSV, one row every dt_s seconds, with an unknown column and comments;
 * with iron, the magnetometer columns carry soft_iron and hard_iron_ut. */
static void write_csv_iron(const char *path, const struct pose *poses, size_t n, double dt_s, bool iron)
{
	FILE *f = fopen(path, "w");
	CHECK(f != NULL);
	if (!f)
		return;
	fprintf(f, "# synthetic recording for test_replay\nt,ax,ay,az,mx,my,mz,note\n");
	for (size_t i = 0; i < n; i++) {
		double a[3], m[3];
		pose_readings(&poses[i], a, m);
		if (iron) {
			double sm[3];
			mat3_mul_vec(soft_iron, m, sm);
			vec3_add(sm, hard_iron_ut, m);
		}
		fprintf(f, "%.6f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,x\n", (double)i * dt_s, a[0], a[1], a[2], m[0],
			m[1], m[2]);
	}
	fclose(f);
}

static void write_csv(const char *path, const struct pose *poses, size_t n, double dt_s)
{
	write_csv_iron(path, poses, n, dt_s, false);
}

struct run {
	int status;
	size_t lines;
	json_t *objs[512];
	char err[4096];
};

static void run_replay(const char *args, struct run *r)
{
	const char *bin = getenv("HEADINGD_BIN");
	char cmd[2048];
	char errpath[] = "/tmp/test_replay_err_XXXXXX";
	int efd = mkstemp(errpath);
	char line[4096];

	memset(r, 0, sizeof(*r));
	if (efd >= 0)
		close(efd);
	snprintf(cmd, sizeof(cmd), "'%s' replay %s 2>%s", bin ? bin : HEADINGD_BINARY_DIR "/headingd", args, errpath);
	FILE *p = popen(cmd, "r");
	CHECK(p != NULL);
	if (!p)
		return;
	/* the first 512 lines are kept; the rest only drained (parsing hundreds of thousands of
	 * them grew this process, whose size its next popen child inherits until it execs, into
	 * the children's ru_maxrss under ASan) */
	while (fgets(line, sizeof(line), p)) {
		if (r->lines == 512)
			continue;
		json_error_t jerr;
		json_t *obj = json_loads(line, 0, &jerr);
		CHECK_MSG(obj != NULL, "not JSON: %s", line);
		if (obj)
			r->objs[r->lines++] = obj;
	}
	int st = pclose(p);
	r->status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
	FILE *e = fopen(errpath, "r");
	if (e) {
		size_t n = fread(r->err, 1, sizeof(r->err) - 1, e);
		r->err[n] = '\0';
		fclose(e);
	}
	unlink(errpath);
}

static void run_free(struct run *r)
{
	for (size_t i = 0; i < r->lines; i++)
		json_decref(r->objs[i]);
	r->lines = 0;
}

static double num(const json_t *obj, const char *key)
{
	const json_t *v = json_object_get(obj, key);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

static bool is_null(const json_t *obj, const char *key)
{
	return json_is_null(json_object_get(obj, key));
}

static double angle_err(double a, double b)
{
	return fabs(angle_diff_deg(a, b));
}

/* Level, every 10 degrees, one second apart (so the default gates and filters have nothing
 * to object to): default config, no location. */
static void test_level_default_config(const char *dir)
{
	struct pose poses[36];
	char csv[512], args[1024];
	struct run r;

	for (int i = 0; i < 36; i++)
		poses[i] = (struct pose){ 10.0 * i + 5.0, 0.0, 0.0 };
	snprintf(csv, sizeof(csv), "%s/level.csv", dir);
	write_csv(csv, poses, 36, 1.0);
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 36);
	for (size_t i = 0; i < r.lines && i < 36; i++) {
		const json_t *o = r.objs[i];
		CHECK_NEAR(num(o, "t"), (double)i, 1e-9);
		CHECK_MSG(angle_err(num(o, "heading_mag"), poses[i].heading_deg) <= TOL_DEG, "row %zu: %.6f vs %.6f", i,
			  num(o, "heading_mag"), poses[i].heading_deg);
		CHECK_NEAR(num(o, "pitch"), 0, TOL_DEG);
		CHECK_NEAR(num(o, "roll"), 0, TOL_DEG);
		CHECK_NEAR(num(o, "field"), sqrt(20.0 * 20.0 + 45.0 * 45.0), 1e-6);
		CHECK_NEAR(num(o, "dip"), atan2(45.0, 20.0) * DEG_PER_RAD, TOL_DEG);
		CHECK(json_is_true(json_object_get(o, "valid")));
		CHECK(json_array_size(json_object_get(o, "reject")) == 0);
		/* no [location]: true/grid/declination/convergence are null */
		CHECK(is_null(o, "heading_true") && is_null(o, "heading_grid"));
		CHECK(is_null(o, "declination") && is_null(o, "convergence"));
	}
	if (r.lines > 0) {
		/* keys in the documented order */
		static const char *const order[] = { "t", "heading_mag", "heading_true", "heading_grid", "declination",
						     "convergence", "pitch", "roll", "field", "dip", "valid", "reject" };
		const char *key;
		json_t *value;
		size_t k = 0;
		json_object_foreach(r.objs[0], key, value) {
			(void)value;
			if (k < sizeof(order) / sizeof(order[0]))
				CHECK_MSG(!strcmp(key, order[k]), "key %zu is %s, expected %s", k, key, order[k]);
			k++;
		}
	}
	run_free(&r);
}

/* Tilts up to 45 degrees at every quadrant, rows 10 ms apart: the config turns the
 * accelerometer low-pass and the rate gate off so that each row stands alone. */
static void test_tilted(const char *dir)
{
	struct pose poses[96];
	size_t n = 0;
	char csv[512], conf[512], args[1200];
	struct run r;

	for (int h = 0; h < 8; h++)
		for (int t = 0; t < 12; t++) {
			double pitch = (t % 4 - 1.5) * 20.0;   /* -30 .. 30 */
			double roll = ((t / 4) - 1.0) * 45.0;  /* -45, 0, 45 */
			poses[n++] = (struct pose){ 45.0 * h + 7.0, pitch, roll };
		}
	snprintf(csv, sizeof(csv), "%s/tilted.csv", dir);
	write_csv(csv, poses, n, 0.01);
	snprintf(conf, sizeof(conf), "%s/tilted.conf", dir);
	write_file(conf, "[filter]\naccel_lowpass_hz = 0\n[gates]\nrate_enabled = false\nholdoff_s = 0\n");
	snprintf(args, sizeof(args), "--input '%s' --config '%s'", csv, conf);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, n);
	double worst = 0;
	for (size_t i = 0; i < r.lines && i < n; i++) {
		const json_t *o = r.objs[i];
		double e = angle_err(num(o, "heading_mag"), poses[i].heading_deg);
		worst = e > worst || isnan(e) ? e : worst;
		CHECK_NEAR(num(o, "pitch"), poses[i].pitch_deg, TOL_DEG);
		CHECK_NEAR(num(o, "roll"), poses[i].roll_deg, TOL_DEG);
		CHECK(json_is_true(json_object_get(o, "valid")));
	}
	CHECK_MSG(worst <= TOL_DEG, "worst heading error %.6g deg", worst);
	run_free(&r);
}

/* With a [location]: true = magnetic + declination, grid = true - convergence, from the WMM
 * at the site and --date. Nashua, NH in 2026: declination about -13.9 deg. */
static void test_location(const char *dir)
{
	struct pose poses[4] = { { 35.0, 0, 0 }, { 125.0, 0, 0 }, { 215.0, 0, 0 }, { 305.0, 0, 0 } };
	char csv[512], conf[512], args[1200];
	struct run r;

	snprintf(csv, sizeof(csv), "%s/site.csv", dir);
	write_csv(csv, poses, 4, 1.0);
	snprintf(conf, sizeof(conf), "%s/site.conf", dir);
	/* the synthetic field is not Nashua's: field and dip gates off */
	write_file(conf, "[location]\nlatitude_deg = 42.7654\nlongitude_deg = -71.4676\n"
			 "[gates]\nfield_enabled = false\ndip_enabled = false\n");
	snprintf(args, sizeof(args), "--input '%s' --config '%s' --date 2026-06-01", csv, conf);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 4);
	for (size_t i = 0; i < r.lines && i < 4; i++) {
		const json_t *o = r.objs[i];
		double mag = num(o, "heading_mag"), tru = num(o, "heading_true"), grid = num(o, "heading_grid");
		double decl = num(o, "declination"), conv = num(o, "convergence");
		CHECK(angle_err(mag, poses[i].heading_deg) <= TOL_DEG);
		CHECK_MSG(decl > -14.5 && decl < -13.3, "declination %.3f", decl);
		/* zone 19 central meridian is 69 W: Nashua is west of it, so convergence < 0 */
		CHECK_MSG(conv < 0 && conv > -3, "convergence %.3f", conv);
		CHECK(angle_err(tru, mag + decl) <= 1e-6);
		CHECK(angle_err(grid, tru - conv) <= 1e-6);
		CHECK(json_is_true(json_object_get(o, "valid")));
	}
	if (r.lines == 4)
		CHECK_MSG(angle_err(num(r.objs[0], "heading_true"), 21.1) < 0.3, "35 deg magnetic is %.3f true",
			  num(r.objs[0], "heading_true"));
	run_free(&r);
}

/* --calibration: a recording through iron is corrected by a calibration file holding
 * exactly the inverse of that iron (W = S^-1, b); without it the heading is visibly wrong. */
static void test_calibration(const char *dir)
{
	struct pose poses[24];
	char csv[512], cal_path[512], conf[512], args[1600];
	struct run r;
	struct error_info err;

	for (int i = 0; i < 24; i++)
		poses[i] = (struct pose){ 15.0 * i, (i % 3 - 1) * 20.0, (i % 4 - 1.5) * 10.0 };
	snprintf(csv, sizeof(csv), "%s/iron.csv", dir);
	write_csv_iron(csv, poses, 24, 0.01, true);
	snprintf(conf, sizeof(conf), "%s/iron.conf", dir);
	write_file(conf, "[filter]\naccel_lowpass_hz = 0\n[gates]\nrate_enabled = false\nholdoff_s = 0\n");

	struct calibration cal;
	calibration_identity(&cal);
	cal.has_mag = true;
	memcpy(cal.mag.offset, hard_iron_ut, sizeof(cal.mag.offset));
	CHECK_INT_EQ(mat3_invert(soft_iron, cal.mag.matrix), 0);
	cal.field_reference_ut = sqrt(20.0 * 20.0 + 45.0 * 45.0);
	struct calib_file_meta meta;
	memset(&meta, 0, sizeof(meta));
	snprintf(meta.method, sizeof(meta.method), "ellipsoid");
	snprintf(meta.sensor_part, sizeof(meta.sensor_part), "lsm303dlhc");
	meta.sample_count = 24;
	snprintf(cal_path, sizeof(cal_path), "%s/cal.json", dir);
	CHECK_MSG(calib_file_write_path(cal_path, &cal, &meta, &err) == 0, "%s", err.text);

	snprintf(args, sizeof(args), "--input '%s' --config '%s' --calibration '%s'", csv, conf, cal_path);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 24);
	double worst = 0;
	for (size_t i = 0; i < r.lines && i < 24; i++) {
		double e = angle_err(num(r.objs[i], "heading_mag"), poses[i].heading_deg);
		worst = e > worst || isnan(e) ? e : worst;
		CHECK_NEAR(num(r.objs[i], "field"), cal.field_reference_ut, 1e-6);
	}
	CHECK_MSG(worst <= TOL_DEG, "calibrated: worst heading error %.6g deg", worst);
	run_free(&r);

	/* the same recording uncalibrated is tens of degrees off somewhere */
	snprintf(args, sizeof(args), "--input '%s' --config '%s'", csv, conf);
	run_replay(args, &r);
	CHECK_INT_EQ(r.status, 0);
	worst = 0;
	for (size_t i = 0; i < r.lines && i < 24; i++) {
		double e = angle_err(num(r.objs[i], "heading_mag"), poses[i].heading_deg);
		worst = e > worst ? e : worst;
	}
	CHECK_MSG(worst > 10.0, "uncalibrated worst error only %.3g deg: the iron is not in the data", worst);
	run_free(&r);

	/* a damaged calibration file is refused, naming the file */
	write_file(cal_path, "{\"format\": \"headingd-calibration\"");
	snprintf(args, sizeof(args), "--input '%s' --calibration '%s'", csv, cal_path);
	run_replay(args, &r);
	CHECK(r.status != 0);
	CHECK_MSG(strstr(r.err, cal_path) != NULL, "stderr: %s", r.err);
	CHECK_INT_EQ(r.lines, 0);
	run_free(&r);
}

static void test_errors(const char *dir)
{
	char csv[512], args[1200], want[600];
	struct run r;

	snprintf(csv, sizeof(csv), "%s/bad.csv", dir);
	write_file(csv, "# header comment\nt,ax,ay,az,mx,my,mz\n0,0,0,9.8,20,0,-45\n1,0,0,9.8,20,zero,-45\n");
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK(r.status != 0);
	snprintf(want, sizeof(want), "%s:4: column my: 'zero' is not a number", csv);
	CHECK_MSG(strstr(r.err, want) != NULL, "stderr '%s' lacks '%s'", r.err, want);
	CHECK_INT_EQ(r.lines, 0);
	run_free(&r);
	/* half a replay is not a log of the recording: an --output log is removed */
	char log_path[600];
	snprintf(log_path, sizeof(log_path), "%s/bad_headings.lcmlog", dir);
	snprintf(args, sizeof(args), "--input '%s' --output '%s'", csv, log_path);
	run_replay(args, &r);
	CHECK(r.status != 0);
	CHECK_MSG(access(log_path, F_OK) != 0, "%s was left behind", log_path);
	run_free(&r);

	/* mag-only recordings cannot be tilt-compensated */
	snprintf(csv, sizeof(csv), "%s/magonly.csv", dir);
	write_file(csv, "mx,my,mz\n20,0,-45\n");
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK(r.status != 0);
	CHECK_MSG(strstr(r.err, "has no ax,ay,az columns") != NULL, "stderr: %s", r.err);
	run_free(&r);

	/* a bad config names its file and line */
	char conf[512];
	snprintf(conf, sizeof(conf), "%s/bad.conf", dir);
	write_file(conf, "[filter]\naccel_lowpass_hz = -1\n");
	snprintf(csv, sizeof(csv), "%s/level.csv", dir);
	snprintf(args, sizeof(args), "--input '%s' --config '%s'", csv, conf);
	run_replay(args, &r);
	CHECK(r.status != 0);
	snprintf(want, sizeof(want), "%s:2: [filter] accel_lowpass_hz = -1", conf);
	CHECK_MSG(strstr(r.err, want) != NULL, "stderr '%s' lacks '%s'", r.err, want);
	run_free(&r);

	run_replay("", &r);
	CHECK_INT_EQ(r.status, 2);
	CHECK(strstr(r.err, "--input") != NULL);
	run_free(&r);
}

/* Odometry columns: a level robot facing east speeds up at 1 m/s^2 (the accelerometer reads
 * (1, 0, g)); its speed_mps column says so. With the column the engine takes the
 * acceleration out (pitch 0, heading 90, the truth); without it the same samples read
 * pitch asin(1 / |a|) = 5.82 deg and a heading several degrees off (tilt about the north
 * axis, times tan(66 deg)). Rows where speed_mps is empty carry no report. */
static void test_odometry_columns(const char *dir)
{
	const double g = 9.80665, want_pitch = asin(1.0 / hypot(1.0, g)) * DEG_PER_RAD;
	char with[512], without[512], args[1024];
	struct run r;

	snprintf(with, sizeof(with), "%s/odometry.csv", dir);
	snprintf(without, sizeof(without), "%s/no_odometry.csv", dir);
	FILE *fw = fopen(with, "w"), *fo = fopen(without, "w");
	CHECK(fw && fo);
	if (!fw || !fo)
		return;
	fprintf(fw, "t,ax,ay,az,mx,my,mz,speed_mps,yaw_rate_dps\n");
	fprintf(fo, "t,ax,ay,az,mx,my,mz\n");
	for (int i = 0; i < 200; i++) {
		double t = i * 0.01;

		fprintf(fo, "%.2f,1,0,%.5f,0,20,-45\n", t, g);
		if (i % 2 == 0)
			fprintf(fw, "%.2f,1,0,%.5f,0,20,-45,%.4f,nan\n", t, g, 0.5 + t);
		else
			fprintf(fw, "%.2f,1,0,%.5f,0,20,-45,,\n", t, g);
	}
	fclose(fw);
	fclose(fo);

	snprintf(args, sizeof(args), "--input '%s'", with);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 200);
	for (size_t i = 50; i < r.lines && i < 200; i++) {
		CHECK_NEAR(num(r.objs[i], "pitch"), 0.0, 0.01);
		CHECK_NEAR(num(r.objs[i], "roll"), 0.0, 0.01);
		CHECK(angle_err(num(r.objs[i], "heading_mag"), 90.0) <= 0.05);
	}
	run_free(&r);

	snprintf(args, sizeof(args), "--input '%s'", without);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 200);
	if (r.lines == 200) {
		CHECK_NEAR(num(r.objs[199], "pitch"), want_pitch, 0.01);
		CHECK(angle_err(num(r.objs[199], "heading_mag"), 90.0) > 5.0);
	}
	run_free(&r);
}

/* A magnetometer slower than the accelerometer: every level pose is followed by a row with
 * the accel cells filled and the mag cells empty (and one row with accel empty). Those rows
 * are skipped, not an error, stderr counts them, and the headings of the full rows are exact. */
static void test_empty_sensor_rows(const char *dir)
{
	char csv[512], args[1024];
	struct pose poses[12];
	struct run r;
	FILE *f;

	snprintf(csv, sizeof(csv), "%s/slowmag.csv", dir);
	f = fopen(csv, "w");
	CHECK(f != NULL);
	if (!f)
		return;
	fprintf(f, "t,ax,ay,az,mx,my,mz\n");
	for (int i = 0; i < 12; i++) {
		double a[3], m[3];

		poses[i] = (struct pose){ 30.0 * i + 3.0, 0.0, 0.0 };
		pose_readings(&poses[i], a, m);
		fprintf(f, "%d.0,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g\n", i, a[0], a[1], a[2], m[0], m[1], m[2]);
		fprintf(f, "%d.5,%.12g,%.12g,%.12g,,,\n", i, a[0], a[1], a[2]);
	}
	fprintf(f, "12.0,,,,20,0,-45\n");
	fclose(f);
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK_MSG(r.status == 0, "status %d: %s", r.status, r.err);
	CHECK_INT_EQ(r.lines, 12);
	CHECK_MSG(strstr(r.err, "skipped 13 of 25 rows: 12 without a magnetometer reading") != NULL, "stderr: %s",
		  r.err);
	CHECK_MSG(strstr(r.err, "1 without an accelerometer reading") != NULL, "stderr: %s", r.err);
	for (size_t i = 0; i < r.lines && i < 12; i++) {
		CHECK_NEAR(num(r.objs[i], "t"), (double)i, 1e-9);
		CHECK(angle_err(num(r.objs[i], "heading_mag"), poses[i].heading_deg) <= TOL_DEG);
	}
	run_free(&r);
}

/* --format csv: a header naming the JSON's keys in order, then per sample the same values
 * (to the last printed decimal: both are the same fixed-point text), empty where JSON has
 * null, true/false, reject names joined by '|'. */
static void test_format_csv(const char *dir)
{
	char csv[512], args[1024], cmd[2048], line[4096];
	struct pose poses[36];
	struct run r;

	for (int i = 0; i < 36; i++)
		poses[i] = (struct pose){ 10.0 * i + 5.0, 0.0, 0.0 };
	snprintf(csv, sizeof(csv), "%s/level_csv.csv", dir);
	write_csv(csv, poses, 36, 1.0);
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK_INT_EQ(r.lines, 36);

	const char *bin = getenv("HEADINGD_BIN");
	snprintf(cmd, sizeof(cmd), "'%s' replay --input '%s' --format csv", bin ? bin : HEADINGD_BINARY_DIR "/headingd",
		 csv);
	FILE *p = popen(cmd, "r");
	CHECK(p != NULL);
	if (!p) {
		run_free(&r);
		return;
	}
	size_t row = 0, mismatches = 0;
	char header[4096] = "";
	const char *keys[32];
	size_t nkeys = 0;
	while (fgets(line, sizeof(line), p)) {
		line[strcspn(line, "\n")] = '\0';
		if (!header[0]) {
			snprintf(header, sizeof(header), "%s", line);
			for (char *k = strtok(header, ","); k && nkeys < 32; k = strtok(NULL, ","))
				keys[nkeys++] = k;
			continue;
		}
		if (row >= r.lines) {
			row++;
			continue;
		}
		size_t k = 0;
		for (char *cell = line, *comma; k < nkeys; k++, cell = comma + 1) {
			comma = strchr(cell, ',');
			if (comma)
				*comma = '\0';
			const json_t *v = json_object_get(r.objs[row], keys[k]);
			if (json_is_null(v))
				mismatches += cell[0] != '\0';
			else if (json_is_boolean(v))
				mismatches += strcmp(cell, json_is_true(v) ? "true" : "false") != 0;
			else if (json_is_array(v))
				mismatches += json_array_size(v) != 0 || cell[0] != '\0';  /* level, valid: no gates */
			else
				mismatches += strtod(cell, NULL) != json_number_value(v);
			if (!comma)
				break;
		}
		mismatches += k + 1 != nkeys;
		row++;
	}
	int st = pclose(p);
	CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	CHECK_INT_EQ(row, 36);
	CHECK_MSG(mismatches == 0, "%zu CSV cells differ from the JSON", mismatches);
	/* the JSON's keys, in order */
	const char *key;
	json_t *value;
	size_t i = 0;
	if (r.lines > 0)
		json_object_foreach(r.objs[0], key, value) {
			(void)value;
			CHECK_MSG(i < nkeys && !strcmp(key, keys[i]), "column %zu is %s, JSON key %s", i,
				  i < nkeys ? keys[i] : "(none)", key);
			i++;
		}
	CHECK_INT_EQ(i, nkeys);
	run_free(&r);

	run_replay("--input x.csv --format xml", &r);
	CHECK_INT_EQ(r.status, 2);
	CHECK_MSG(strstr(r.err, "--format xml: use json or csv") != NULL, "stderr: %s", r.err);
	run_free(&r);
}

/* Memory does not grow with the recording: replay of 400 000 rows (~45 MB of CSV; the whole
 * file in memory took ~2.2x its size, 88 MB) peaks under 40 MB (getrusage of the child; a
 * release build measures 8 MB, ASan's shadow memory and allocator add ~12 MB), and a bad line
 * at the end is refused naming its line, after the headings of the blocks before it. */
static void test_streaming_memory(const char *dir)
{
	char csv[512], cmd[2048];
	const size_t rows = 400000;
	FILE *f;

	snprintf(csv, sizeof(csv), "%s/long.csv", dir);
	f = fopen(csv, "w");
	CHECK(f != NULL);
	if (!f)
		return;
	fprintf(f, "t,ax,ay,az,mx,my,mz,true_heading_mag,true_pitch,true_roll\n");
	for (size_t i = 0; i < rows; i++)
		fprintf(f, "%.6f,0.0123456,-0.0234567,9.80665,%.7f,0.0012345,-45.123456,12.345678,0.000001,0.000002\n",
			(double)i * 0.01, 20.0 + (double)(i % 1000) * 1e-4);
	fclose(f);
	const char *bin = getenv("HEADINGD_BIN");
	snprintf(cmd, sizeof(cmd), "'%s' replay --input '%s' | wc -l", bin ? bin : HEADINGD_BINARY_DIR "/headingd", csv);
	struct rusage before, after;
	getrusage(RUSAGE_CHILDREN, &before);
	FILE *p = popen(cmd, "r");
	long lines = -1;
	CHECK(p != NULL);
	if (p) {
		CHECK(fscanf(p, "%ld", &lines) == 1);
		pclose(p);
	}
	getrusage(RUSAGE_CHILDREN, &after);
	CHECK_INT_EQ(lines, (long)rows);
	/* ru_maxrss of the children is the largest child's: headingd (wc and sh are small) */
	CHECK_MSG(after.ru_maxrss < 40 * 1024, "replay of %zu rows peaked at %ld KiB", rows, after.ru_maxrss);

	f = fopen(csv, "a");
	if (f) {
		fprintf(f, "4000.0,0,0,9.8,20,zero,-45,,,\n");
		fclose(f);
	}
	struct run r;
	char args[1024], want[600];
	snprintf(args, sizeof(args), "--input '%s'", csv);
	run_replay(args, &r);
	CHECK(r.status != 0);
	snprintf(want, sizeof(want), "%s:%zu: column my: 'zero' is not a number", csv, rows + 2);
	CHECK_MSG(strstr(r.err, want) != NULL, "stderr '%s' lacks '%s'", r.err, want);
	/* read once, in blocks of 4096 rows (cmd_replay.c's REPLAY_BLOCK_ROWS): the bad line's
	 * block prints nothing, the whole blocks before it are printed, each heading right */
	const size_t printed = rows / 4096 * 4096;
	snprintf(want, sizeof(want), "stdout has the %zu headings of the rows before", printed);
	CHECK_MSG(strstr(r.err, want) != NULL, "stderr '%s' lacks '%s'", r.err, want);
	CHECK_INT_EQ(r.lines, 512);   /* run_replay keeps the first 512 */
	for (size_t i = 0; i < r.lines; i++)
		CHECK_NEAR(num(r.objs[i], "t"), (double)i * 0.01, 1e-9);
	run_free(&r);
	snprintf(cmd, sizeof(cmd), "'%s' replay --input '%s' 2>/dev/null | tail -n 1",
		 bin ? bin : HEADINGD_BINARY_DIR "/headingd", csv);
	p = popen(cmd, "r");
	char last[4096] = "";
	CHECK(p != NULL);
	if (p) {
		CHECK(fgets(last, sizeof(last), p) != NULL);
		pclose(p);
	}
	json_t *obj = json_loads(last, 0, NULL);
	CHECK_MSG(obj != NULL, "last line not JSON: %s", last);
	CHECK_NEAR(num(obj, "t"), (double)(printed - 1) * 0.01, 1e-9);
	json_decref(obj);
	unlink(csv);
}

/* An LCM log is streamed too: 400 000 raw_sample_t events (48 MB; read whole, the samples
 * and their times took 104 bytes each, 55 MB with the array's doubling) replay under 30 MB,
 * the bound (release 8.5 MB, ASan ~20 MB),
 * every sample in order, the NaN-magnetometer ones (1 in 1000) skipped and counted; fit
 * reads all of it in the same bound. */
static void test_lcmlog_streaming_memory(const char *dir)
{
	char log_path[512], cmd[2048];
	const size_t rows = 400000;

	CHECK(rows * (sizeof(struct sample) + 2 * sizeof(int64_t)) > 30u * 1024u * 1024u);
	snprintf(log_path, sizeof(log_path), "%s/long.lcmlog", dir);
	lcm_eventlog_t *log = lcm_eventlog_create(log_path, "w");
	CHECK(log != NULL);
	if (!log)
		return;
	static uint8_t data[256];
	for (size_t i = 0; i < rows; i++) {
		headingd_raw_sample_t msg = { .utime = 1700000000000000 + (int64_t)i * 10000,
					      .accel_mps2 = { 0.0123456, -0.0234567, 9.80665 },
					      .mag_ut = { 20.0 + (double)(i % 1000) * 1e-4, 0.0012345, -45.123456 },
					      .temperature_c = NAN };
		if (i % 1000 == 999)
			msg.mag_ut[0] = msg.mag_ut[1] = msg.mag_ut[2] = NAN;
		int len = headingd_raw_sample_t_encode(data, 0, sizeof(data), &msg);
		lcm_eventlog_event_t ev = { .eventnum = (int64_t)i, .timestamp = msg.utime + 500,
					    .channellen = 10, .datalen = len, .channel = (char *)"HEADING_RAW", .data = data };
		ev.channellen = (int32_t)strlen(ev.channel);
		CHECK(len > 0 && lcm_eventlog_write_event(log, &ev) == 0);
	}
	lcm_eventlog_destroy(log);

	const char *bin = getenv("HEADINGD_BIN");
	char errpath[600];
	snprintf(errpath, sizeof(errpath), "%s/long.err", dir);
	/* liblcm allocates each event it reads and the reader frees it: an ASan build's quarantine
	 * of freed memory (up to 256 MB) would be measured instead of what the reader holds */
	const char *asan = "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=1\"";
	snprintf(cmd, sizeof(cmd), "%s '%s' replay --input '%s' 2>'%s' | tail -n 1", asan,
		 bin ? bin : HEADINGD_BINARY_DIR "/headingd", log_path, errpath);
	struct rusage before, after;
	getrusage(RUSAGE_CHILDREN, &before);
	FILE *p = popen(cmd, "r");
	char last[4096] = "";
	CHECK(p != NULL);
	if (p) {
		CHECK(fgets(last, sizeof(last), p) != NULL);
		pclose(p);
	}
	getrusage(RUSAGE_CHILDREN, &after);
	CHECK_MSG(after.ru_maxrss < 30 * 1024, "replay of a %zu-sample log peaked at %ld KiB", rows, after.ru_maxrss);
	json_t *obj = json_loads(last, 0, NULL);
	CHECK_MSG(obj != NULL, "last line not JSON: %s", last);
	/* the last sample is a NaN one: the last heading is the one before it */
	CHECK_NEAR(num(obj, "t"), 1700000000.0 + (double)(rows - 2) * 0.01, 2e-6);
	json_decref(obj);
	FILE *e = fopen(errpath, "r");
	char err[4096] = "", want[200];
	if (e) {
		err[fread(err, 1, sizeof(err) - 1, e)] = '\0';
		fclose(e);
	}
	snprintf(want, sizeof(want), "skipped %zu of %zu rows: %zu without a magnetometer", rows / 1000, rows, rows / 1000);
	CHECK_MSG(strstr(err, want) != NULL, "stderr '%s' lacks '%s'", err, want);

	/* fit reads the same log through (its verdict on a motionless log is not the point) */
	snprintf(cmd, sizeof(cmd), "%s '%s' fit --input '%s' --output '%s/long.cal.json' --max-samples 5000 >/dev/null "
		 "2>'%s'", asan, bin ? bin : HEADINGD_BINARY_DIR "/headingd", log_path, dir, errpath);
	CHECK(system(cmd) != -1);
	getrusage(RUSAGE_CHILDREN, &after);
	CHECK_MSG(after.ru_maxrss < 30 * 1024, "fit of a %zu-sample log peaked at %ld KiB", rows, after.ru_maxrss);
	e = fopen(errpath, "r");
	err[0] = '\0';
	if (e) {
		err[fread(err, 1, sizeof(err) - 1, e)] = '\0';
		fclose(e);
	}
	snprintf(want, sizeof(want), "skipped %zu of %zu rows without a magnetometer", rows / 1000, rows);
	CHECK_MSG(strstr(err, want) != NULL, "stderr '%s' lacks '%s'", err, want);
	snprintf(want, sizeof(want), "%zu rows, more than --max-samples 5000", rows);
	CHECK_MSG(strstr(err, want) != NULL, "stderr '%s' lacks '%s'", err, want);
	unlink(log_path);
}

int main(void)
{
	char dir[] = "/tmp/test_replay_XXXXXX";
	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	test_level_default_config(dir);
	test_tilted(dir);
	test_location(dir);
	test_calibration(dir);
	test_errors(dir);
	test_odometry_columns(dir);
	test_empty_sensor_rows(dir);
	test_format_csv(dir);
	test_streaming_memory(dir);
	test_lcmlog_streaming_memory(dir);

	char cmd[600];
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
