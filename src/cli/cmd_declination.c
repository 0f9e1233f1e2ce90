/* cmd_declination: `headingd declination`: the magnetic field and the north references at a
 * place and date, from the World Magnetic Model and the UTM/UPS grid (src/geo/geomag.cpp).
 *
 * true = magnetic + declination; grid = true - convergence. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <jansson.h>

#include "headingd/cli/commands.h"
#include "headingd/geo/geomag.h"

struct declination_options {
	double lat_deg, lon_deg, height_m;
	bool have_lat, have_lon;
	const char *date;        /* NULL: today (UTC) */
	const char *model_name;
	const char *model_dir;
	bool json;
};

static void declination_usage(FILE *out)
{
	fprintf(out,
		"usage: headingd declination --lat LAT --lon LON [--height M] [--date YYYY-MM-DD]\n"
		"                            [--json] [--model NAME] [--model-dir DIR]\n"
		"  --lat, --lon   degrees (north, east positive)\n"
		"  --height       metres above the WGS84 ellipsoid (default 0)\n"
		"  --date         YYYY-MM-DD or a decimal year such as 2026.5 (default today, UTC)\n"
		"  --model        magnetic model name (default %s)\n"
		"  --model-dir    directory holding NAME.wmm and NAME.wmm.cof (default: search\n"
		"                 $GEOGRAPHICLIB_MAGNETIC_PATH, $GEOGRAPHICLIB_DATA/magnetic, the\n"
		"                 build tree, the installed data dir, GeographicLib's default)\n"
		"Prints declination (true = magnetic + declination), inclination, total and\n"
		"horizontal field, north/east/down components and the UTM/UPS grid convergence\n"
		"(grid = true - convergence).\n",
		GEOMAG_DEFAULT_MODEL);
}

static bool parse_number(const char *text, double *value)
{
	char *end;

	errno = 0;
	*value = strtod(text, &end);
	return end != text && *end == '\0' && errno == 0 && isfinite(*value);
}

/* 0 ok, 1 --help printed, 2 usage error (already reported) */
static int declination_parse(int argc, char **argv, struct declination_options *o)
{
	static const struct option options[] = {
		{ "lat", required_argument, NULL, 'a' },
		{ "lon", required_argument, NULL, 'o' },
		{ "height", required_argument, NULL, 'H' },
		{ "date", required_argument, NULL, 'd' },
		{ "json", no_argument, NULL, 'j' },
		{ "model", required_argument, NULL, 'm' },
		{ "model-dir", required_argument, NULL, 'D' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	int opt;

	memset(o, 0, sizeof(*o));
	o->model_name = GEOMAG_DEFAULT_MODEL;
	optind = 1;
	while ((opt = getopt_long(argc, argv, "h", options, NULL)) != -1) {
		switch (opt) {
		case 'a':
			if (!parse_number(optarg, &o->lat_deg) || fabs(o->lat_deg) > 90.0) {
				fprintf(stderr, "headingd declination: --lat '%s' is not a latitude in "
						"[-90, 90] degrees (south negative)\n", optarg);
				return 2;
			}
			o->have_lat = true;
			break;
		case 'o':
			if (!parse_number(optarg, &o->lon_deg) || o->lon_deg < -180.0 ||
			    o->lon_deg > 360.0) {
				fprintf(stderr, "headingd declination: --lon '%s' is not a longitude in "
						"[-180, 360] degrees (west negative)\n", optarg);
				return 2;
			}
			o->have_lon = true;
			break;
		case 'H':
			if (!parse_number(optarg, &o->height_m)) {
				fprintf(stderr, "headingd declination: --height '%s' is not a number of "
						"metres\n", optarg);
				return 2;
			}
			break;
		case 'd': o->date = optarg; break;
		case 'j': o->json = true; break;
		case 'm': o->model_name = optarg; break;
		case 'D': o->model_dir = optarg; break;
		case 'h': declination_usage(stdout); return 1;
		default: declination_usage(stderr); return 2;
		}
	}
	if (optind != argc) {
		fprintf(stderr, "headingd declination: unexpected argument '%s'\n", argv[optind]);
		declination_usage(stderr);
		return 2;
	}
	if (!o->have_lat || !o->have_lon) {
		fprintf(stderr, "headingd declination: --lat and --lon are required\n");
		declination_usage(stderr);
		return 2;
	}
	return 0;
}

static void zone_label(const struct geomag_utm *utm, char *buf, size_t size)
{
	if (utm->zone == 0)
		snprintf(buf, size, "UPS %s", utm->northp ? "N" : "S");
	else
		snprintf(buf, size, "%d%s", utm->zone, utm->northp ? "N" : "S");
}

static int print_json(const struct declination_options *o, const struct geomag *model,
		      const char *date_text, double year, const struct geomag_field *f,
		      const struct geomag_utm *utm)
{
	double min_year, max_year;
	char zone[16];
	json_t *root;
	char *text;

	geomag_validity_years(model, &min_year, &max_year);
	zone_label(utm, zone, sizeof(zone));
	root = json_pack("{s:s, s:s, s:f, s:f, s:f, s:f, s:f, s:s, s:f, s:f, s:f, s:f, s:f, s:f,"
			 " s:f, s:f, s:b, s:f, s:i, s:b, s:s}",
			 "model", geomag_model_name(model),
			 "model_dir", geomag_model_directory(model),
			 "valid_from_year", min_year,
			 "valid_until_year", max_year,
			 "latitude_deg", o->lat_deg,
			 "longitude_deg", o->lon_deg,
			 "height_m", o->height_m,
			 "date", date_text,
			 "decimal_year", year,
			 "declination_deg", f->declination_deg,
			 "inclination_deg", f->inclination_deg,
			 "total_field_ut", f->total_field_ut,
			 "horizontal_field_ut", f->horizontal_field_ut,
			 "north_ut", f->north_ut,
			 "east_ut", f->east_ut,
			 "down_ut", f->down_ut,
			 "declination_flagged", !f->in_validity_window,
			 "convergence_deg", utm->convergence_deg,
			 "utm_zone", utm->zone,
			 "utm_northp", utm->northp,
			 "grid_zone", zone);
	if (!root) {
		fprintf(stderr, "headingd declination: building the JSON output failed (out of memory?)\n");
		return 1;
	}
	text = json_dumps(root, JSON_REAL_PRECISION(10));
	json_decref(root);
	if (!text) {
		fprintf(stderr, "headingd declination: encoding the JSON output failed\n");
		return 1;
	}
	puts(text);
	free(text);
	return 0;
}

static void print_text(const struct declination_options *o, const struct geomag *model,
		       const char *date_text, double year, const struct geomag_field *f,
		       const struct geomag_utm *utm)
{
	double min_year, max_year;
	char zone[16];

	geomag_validity_years(model, &min_year, &max_year);
	zone_label(utm, zone, sizeof(zone));
	printf("model            %s (%s), valid %.1f-%.1f, from %s\n", geomag_model_name(model),
	       geomag_model_description(model), min_year, max_year, geomag_model_directory(model));
	printf("position         %.6f, %.6f, height %.1f m\n", o->lat_deg, o->lon_deg, o->height_m);
	printf("date             %s (%.4f)\n", date_text, year);
	printf("declination      %+.2f deg (%.2f %s)%s   true = magnetic + declination\n",
	       f->declination_deg, fabs(f->declination_deg), f->declination_deg < 0 ? "W" : "E",
	       f->in_validity_window ? "" : "  [FLAGGED: outside the model's validity window]");
	printf("inclination      %+.2f deg\n", f->inclination_deg);
	printf("total_field      %.3f uT\n", f->total_field_ut);
	printf("horizontal_field %.3f uT\n", f->horizontal_field_ut);
	printf("north/east/down  %.3f, %.3f, %.3f uT\n", f->north_ut, f->east_ut, f->down_ut);
	printf("convergence      %+.4f deg (zone %s)   grid = true - convergence\n",
	       utm->convergence_deg, zone);
}

int cmd_declination_main(int argc, char **argv)
{
	struct declination_options o;
	struct error_info err;
	struct geomag_field field;
	struct geomag_utm utm;
	struct geomag *model;
	char date_text[32];
	double year;
	int rc;

	rc = declination_parse(argc, argv, &o);
	if (rc)
		return rc == 1 ? 0 : 2;

	if (o.date) {
		if (geomag_decimal_year_parse(o.date, &year) < 0) {
			fprintf(stderr, "headingd declination: --date '%s' is not YYYY-MM-DD or a "
					"decimal year (1900-2500), e.g. 2026-03-15 or 2026.2\n", o.date);
			return 2;
		}
		snprintf(date_text, sizeof(date_text), "%s", o.date);
	} else {
		time_t now = time(NULL);
		struct tm tm;

		gmtime_r(&now, &tm);
		strftime(date_text, sizeof(date_text), "%Y-%m-%d", &tm);
		year = geomag_decimal_year((double)now);
	}

	model = geomag_open(o.model_name, o.model_dir, &err);
	if (!model) {
		fprintf(stderr, "headingd declination: %s\n", err.text);
		return 1;
	}
	if (geomag_field_at(model, o.lat_deg, o.lon_deg, o.height_m, year, &field, &err) < 0 ||
	    geomag_utm_project(o.lat_deg, o.lon_deg, &utm, &err) < 0) {
		fprintf(stderr, "headingd declination: %s\n", err.text);
		geomag_close(model);
		return 1;
	}
	if (!field.in_validity_window) {
		double min_year, max_year;

		geomag_validity_years(model, &min_year, &max_year);
		fprintf(stderr,
			"headingd declination: warning: %s (%.3f) is outside %s's validity window "
			"%.1f-%.1f: the declination is extrapolated and flagged, and can be off by a "
			"degree or more; install a current model (drop NAME.wmm/.wmm.cof into "
			"$GEOGRAPHICLIB_MAGNETIC_PATH or pass --model/--model-dir)\n",
			date_text, year, geomag_model_name(model), min_year, max_year);
	}
	if (o.json)
		rc = print_json(&o, model, date_text, year, &field, &utm);
	else
		print_text(&o, model, date_text, year, &field, &utm);
	geomag_close(model);
	return rc;
}
