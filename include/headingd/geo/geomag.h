/* geomag: the World Magnetic Model and UTM/UPS grid convergence, through GeographicLib
 * (a thin C wrapper over the C++ MagneticModel and UTMUPS classes; src/geo/geomag.cpp).
 *
 * North references (degrees, clockwise from north):
 *   true = magnetic + declination          (declination east positive)
 *   grid = true - convergence              (convergence as GeographicLib defines it: the
 *                                           bearing of grid north measured clockwise from
 *                                           true north; positive east of the central
 *                                           meridian in the northern hemisphere)
 *
 * Model files are GeographicLib's own format (<dir>/<name>.wmm text metadata plus the
 * little-endian binary <dir>/<name>.wmm.cof). The build converts NOAA's WMM2025.COF
 * (tools/data/wmm/) into it and installs it; a newer model can be dropped into GeographicLib's
 * data path. Search order for the directory, first one holding <name>.wmm wins:
 *   1. the explicit dir argument (then nothing else is tried);
 *   2. $GEOGRAPHICLIB_MAGNETIC_PATH;
 *   3. $GEOGRAPHICLIB_DATA/magnetic;
 *   4. the build tree's converted model, HEADINGD_BUILD_DATADIR/magnetic, only when the
 *      running executable lives inside that build tree;
 *   5. the installed HEADINGD_DATADIR/magnetic (e.g. /usr/local/share/headingd/magnetic);
 *   6. GeographicLib's compiled-in default (MagneticModel::DefaultMagneticPath()).
 * Opening does file I/O; everything after open is pure (no I/O, no globals). */
#ifndef HEADINGD_GEOMAG_H
#define HEADINGD_GEOMAG_H

#include <stdbool.h>

#include "headingd/base/error_info.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GEOMAG_DEFAULT_MODEL "wmm2025"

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

/* UTM/UPS projection of a point (GeographicLib's standard zone choice). */
struct geomag_utm {
	int zone;                  /* 1..60, or 0 for UPS (polar) */
	bool northp;               /* northern hemisphere */
	double easting_m, northing_m;
	double convergence_deg;    /* gamma: grid = true - gamma */
	double scale;              /* point scale factor k */
};

/* name: "wmm2025" (NULL or "" = GEOMAG_DEFAULT_MODEL); dir: NULL or "" to search (see above).
 * Returns NULL with err set (-ENOENT: no directory holds the model, the message lists
 * every directory searched; -EINVAL: the files exist but GeographicLib rejected them). */
struct geomag *geomag_open(const char *name, const char *dir, struct error_info *err);
void geomag_close(struct geomag *model);

/* Model name, directory it was loaded from, description, validity window in decimal years. */
const char *geomag_model_name(const struct geomag *model);
const char *geomag_model_directory(const struct geomag *model);
const char *geomag_model_description(const struct geomag *model);
void geomag_validity_years(const struct geomag *model, double *min_year, double *max_year);

/* Field at latitude/longitude (degrees), height above the WGS84 ellipsoid (metres) and
 * decimal year (2026.5). The validity window is [min_year, max_year). -EINVAL on a
 * latitude outside [-90, 90] or a non-finite argument. */
int geomag_field_at(const struct geomag *model, double lat_deg, double lon_deg, double height_m,
		    double year, struct geomag_field *out, struct error_info *err);

/* UTM/UPS meridian convergence gamma (degrees, as GeographicLib defines it):
 * grid = true - gamma. Also reports the zone (0 = UPS) and hemisphere; zone/northp may be NULL. */
int geomag_grid_convergence(double lat_deg, double lon_deg, double *gamma_deg, int *zone,
			    bool *northp, struct error_info *err);

/* Full UTM/UPS forward projection (easting/northing include the false offsets). */
int geomag_utm_project(double lat_deg, double lon_deg, struct geomag_utm *out,
		       struct error_info *err);

/* Decimal year of a Unix time (UTC), for the model's time argument:
 * year + (seconds since 1 January 00:00) / (seconds in that year). */
double geomag_decimal_year(double unix_time_s);

/* Parse a date into a decimal year: "YYYY-MM-DD" (start of that day, UTC) or a decimal
 * year "2026.5" / "2026". -EINVAL on anything else (bad month/day, trailing text, a year
 * outside 1900..2500). */
int geomag_decimal_year_parse(const char *date, double *year);

#ifdef __cplusplus
}
#endif

#endif
