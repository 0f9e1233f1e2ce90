/* test_geomag: the converted WMM2025 against NOAA's published test values, the UTM/UPS
 * convergence against hand-computed values and its sign along grid lines, the validity
 * window flag, model search and error messages, decimal years, and the CLI end to end. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "check.h"
#include "headingd/geo/geomag.h"

#define MODEL_DIR HEADINGD_BINARY_DIR "/data/magnetic"
#define RAD_PER_DEG (3.14159265358979323846 / 180.0)

/* WMM2025 technical report, test values table (NOAA NCEI / BGS, December 2024): decimal
 * year, height above the WGS84 ellipsoid (km), lat, lon, X, Y, Z (nT), I, D (deg).
 * Rounded to 0.1 nT and 0.01 deg, which sets the tolerances below. */
static const double report_table[][9] = {
	{ 2025.0, 0, 80, 0, 6521.6, 145.9, 54791.5, 83.21, 1.28 },
	{ 2025.0, 0, 0, 120, 39677.8, -109.6, -10580.2, -14.93, -0.16 },
	{ 2025.0, 0, -80, 240, 6117.5, 15751.9, -52022.5, -72.00, 68.78 },
	{ 2025.0, 100, 80, 0, 6216.0, 92.4, 52598.8, 83.26, 0.85 },
	{ 2025.0, 100, 0, 120, 37688.6, -96.2, -10152.1, -15.08, -0.15 },
	{ 2025.0, 100, -80, 240, 5907.6, 14780.3, -49540.7, -72.19, 68.21 },
	{ 2027.5, 0, 80, 0, 6500.8, 294.5, 54869.4, 83.24, 2.59 },
	{ 2027.5, 0, 0, 120, 39701.6, -167.4, -10381.8, -14.65, -0.24 },
	{ 2027.5, 0, -80, 240, 6200.7, 15730.3, -51783.7, -71.92, 68.49 },
	{ 2027.5, 100, 80, 0, 6196.7, 233.8, 52670.5, 83.29, 2.16 },
	{ 2027.5, 100, 0, 120, 37711.5, -148.7, -9969.8, -14.81, -0.23 },
	{ 2027.5, 100, -80, 240, 5984.0, 14760.1, -49317.7, -72.10, 67.93 },
};

/* NOAA's WMM2025_TEST_VALUES.txt (100 random vectors; the first ten): year, height (km),
 * lat, lon, D, I (0.01 deg), H, X, Y, Z, F (nT, given to 1e-6). */
static const double test_values_file[][11] = {
	{ 2025.0, 28, 89, -121, -99.77, 88.47, 1504.298146, -255.388723, -1482.460628, 56194.288771, 56214.419888 },
	{ 2025.0, 65, 43, 93, 0.50, 64.10, 24300.764692, 24299.852822, 210.517066, 50037.923998, 55626.621348 },
	{ 2025.0, 51, -33, 109, -5.49, -67.50, 21838.046477, 21737.778822, -2090.274098, -52710.00392, 57054.752538 },
	{ 2025.5, 6, -36, -137, 20.28, -52.11, 25353.230658, 23781.930678, 8786.698927, -32577.518648, 41280.516301 },
	{ 2025.5, 8, -66, 17, -33.14, -59.55, 18154.870136, 15201.438652, -9925.501123, -30881.123197, 35822.382382 },
	{ 2026.0, 74, -57, 3, -22.51, -58.65, 14362.206593, 13268.119649, -5498.179626, -23576.062921, 27606.226129 },
	{ 2026.0, 62, -14, 99, -1.43, -44.70, 33448.275663, 33437.82863, -835.919473, -33100.922253, 47058.03012 },
	{ 2026.5, 14, 0, 80, -3.10, -17.15, 39489.089663, 39431.415992, -2133.456168, -12188.838466, 41327.424134 },
	{ 2027.0, 37, -66, -5, -17.22, -59.04, 17159.8365, 16390.771268, -5079.626554, -28608.243575, 33360.029814 },
	{ 2027.5, 73, -72, 95, -102.64, -76.49, 13306.747292, -2912.418045, -12984.118939, -55399.217725, 56974.931751 },
};

static void test_report_table(const struct geomag *g)
{
	for (size_t i = 0; i < sizeof(report_table) / sizeof(report_table[0]); i++) {
		const double *t = report_table[i];
		struct geomag_field f;
		struct error_info err;
		double h_nt = hypot(t[4], t[5]), f_nt = hypot(h_nt, t[6]);

		CHECK_INT_EQ(geomag_field_at(g, t[2], t[3], t[1] * 1000.0, t[0], &f, &err), 0);
		/* 0.1 nT rounding: +-0.05, a little margin; H and F combine two rounded values */
		CHECK_NEAR(f.north_ut * 1000.0, t[4], 0.06);
		CHECK_NEAR(f.east_ut * 1000.0, t[5], 0.06);
		CHECK_NEAR(f.down_ut * 1000.0, t[6], 0.06);
		CHECK_NEAR(f.horizontal_field_ut * 1000.0, h_nt, 0.1);
		CHECK_NEAR(f.total_field_ut * 1000.0, f_nt, 0.1);
		CHECK_NEAR(f.inclination_deg, t[7], 0.006);
		CHECK_NEAR(f.declination_deg, t[8], 0.006);
		CHECK(f.in_validity_window);
	}
}

static void test_values_100(const struct geomag *g)
{
	for (size_t i = 0; i < sizeof(test_values_file) / sizeof(test_values_file[0]); i++) {
		const double *t = test_values_file[i];
		struct geomag_field f;
		struct error_info err;

		CHECK_INT_EQ(geomag_field_at(g, t[2], t[3], t[1] * 1000.0, t[0], &f, &err), 0);
		CHECK_NEAR(f.declination_deg, t[4], 0.006);
		CHECK_NEAR(f.inclination_deg, t[5], 0.006);
		/* Same model, two implementations: agreement to 0.01 nT (of ~50000) */
		CHECK_NEAR(f.horizontal_field_ut * 1000.0, t[6], 0.01);
		CHECK_NEAR(f.north_ut * 1000.0, t[7], 0.01);
		CHECK_NEAR(f.east_ut * 1000.0, t[8], 0.01);
		CHECK_NEAR(f.down_ut * 1000.0, t[9], 0.01);
		CHECK_NEAR(f.total_field_ut * 1000.0, t[10], 0.01);
	}
}

/* Issue 3: Nashua NH in 2026: declination about 13.9 deg W, so 35 deg magnetic is about
 * 21.1 deg true (the talk's 14.58 W is an older model's value). */
static void test_nashua(const struct geomag *g)
{
	struct geomag_field f;
	double year = 0.0;

	CHECK_INT_EQ(geomag_decimal_year_parse("2026-01-01", &year), 0);
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, year, &f, NULL), 0);
	CHECK_NEAR(f.declination_deg, -13.9, 0.2);
	CHECK_NEAR(35.0 + f.declination_deg, 21.1, 0.2);
	CHECK(f.in_validity_window);
	/* Internal consistency: tan D = east / north, H and F from the components */
	CHECK_NEAR(atan2(f.east_ut, f.north_ut) / RAD_PER_DEG, f.declination_deg, 1e-9);
	CHECK_NEAR(hypot(f.north_ut, f.east_ut), f.horizontal_field_ut, 1e-9);
	CHECK_NEAR(atan2(f.down_ut, f.horizontal_field_ut) / RAD_PER_DEG, f.inclination_deg, 1e-9);
}

static void test_validity_window(const struct geomag *g)
{
	struct geomag_field f;
	double lo = 0, hi = 0;

	geomag_validity_years(g, &lo, &hi);
	CHECK_NEAR(lo, 2025.0, 1e-12);
	CHECK_NEAR(hi, 2030.0, 1e-12);
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, 2031.0, &f, NULL), 0);
	CHECK(!f.in_validity_window);
	CHECK(isfinite(f.declination_deg)); /* still given, only flagged */
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, 2024.9, &f, NULL), 0);
	CHECK(!f.in_validity_window);
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, 2030.0, &f, NULL), 0);
	CHECK(!f.in_validity_window);
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, 2029.99, &f, NULL), 0);
	CHECK(f.in_validity_window);
	CHECK_INT_EQ(geomag_field_at(g, 42.765, -71.468, 0.0, 2025.0, &f, NULL), 0);
	CHECK(f.in_validity_window);
	CHECK_INT_EQ(geomag_field_at(g, 91.0, 0.0, 0.0, 2026.0, &f, NULL), -EINVAL);
	CHECK_INT_EQ(geomag_field_at(g, NAN, 0.0, 0.0, 2026.0, &f, NULL), -EINVAL);
}

/* On the sphere tan(gamma) = tan(dlon) sin(lat); the ellipsoid changes it by ~1e-6 deg
 * for these offsets, far inside the 0.01 deg tolerance. */
static double spherical_convergence_deg(double lat_deg, double dlon_deg)
{
	return atan(tan(dlon_deg * RAD_PER_DEG) * sin(lat_deg * RAD_PER_DEG)) / RAD_PER_DEG;
}

static void test_convergence_values(void)
{
	static const struct {
		double lat, lon, central_meridian;
		int zone;
		bool northp;
	} points[] = {
		{ 10.0, -68.0, -69.0, 19, true },   /* 1 deg east of CM near the equator */
		{ 45.0, -67.0, -69.0, 19, true },   /* 2 deg east, mid latitude */
		{ 42.765, -71.468, -69.0, 19, true }, /* Nashua: west of CM, negative */
		{ -30.0, 20.0, 21.0, 34, false },   /* southern hemisphere, west of CM: positive */
		{ 0.0, 10.0, 9.0, 32, true },       /* equator: none */
	};
	double gamma;
	int zone;
	bool northp;

	for (size_t i = 0; i < sizeof(points) / sizeof(points[0]); i++) {
		CHECK_INT_EQ(geomag_grid_convergence(points[i].lat, points[i].lon, &gamma, &zone,
						     &northp, NULL), 0);
		CHECK_INT_EQ(zone, points[i].zone);
		CHECK(northp == points[i].northp);
		CHECK_NEAR(gamma, spherical_convergence_deg(points[i].lat,
							    points[i].lon - points[i].central_meridian),
			   0.01);
	}
	/* First-order rule of thumb the brief quotes: gamma ~ dlon * sin(lat), small offsets */
	CHECK_INT_EQ(geomag_grid_convergence(10.0, -68.0, &gamma, NULL, NULL, NULL), 0);
	CHECK_NEAR(gamma, 1.0 * sin(10.0 * RAD_PER_DEG), 0.01);
	/* Polar: UPS, zone 0 */
	CHECK_INT_EQ(geomag_grid_convergence(85.0, 10.0, &gamma, &zone, &northp, NULL), 0);
	CHECK_INT_EQ(zone, 0);
	CHECK(northp);
	CHECK_INT_EQ(geomag_grid_convergence(95.0, 10.0, &gamma, &zone, &northp, NULL), -EINVAL);
}

/* The sign, checked geometrically: step a short way true north (and true east) and read
 * the grid bearing of that step off the projected coordinates. grid = true - gamma. */
static void test_convergence_sign_along_grid_lines(void)
{
	static const double points[][2] = { { 45.0, -66.0 }, { 42.765, -71.468 }, { -30.0, 20.0 },
					    { 60.0, 27.5 } };

	for (size_t i = 0; i < sizeof(points) / sizeof(points[0]); i++) {
		struct geomag_utm p, north, east;
		double lat = points[i][0], lon = points[i][1], step = 1e-4;

		CHECK_INT_EQ(geomag_utm_project(lat, lon, &p, NULL), 0);
		CHECK_INT_EQ(geomag_utm_project(lat + step, lon, &north, NULL), 0);
		CHECK_INT_EQ(geomag_utm_project(lat, lon + step, &east, NULL), 0);
		double grid_of_true_north =
			atan2(north.easting_m - p.easting_m, north.northing_m - p.northing_m) / RAD_PER_DEG;
		double grid_of_true_east =
			atan2(east.easting_m - p.easting_m, east.northing_m - p.northing_m) / RAD_PER_DEG;
		CHECK_NEAR(grid_of_true_north, 0.0 - p.convergence_deg, 1e-3);
		CHECK_NEAR(grid_of_true_east, 90.0 - p.convergence_deg, 1e-3);
		CHECK(fabs(p.convergence_deg) > 0.1); /* the points are off their CMs */
		CHECK_NEAR(p.scale, 1.0, 0.002);
	}
}

static void write_file(const char *path, const void *data, size_t size)
{
	FILE *f = fopen(path, "wb");

	CHECK(f != NULL);
	if (!f)
		return;
	CHECK(fwrite(data, 1, size, f) == size);
	fclose(f);
}

static char *read_file(const char *path, size_t *size)
{
	FILE *f = fopen(path, "rb");
	char *buf;
	long n;

	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	n = ftell(f);
	fseek(f, 0, SEEK_SET);
	buf = malloc((size_t)n + 1);
	if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
		free(buf);
		buf = NULL;
	}
	if (buf)
		buf[n] = '\0';
	fclose(f);
	*size = (size_t)n;
	return buf;
}

static void test_open_errors_and_search(void)
{
	struct error_info err;
	struct geomag *g;
	char tmp[] = "/tmp/test_geomag.XXXXXX";
	char path[512];
	size_t wmm_size = 0, cof_size = 0;
	char *wmm = read_file(MODEL_DIR "/wmm2025.wmm", &wmm_size);
	char *cof = read_file(MODEL_DIR "/wmm2025.wmm.cof", &cof_size);

	CHECK(wmm != NULL && cof != NULL);
	CHECK(mkdtemp(tmp) != NULL);

	/* An explicit directory without the model: a clear error, no fallback */
	g = geomag_open("wmm2025", "/nonexistent-geomag-dir", &err);
	CHECK(g == NULL);
	CHECK_INT_EQ(err.code, -ENOENT);
	CHECK_MSG(strstr(err.text, "/nonexistent-geomag-dir") != NULL, "%s", err.text);
	CHECK_MSG(strstr(err.text, "GEOGRAPHICLIB_MAGNETIC_PATH") != NULL, "%s", err.text);
	CHECK(geomag_open("../etc/passwd", NULL, &err) == NULL && err.code == -EINVAL);

	/* Default search, from the build tree: the converted model */
	unsetenv("GEOGRAPHICLIB_MAGNETIC_PATH");
	unsetenv("GEOGRAPHICLIB_DATA");
	g = geomag_open(NULL, NULL, &err);
	CHECK_MSG(g != NULL, "%s", err.text);
	if (g) {
		CHECK_MSG(strcmp(geomag_model_directory(g), MODEL_DIR) == 0, "%s",
			  geomag_model_directory(g));
		CHECK(strcmp(geomag_model_name(g), "wmm2025") == 0);
		geomag_close(g);
	}
	/* A model name nobody has: the message lists every directory searched */
	g = geomag_open("wmm1999", NULL, &err);
	CHECK(g == NULL && err.code == -ENOENT);
	CHECK_MSG(strstr(err.text, MODEL_DIR) != NULL, "%s", err.text);
	CHECK_MSG(strstr(err.text, "share/headingd/magnetic") != NULL, "%s", err.text);

	/* GEOGRAPHICLIB_MAGNETIC_PATH without the model is skipped; with it, it wins */
	setenv("GEOGRAPHICLIB_MAGNETIC_PATH", tmp, 1);
	g = geomag_open(NULL, NULL, &err);
	CHECK(g != NULL && strcmp(geomag_model_directory(g), MODEL_DIR) == 0);
	geomag_close(g);
	if (wmm && cof) {
		snprintf(path, sizeof(path), "%s/wmm2025.wmm", tmp);
		write_file(path, wmm, wmm_size);
		snprintf(path, sizeof(path), "%s/wmm2025.wmm.cof", tmp);
		write_file(path, cof, cof_size);
		g = geomag_open(NULL, NULL, &err);
		CHECK_MSG(g != NULL, "%s", err.text);
		if (g) {
			CHECK(strcmp(geomag_model_directory(g), tmp) == 0);
			geomag_close(g);
		}
		/* A damaged coefficient file: GeographicLib's exception becomes an error naming
		 * the directory */
		write_file(path, cof, cof_size / 2);
		g = geomag_open("wmm2025", tmp, &err);
		CHECK(g == NULL);
		CHECK_INT_EQ(err.code, -EINVAL);
		CHECK_MSG(strstr(err.text, tmp) != NULL, "%s", err.text);
		/* An ID that does not match the metadata */
		memcpy(cof, "WMM2025B", 8);
		write_file(path, cof, cof_size);
		g = geomag_open("wmm2025", tmp, &err);
		CHECK(g == NULL && err.code == -EINVAL);
		CHECK_MSG(strstr(err.text, "ID") != NULL, "%s", err.text);
		unlink(path);
		snprintf(path, sizeof(path), "%s/wmm2025.wmm", tmp);
		unlink(path);
	}
	unsetenv("GEOGRAPHICLIB_MAGNETIC_PATH");
	rmdir(tmp);
	free(wmm);
	free(cof);
}

static void test_decimal_years(void)
{
	static const char *bad[] = { "2026-02-30", "2026-13-01", "2026-00-10", "2026-1-01",
				     "abc", "2026.", "1800-01-01", "2026-01-01x", "", "-2026",
				     "2026.5.1", "20260101", "2501" };
	double y = 0.0;

	CHECK_INT_EQ(geomag_decimal_year_parse("2026-01-01", &y), 0);
	CHECK_NEAR(y, 2026.0, 1e-12);
	CHECK_INT_EQ(geomag_decimal_year_parse("2025-07-02", &y), 0);
	CHECK_NEAR(y, 2025.0 + 182.0 / 365.0, 1e-12);
	CHECK_INT_EQ(geomag_decimal_year_parse("2024-12-31", &y), 0);   /* leap year */
	CHECK_NEAR(y, 2024.0 + 365.0 / 366.0, 1e-12);
	CHECK_INT_EQ(geomag_decimal_year_parse("2024-02-29", &y), 0);
	CHECK_NEAR(y, 2024.0 + 59.0 / 366.0, 1e-12);
	CHECK_INT_EQ(geomag_decimal_year_parse("2026.5", &y), 0);
	CHECK_NEAR(y, 2026.5, 1e-12);
	CHECK_INT_EQ(geomag_decimal_year_parse("2027", &y), 0);
	CHECK_NEAR(y, 2027.0, 1e-12);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++)
		CHECK_MSG(geomag_decimal_year_parse(bad[i], &y) == -EINVAL, "'%s' accepted", bad[i]);
	CHECK(geomag_decimal_year_parse(NULL, &y) == -EINVAL);

	CHECK_NEAR(geomag_decimal_year(0.0), 1970.0, 1e-12);
	CHECK_NEAR(geomag_decimal_year(1767225600.0), 2026.0, 1e-12);          /* 2026-01-01 */
	CHECK_NEAR(geomag_decimal_year(1719792000.0), 2024.0 + 182.0 / 366.0, 1e-12); /* 2024-07-01 */
	CHECK_NEAR(geomag_decimal_year(1767225599.0), 2026.0, 1e-7);           /* a second before */
	CHECK(geomag_decimal_year(1767225599.0) < 2026.0);
	CHECK_NEAR(geomag_decimal_year(1767225600.0 + 43200.0), 2026.0 + 0.5 / 365.0, 1e-12);
}

/* `headingd declination` end to end: JSON fields, the flag and the stderr warning. */
static json_t *run_cli(const char *args, char *stderr_text, size_t stderr_size)
{
	const char *bin = getenv("HEADINGD_BIN");
	char cmd[1024], errpath[] = "/tmp/test_geomag_stderr.XXXXXX", out[8192];
	json_t *root = NULL;
	size_t n;
	FILE *p;
	int fd;

	stderr_text[0] = '\0';
	if (!bin)
		return NULL;
	fd = mkstemp(errpath);
	if (fd < 0)
		return NULL;
	close(fd);
	snprintf(cmd, sizeof(cmd), "'%s' declination %s 2>'%s'", bin, args, errpath);
	p = popen(cmd, "r");
	if (!p)
		return NULL;
	n = fread(out, 1, sizeof(out) - 1, p);
	out[n] = '\0';
	CHECK_INT_EQ(pclose(p), 0);
	root = json_loads(out, 0, NULL);
	FILE *e = fopen(errpath, "r");
	if (e) {
		n = fread(stderr_text, 1, stderr_size - 1, e);
		stderr_text[n] = '\0';
		fclose(e);
	}
	unlink(errpath);
	return root;
}

static void test_cli(void)
{
	char err[2048];
	json_t *j;

	if (!getenv("HEADINGD_BIN")) {
		printf("HEADINGD_BIN not set: CLI checks skipped\n");
		return;
	}
	j = run_cli("--lat 42.765 --lon -71.468 --date 2026-01-01 --json", err, sizeof(err));
	CHECK_MSG(j != NULL, "no JSON; stderr: %s", err);
	if (j) {
		CHECK_NEAR(json_real_value(json_object_get(j, "declination_deg")), -13.9, 0.2);
		CHECK(json_is_false(json_object_get(j, "declination_flagged")));
		CHECK_NEAR(json_real_value(json_object_get(j, "convergence_deg")),
			   spherical_convergence_deg(42.765, -71.468 + 69.0), 0.01);
		CHECK_INT_EQ(json_integer_value(json_object_get(j, "utm_zone")), 19);
		CHECK(json_real_value(json_object_get(j, "total_field_ut")) > 45.0);
		CHECK(json_real_value(json_object_get(j, "horizontal_field_ut")) > 15.0);
		CHECK(json_object_get(j, "north_ut") && json_object_get(j, "east_ut") &&
		      json_object_get(j, "down_ut") && json_object_get(j, "inclination_deg"));
		json_decref(j);
	}
	CHECK_MSG(strstr(err, "warning") == NULL, "unexpected warning: %s", err);

	j = run_cli("--lat 42.765 --lon -71.468 --date 2031-06-01 --json", err, sizeof(err));
	CHECK(j != NULL);
	if (j) {
		CHECK(json_is_true(json_object_get(j, "declination_flagged")));
		json_decref(j);
	}
	CHECK_MSG(strstr(err, "validity window") != NULL, "stderr: %s", err);
}

/* The converter refuses damaged input instead of writing a wrong model, and converts
 * the shared copy of NOAA's file into exactly the bytes the build produced. */
static int run_converter(const char *input, const char *outdir)
{
	char cmd[1024];

	snprintf(cmd, sizeof(cmd), "'%s/tools/wmm_convert_tool' --input '%s' --output-dir '%s' "
		 ">/dev/null 2>&1", HEADINGD_BINARY_DIR, input, outdir);
	return system(cmd);
}

static void test_converter(void)
{
	char tmp[] = "/tmp/test_geomag_conv.XXXXXX", in[512], out_cof[512], out_wmm[512];
	size_t cof_size = 0, lines = 0, size = 0, built_size = 0, mine_size = 0;
	char *cof = read_file(HEADINGD_SOURCE_DIR "/tools/data/wmm/WMM2025.COF", &cof_size);

	CHECK(cof != NULL && mkdtemp(tmp) != NULL);
	if (!cof)
		return;
	snprintf(in, sizeof(in), "%s/in.COF", tmp);
	snprintf(out_cof, sizeof(out_cof), "%s/wmm2025.wmm.cof", tmp);
	snprintf(out_wmm, sizeof(out_wmm), "%s/wmm2025.wmm", tmp);

	/* Round trip of the committed file: identical to the build's output */
	CHECK_INT_EQ(run_converter(HEADINGD_SOURCE_DIR "/tools/data/wmm/WMM2025.COF", tmp), 0);
	char *built = read_file(MODEL_DIR "/wmm2025.wmm.cof", &built_size);
	char *mine = read_file(out_cof, &mine_size);
	CHECK(built && mine && built_size == mine_size && built_size == 2728 &&
	      memcmp(built, mine, built_size) == 0);
	free(built);
	free(mine);
	unlink(out_cof);
	unlink(out_wmm);

	/* Truncated after 40 lines: no end marker */
	for (size = 0; size < cof_size && lines < 40; size++)
		if (cof[size] == '\n')
			lines++;
	write_file(in, cof, size);
	CHECK(run_converter(in, tmp) != 0);
	CHECK(access(out_wmm, F_OK) != 0);
	/* A row out of order: swap the first two coefficient lines' (n, m) */
	char *row2 = strstr(cof, "\n  1  1");
	CHECK(row2 != NULL);
	if (row2) {
		memcpy(row2 + 1, "  2  1", 6);
		write_file(in, cof, cof_size);
		CHECK(run_converter(in, tmp) != 0);
		CHECK(access(out_wmm, F_OK) != 0);
	}
	/* Not a COF file at all */
	write_file(in, "hello\n", 6);
	CHECK(run_converter(in, tmp) != 0);
	unlink(in);
	rmdir(tmp);
	free(cof);
}

int main(void)
{
	struct error_info err;
	struct geomag *g = geomag_open("wmm2025", MODEL_DIR, &err);

	CHECK_MSG(g != NULL, "%s", err.text);
	if (g) {
		test_report_table(g);
		test_values_100(g);
		test_nashua(g);
		test_validity_window(g);
		geomag_close(g);
	}
	test_convergence_values();
	test_convergence_sign_along_grid_lines();
	test_open_errors_and_search();
	test_decimal_years();
	test_cli();
	test_converter();
	return check_exit();
}
