/* geomag: the World Magnetic Model and UTM/UPS grid convergence, through GeographicLib
 * (a thin C wrapper over the C++ MagneticModel and UTMUPS classes; src/geomag.cpp).
 *
 * Model files are GeographicLib's own format (<dir>/<name>.wmm + .wmm.cof). Search order
 * for the directory: the explicit dir argument; GeographicLib's GEOGRAPHICLIB_MAGNETIC_PATH,
 * then GEOGRAPHICLIB_DATA/magnetic; the build tree's converted WMM2025; the installed
 * HEADINGD_DATADIR/magnetic; GeographicLib's compiled-in default. Pure after open. */
#ifndef HEADINGD_GEOMAG_H
#define HEADINGD_GEOMAG_H

#include <stdbool.h>

#include "headingd/error_info.h"

struct geomag;

/* The field at a place and time. Angles in degrees, fields in microtesla. */
struct geomag_field {
	double declination_deg;    /* east positive: true = magnetic + declination */
	double inclination_deg;    /* dip, down positive */
	double total_field_ut;
	double horizontal_field_ut;
	double north_ut, east_ut, down_ut;   /* NED components */
	bool in_validity_window;   /* false outside the model's valid years (value still given) */
};

/* name: "wmm2025" (NULL = "wmm2025"); dir: NULL to search. */
struct geomag *geomag_open(const char *name, const char *dir, struct error_info *err);
void geomag_close(struct geomag *model);

/* Model name, directory it was loaded from, validity window in decimal years. */
const char *geomag_model_name(const struct geomag *model);
const char *geomag_model_directory(const struct geomag *model);
void geomag_validity_years(const struct geomag *model, double *min_year, double *max_year);

/* Field at latitude/longitude (degrees), height above the WGS84 ellipsoid (metres) and
 * decimal year (2026.5). */
int geomag_field_at(const struct geomag *model, double lat_deg, double lon_deg, double height_m,
		    double year, struct geomag_field *out, struct error_info *err);

/* UTM/UPS meridian convergence gamma (degrees, as GeographicLib defines it):
 * grid = true - gamma. Also reports the zone (0 = UPS) and hemisphere. */
int geomag_grid_convergence(double lat_deg, double lon_deg, double *gamma_deg, int *zone,
			    bool *northp, struct error_info *err);

/* Decimal year of a Unix time (UTC), for the model's time argument. */
double geomag_decimal_year(double unix_time_s);

/* Parse "YYYY-MM-DD" into a decimal year; -EINVAL on a bad date. */
int geomag_decimal_year_parse(const char *date, double *year);

#endif
