/* test_cmd_fit: `headingd fit` end to end, on the residual limit and on recordings with
 * empty sensor cells.
 *   - one residual limit everywhere: --config's [calibration] max_residual_pct decides (the
 *     AstroPi recording's ellipsoid leaves 3.66 % of the field: rejected at 3 %, accepted at
 *     5 %), and --max-residual on the command line outranks it;
 *   - a tumble through a known hard iron where every other row has its mag cells empty: the
 *     rows are skipped and counted on stderr, the fit recovers the iron (0.3 uT) and the
 *     field (0.5 %);
 *   - the same with --accel and the accelerometer's cells empty on a third of the rows: the
 *     accelerometer fit's skipped rows are counted (stderr, JSON) and its offset recovered. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include <jansson.h>

#include "check.h"

static char dir[] = "/tmp/test_cmd_fit_XXXXXX";
static char out_text[8192], err_text[8192];

static void slurp(const char *path, char *buf, size_t size)
{
	FILE *f = fopen(path, "r");
	size_t n = f ? fread(buf, 1, size - 1, f) : 0;

	buf[n] = '\0';
	if (f)
		fclose(f);
}

/* Run `headingd fit ARGS`; its exit status, stdout and stderr. */
static int fit(const char *args)
{
	const char *bin = getenv("HEADINGD_BIN");
	char cmd[2048], out_path[600], err_path[600];
	int st;

	snprintf(out_path, sizeof(out_path), "%s/stdout", dir);
	snprintf(err_path, sizeof(err_path), "%s/stderr", dir);
	snprintf(cmd, sizeof(cmd), "'%s' fit %s >'%s' 2>'%s'", bin ? bin : HEADINGD_BINARY_DIR "/headingd", args,
		 out_path, err_path);
	st = system(cmd);
	slurp(out_path, out_text, sizeof(out_text));
	slurp(err_path, err_text, sizeof(err_text));
	return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void write_text(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	CHECK(f != NULL);
	if (f) {
		fputs(text, f);
		fclose(f);
	}
}

static void test_residual_limit_from_config(void)
{
	char conf[600], args[1800];
	const char *real = HEADINGD_SHARED_DIR "/data/real/astropi_lsm9ds1_3034.csv";

	snprintf(conf, sizeof(conf), "%s/strict.conf", dir);
	write_text(conf, "[calibration]\nmax_residual_pct = 3\n");
	snprintf(args, sizeof(args), "--input '%s' --output '%s/a.json' --config '%s'", real, dir, conf);
	CHECK_INT_EQ(fit(args), 2);
	CHECK_MSG(strstr(out_text, "exceeds 3.00 %") != NULL, "stdout: %s", out_text);

	snprintf(conf, sizeof(conf), "%s/loose.conf", dir);
	write_text(conf, "[calibration]\nmax_residual_pct = 5\n");
	snprintf(args, sizeof(args), "--input '%s' --output '%s/b.json' --config '%s'", real, dir, conf);
	CHECK_INT_EQ(fit(args), 0);
	CHECK_MSG(strstr(out_text, "verdict: ACCEPTED") != NULL, "stdout: %s", out_text);

	/* The command line outranks the file. */
	snprintf(conf, sizeof(conf), "%s/strict.conf", dir);
	snprintf(args, sizeof(args), "--input '%s' --output '%s/c.json' --config '%s' --max-residual 4", real, dir,
		 conf);
	CHECK_INT_EQ(fit(args), 0);
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;

static double uniform01(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}

/* A uniformly random direction of a field_ut field, through iron_ut. */
static void sphere_point(double field_ut, const double iron_ut[3], double m[3])
{
	double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);

	m[0] = field_ut * rho * cos(phi) + iron_ut[0];
	m[1] = field_ut * rho * sin(phi) + iron_ut[1];
	m[2] = field_ut * z + iron_ut[2];
}

/* dir/name created with the raw CSV header (its path into path), or NULL (a failed check). */
static FILE *csv_create(const char *name, char *path, size_t size)
{
	snprintf(path, size, "%s/%s", dir, name);
	FILE *f = fopen(path, "w");
	CHECK(f != NULL);
	if (f)
		fprintf(f, "t,ax,ay,az,mx,my,mz\n");
	return f;
}

static void test_empty_mag_cells(void)
{
	static const double iron_ut[3] = { 12.0, -30.0, 21.0 };
	const double field_ut = 48.0;
	char csv[600], args[1800];
	json_t *rep;
	json_error_t jerr;
	FILE *f;

	f = csv_create("tumble.csv", csv, sizeof(csv));
	if (!f)
		return;
	for (int i = 0; i < 1200; i++) {
		double m[3];

		sphere_point(field_ut, iron_ut, m);
		if (i % 2)
			fprintf(f, "%.3f,0,0,9.80665,,,\n", i * 0.01);
		else
			fprintf(f, "%.3f,0,0,9.80665,%.6f,%.6f,%.6f\n", i * 0.01, m[0], m[1], m[2]);
	}
	fclose(f);
	snprintf(args, sizeof(args), "--input '%s' --output '%s/t.json' --no-align --json", csv, dir);
	CHECK_MSG(fit(args) == 0, "stderr: %s", err_text);
	CHECK_MSG(strstr(err_text, "skipped 600 of 1200 rows without a magnetometer reading") != NULL, "stderr: %s",
		  err_text);
	rep = json_loads(out_text, 0, &jerr);
	CHECK_MSG(rep != NULL, "not JSON: %s", out_text);
	if (rep) {
		json_t *off = json_object_get(rep, "offset");

		CHECK_INT_EQ(json_integer_value(json_object_get(rep, "samples")), 600);
		for (int a = 0; a < 3; a++)
			CHECK_NEAR(json_number_value(json_array_get(off, a)), iron_ut[a], 0.3);
		CHECK_NEAR(json_number_value(json_object_get(rep, "fitted_field")), field_ut, 0.005 * field_ut);
		json_decref(rep);
	}
	/* A malformed number is still an error naming its line. */
	write_text(csv, "t,ax,ay,az,mx,my,mz\n0,0,0,9.8,,,\n0.01,0,0,9.8,20,4o,-45\n");
	snprintf(args, sizeof(args), "--input '%s' --output '%s/t.json'", csv, dir);
	CHECK_INT_EQ(fit(args), 1);
	CHECK_MSG(strstr(err_text, "tumble.csv:3: column my: '4o' is not a number") != NULL, "stderr: %s", err_text);
}

/* --accel on a tumble where the accelerometer was read on two rows of three (its cells empty
 * on the third): the accelerometer fit skips those 400 rows and says so (stderr, JSON
 * rows_without_accel; rows_without_mag 0) and recovers its offset (0.02 m/s^2) from the
 * other 800; the magnetometer fit uses all 1200. */
static void test_empty_accel_cells(void)
{
	static const double iron_ut[3] = { 12.0, -30.0, 21.0 };
	static const double accel_offset_mps2[3] = { 0.15, -0.25, 0.10 };
	const double field_ut = 48.0, g = 9.80665;
	char csv[600], args[1800];
	json_error_t jerr;
	FILE *f;

	f = csv_create("accel_gaps.csv", csv, sizeof(csv));
	if (!f)
		return;
	for (int i = 0; i < 1200; i++) {
		double m[3], a[3];

		sphere_point(field_ut, iron_ut, m);
		sphere_point(g, accel_offset_mps2, a);
		if (i % 3 == 1)
			fprintf(f, "%.3f,,,,%.6f,%.6f,%.6f\n", i * 0.01, m[0], m[1], m[2]);
		else
			fprintf(f, "%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", i * 0.01, a[0], a[1], a[2], m[0], m[1], m[2]);
	}
	fclose(f);
	snprintf(args, sizeof(args), "--input '%s' --output '%s/a.json' --accel --no-align --json", csv, dir);
	CHECK_MSG(fit(args) == 0, "stderr: %s", err_text);
	CHECK_MSG(strstr(err_text, "the accelerometer fit skipped 400 of 1200 rows without an accelerometer reading") !=
			  NULL, "stderr: %s", err_text);
	CHECK_MSG(strstr(err_text, "without a magnetometer") == NULL, "stderr: %s", err_text);
	json_t *rep = json_loads(out_text, 0, &jerr);
	CHECK_MSG(rep != NULL, "not JSON: %s", out_text);
	if (rep) {
		json_t *off = json_object_get(json_object_get(rep, "accel"), "offset");

		CHECK_INT_EQ(json_integer_value(json_object_get(rep, "rows_without_accel")), 400);
		CHECK_INT_EQ(json_integer_value(json_object_get(rep, "rows_without_mag")), 0);
		CHECK_INT_EQ(json_integer_value(json_object_get(rep, "samples")), 1200);
		CHECK_MSG(json_array_size(off) == 3, "no accel offset: %s", out_text);
		for (int k = 0; k < 3; k++)
			CHECK_NEAR(json_number_value(json_array_get(off, k)), accel_offset_mps2[k], 0.02);
		json_decref(rep);
	}
	/* without --accel the accelerometer's gaps are not the fit's business: nothing said */
	snprintf(args, sizeof(args), "--input '%s' --output '%s/a.json' --no-align", csv, dir);
	CHECK_MSG(fit(args) == 0, "stderr: %s", err_text);
	CHECK_MSG(strstr(err_text, "accelerometer fit skipped") == NULL, "stderr: %s", err_text);
}

/* A recording longer than --max-samples: 60 000 rows of a field of 48 uT through a known hard
 * iron, fitted with --max-samples 5000: the report says it subsampled (JSON "subsampled",
 * "input_rows"; the human report's "subsampled:" line and stderr), the fit uses at most 5000
 * samples and still recovers the iron (0.3 uT) and the field (0.5 %), and a second run
 * writes the same calibration (the reservoir is seeded); with --max-samples 60000 all rows are
 * fitted and "subsampled" is false. */
static void test_subsampled(void)
{
	static const double iron_ut[3] = { -22.0, 8.0, 35.0 };
	const double field_ut = 48.0;
	char csv[600], args[1800], first[8192];
	json_error_t jerr;
	FILE *f;

	snprintf(csv, sizeof(csv), "%s/long.csv", dir);
	f = fopen(csv, "w");
	CHECK(f != NULL);
	if (!f)
		return;
	fprintf(f, "t,mx,my,mz\n");
	for (int i = 0; i < 60000; i++) {
		double m[3];

		sphere_point(field_ut, iron_ut, m);
		fprintf(f, "%.2f,%.6f,%.6f,%.6f\n", i * 0.01, m[0], m[1], m[2]);
	}
	fclose(f);
	snprintf(args, sizeof(args), "--input '%s' --output '%s/s.json' --no-align --json --max-samples 5000", csv,
		 dir);
	CHECK_MSG(fit(args) == 0, "stderr: %s", err_text);
	CHECK_MSG(strstr(err_text, "60000 rows, more than --max-samples 5000: fitting 5000 of them") != NULL,
		  "stderr: %s", err_text);
	json_t *rep = json_loads(out_text, 0, &jerr);
	CHECK_MSG(rep != NULL, "not JSON: %s", out_text);
	if (rep) {
		json_t *off = json_object_get(rep, "offset");
		CHECK(json_is_true(json_object_get(rep, "subsampled")));
		CHECK_INT_EQ(json_integer_value(json_object_get(rep, "input_rows")), 60000);
		CHECK_MSG(json_integer_value(json_object_get(rep, "samples")) <= 5000, "samples %lld",
			  (long long)json_integer_value(json_object_get(rep, "samples")));
		for (int a = 0; a < 3; a++)
			CHECK_NEAR(json_number_value(json_array_get(off, a)), iron_ut[a], 0.3);
		CHECK_NEAR(json_number_value(json_object_get(rep, "fitted_field")), field_ut, 0.005 * field_ut);
		json_decref(rep);
	}
	snprintf(args, sizeof(args), "%s/s.json", dir);
	slurp(args, first, sizeof(first));
	snprintf(args, sizeof(args), "--input '%s' --output '%s/s2.json' --no-align --max-samples 5000", csv, dir);
	CHECK_INT_EQ(fit(args), 0);
	CHECK_MSG(strstr(out_text, "subsampled: 5000 of the 60000 rows") != NULL, "stdout: %s", out_text);
	snprintf(args, sizeof(args), "%s/s2.json", dir);
	char second[8192];
	slurp(args, second, sizeof(second));
	/* the files differ only in their creation time: compare from the calibration on */
	const char *m1 = strstr(first, "\"mag\""), *m2 = strstr(second, "\"mag\"");
	CHECK_MSG(m1 && m2 && !strcmp(m1, m2), "two fits of the same file differ:\n%s\n%s", first, second);

	/* a recording no longer than --max-samples is kept whole, and the report says that too */
	snprintf(args, sizeof(args), "--input '%s' --output '%s/s3.json' --no-align --json --max-samples 60000", csv,
		 dir);
	CHECK_INT_EQ(fit(args), 0);
	rep = json_loads(out_text, 0, &jerr);
	CHECK(rep && json_is_false(json_object_get(rep, "subsampled")) &&
	      json_integer_value(json_object_get(rep, "samples")) == 60000);
	json_decref(rep);
	CHECK_INT_EQ(fit("--input x.csv --output y.json --max-samples 10"), 1);
	CHECK_MSG(strstr(err_text, "--max-samples 10: give a whole number from 100") != NULL, "stderr: %s", err_text);
}

int main(void)
{
	char cmd[600];

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	test_residual_limit_from_config();
	test_empty_mag_cells();
	test_empty_accel_cells();
	test_subsampled();
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
