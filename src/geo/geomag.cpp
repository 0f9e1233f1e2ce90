/* geomag: C wrapper over GeographicLib's MagneticModel and UTMUPS (see include/headingd/geo/geomag.h).
 *
 * Every GeographicLib call is wrapped in try/catch: an exception must never cross into
 * the C callers, so each one becomes an error_info naming the directory and the fix. */
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <unistd.h>

#include <GeographicLib/MagneticModel.hpp>
#include <GeographicLib/UTMUPS.hpp>

extern "C" {
#include "headingd/base/error_info.h"
}
#include "headingd/geo/geomag.h"

struct geomag {
	std::unique_ptr<GeographicLib::MagneticModel> model;
	std::string name;
	std::string directory;
	std::string description;
	double min_year;
	double max_year;
};

namespace {

const char *const fix_hint =
	"build headingd (it converts tools/data/wmm/WMM2025.COF into <build>/data/magnetic), "
	"install it (share/headingd/magnetic), or set GEOGRAPHICLIB_MAGNETIC_PATH to a "
	"directory holding the model's .wmm and .wmm.cof files";

bool file_readable(const std::string &path)
{
	return access(path.c_str(), R_OK) == 0;
}

/* The build tree's model is only trusted for executables built in that tree (tests,
 * tools, ./headingd): an installed daemon must never pick up a stale build directory. */
bool running_from_build_tree(const std::string &build_dir)
{
	char exe[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
	if (n <= 0)
		return false;
	exe[n] = '\0';
	char real_build[PATH_MAX];
	if (!realpath(build_dir.c_str(), real_build))
		return false;
	std::string prefix = std::string(real_build) + "/";
	return std::strncmp(exe, prefix.c_str(), prefix.size()) == 0;
}

std::vector<std::string> search_directories(void)
{
	std::vector<std::string> dirs;
	const char *magnetic_path = std::getenv("GEOGRAPHICLIB_MAGNETIC_PATH");
	if (magnetic_path && *magnetic_path)
		dirs.emplace_back(magnetic_path);
	const char *data = std::getenv("GEOGRAPHICLIB_DATA");
	if (data && *data)
		dirs.emplace_back(std::string(data) + "/magnetic");
	std::string build_data = HEADINGD_BUILD_DATADIR;
	std::string build_dir = build_data.substr(0, build_data.rfind('/'));
	if (running_from_build_tree(build_dir))
		dirs.emplace_back(build_data + "/magnetic");
	dirs.emplace_back(std::string(HEADINGD_DATADIR) + "/magnetic");
	try {
		/* repeats $GEOGRAPHICLIB_MAGNETIC_PATH when set: list each directory once */
		std::string fallback = GeographicLib::MagneticModel::DefaultMagneticPath();
		bool seen = false;
		for (const std::string &d : dirs)
			seen = seen || d == fallback;
		if (!seen)
			dirs.push_back(fallback);
	} catch (...) {
		/* only a bad_alloc could land here; the other candidates still stand */
	}
	return dirs;
}

bool valid_model_name(const char *name)
{
	size_t len = std::strlen(name);
	if (len == 0 || len > 64)
		return false;
	for (size_t i = 0; i < len; i++) {
		char c = name[i];
		bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
			  c == '_' || c == '-' || c == '.';
		if (!ok || (i == 0 && c == '.'))
			return false;
	}
	return true;
}

/* Days from 1970-01-01 to year-month-day (proleptic Gregorian), valid for year >= 1. */
bool is_leap(long year)
{
	return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

long leaps_before(long year) /* leap years in [1, year) */
{
	long y = year - 1;
	return y / 4 - y / 100 + y / 400;
}

int days_in_month(long year, int month)
{
	static const int days[12] = { 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31 };
	return month == 2 && is_leap(year) ? 29 : days[month - 1];
}

long days_from_civil(long year, int month, int day)
{
	long days = 365 * (year - 1970) + (leaps_before(year) - leaps_before(1970));
	for (int m = 1; m < month; m++)
		days += days_in_month(year, m);
	return days + day - 1;
}

bool parse_digits(const char *s, int count, long *value)
{
	long v = 0;
	for (int i = 0; i < count; i++) {
		if (s[i] < '0' || s[i] > '9')
			return false;
		v = 10 * v + (s[i] - '0');
	}
	*value = v;
	return true;
}

const double min_parse_year = 1900.0;
const double max_parse_year = 2500.0;

} // namespace

extern "C" {

struct geomag *geomag_open(const char *name, const char *dir, struct error_info *err)
{
	error_info_clear(err);
	if (!name || !*name)
		name = GEOMAG_DEFAULT_MODEL;
	if (!valid_model_name(name)) {
		error_info_set(err, -EINVAL,
			       "magnetic model name '%s' is not a plain file name: give a name like "
			       "'wmm2025' and put the directory in --model-dir", name);
		return nullptr;
	}
	try {
		std::vector<std::string> dirs;
		if (dir && *dir)
			dirs.emplace_back(dir);
		else
			dirs = search_directories();

		std::string chosen;
		for (const std::string &d : dirs) {
			if (file_readable(d + "/" + name + ".wmm")) {
				chosen = d;
				break;
			}
		}
		if (chosen.empty()) {
			std::string searched;
			for (const std::string &d : dirs)
				searched += (searched.empty() ? "" : ", ") + d;
			error_info_set(err, -ENOENT,
				       "magnetic model %s.wmm not found in %s: %s", name,
				       searched.c_str(), fix_hint);
			return nullptr;
		}

		std::unique_ptr<struct geomag> g(new struct geomag);
		try {
			g->model.reset(new GeographicLib::MagneticModel(name, chosen));
		} catch (const std::exception &e) {
			error_info_set(err, -EINVAL,
				       "magnetic model %s in %s could not be loaded (%s): replace "
				       "%s/%s.wmm and .wmm.cof with a good copy; %s",
				       name, chosen.c_str(), e.what(), chosen.c_str(), name, fix_hint);
			return nullptr;
		}
		g->name = name;
		g->directory = chosen;
		g->description = g->model->Description();
		g->min_year = g->model->MinTime();
		g->max_year = g->model->MaxTime();
		if (!std::isfinite(g->min_year) || !std::isfinite(g->max_year)) {
			error_info_set(err, -EINVAL,
				       "magnetic model %s in %s has no MinTime/MaxTime, so its validity "
				       "window is unknown: add both to %s/%s.wmm", name, chosen.c_str(),
				       chosen.c_str(), name);
			return nullptr;
		}
		return g.release();
	} catch (const std::bad_alloc &) {
		error_info_set(err, -ENOMEM, "out of memory loading magnetic model %s: free memory "
			       "and retry", name);
	} catch (const std::exception &e) {
		error_info_set(err, -EIO, "loading magnetic model %s failed (%s): %s", name, e.what(),
			       fix_hint);
	} catch (...) {
		error_info_set(err, -EIO, "loading magnetic model %s failed: %s", name, fix_hint);
	}
	return nullptr;
}

void geomag_close(struct geomag *model)
{
	delete model;
}

const char *geomag_model_name(const struct geomag *model)
{
	return model->name.c_str();
}

const char *geomag_model_directory(const struct geomag *model)
{
	return model->directory.c_str();
}

const char *geomag_model_description(const struct geomag *model)
{
	return model->description.c_str();
}

void geomag_validity_years(const struct geomag *model, double *min_year, double *max_year)
{
	if (min_year)
		*min_year = model->min_year;
	if (max_year)
		*max_year = model->max_year;
}

int geomag_field_at(const struct geomag *model, double lat_deg, double lon_deg, double height_m,
		    double year, struct geomag_field *out, struct error_info *err)
{
	if (!std::isfinite(lat_deg) || !std::isfinite(lon_deg) || !std::isfinite(height_m) ||
	    !std::isfinite(year))
		return error_info_set(err, -EINVAL, "magnetic field requested at a non-finite "
				      "position or time: check latitude, longitude, height and date");
	if (lat_deg < -90.0 || lat_deg > 90.0)
		return error_info_set(err, -EINVAL, "latitude %.6f is outside [-90, 90]: give "
				      "degrees north (south negative)", lat_deg);
	try {
		double east_nt, north_nt, up_nt, h_nt, f_nt, d_deg, i_deg;
		(*model->model)(year, lat_deg, lon_deg, height_m, east_nt, north_nt, up_nt);
		GeographicLib::MagneticModel::FieldComponents(east_nt, north_nt, up_nt, h_nt, f_nt,
							      d_deg, i_deg);
		out->declination_deg = d_deg;
		out->inclination_deg = i_deg;
		out->total_field_ut = f_nt / 1000.0;
		out->horizontal_field_ut = h_nt / 1000.0;
		out->north_ut = north_nt / 1000.0;
		out->east_ut = east_nt / 1000.0;
		out->down_ut = -up_nt / 1000.0;
		out->in_validity_window = year >= model->min_year && year < model->max_year;
	} catch (const std::exception &e) {
		return error_info_set(err, -EINVAL, "magnetic model %s failed at %.6f, %.6f (%s): "
				      "check the position", model->name.c_str(), lat_deg, lon_deg,
				      e.what());
	} catch (...) {
		return error_info_set(err, -EINVAL, "magnetic model %s failed at %.6f, %.6f: check "
				      "the position", model->name.c_str(), lat_deg, lon_deg);
	}
	return 0;
}

int geomag_utm_project(double lat_deg, double lon_deg, struct geomag_utm *out,
		       struct error_info *err)
{
	if (!std::isfinite(lat_deg) || !std::isfinite(lon_deg) || lat_deg < -90.0 || lat_deg > 90.0)
		return error_info_set(err, -EINVAL, "grid convergence needs a latitude in [-90, 90] "
				      "and a finite longitude, got %.6f, %.6f", lat_deg, lon_deg);
	try {
		int zone = 0;
		bool northp = false;
		double x, y, gamma, k;
		GeographicLib::UTMUPS::Forward(lat_deg, lon_deg, zone, northp, x, y, gamma, k);
		out->zone = zone;
		out->northp = northp;
		out->easting_m = x;
		out->northing_m = y;
		out->convergence_deg = gamma;
		out->scale = k;
	} catch (const std::exception &e) {
		return error_info_set(err, -EINVAL, "UTM/UPS projection failed at %.6f, %.6f (%s): "
				      "check the position", lat_deg, lon_deg, e.what());
	} catch (...) {
		return error_info_set(err, -EINVAL, "UTM/UPS projection failed at %.6f, %.6f: check "
				      "the position", lat_deg, lon_deg);
	}
	return 0;
}

int geomag_grid_convergence(double lat_deg, double lon_deg, double *gamma_deg, int *zone,
			    bool *northp, struct error_info *err)
{
	struct geomag_utm utm{};
	int rc = geomag_utm_project(lat_deg, lon_deg, &utm, err);
	if (rc < 0)
		return rc;
	if (gamma_deg)
		*gamma_deg = utm.convergence_deg;
	if (zone)
		*zone = utm.zone;
	if (northp)
		*northp = utm.northp;
	return 0;
}

double geomag_decimal_year(double unix_time_s)
{
	double days = std::floor(unix_time_s / 86400.0);
	long year = 1970 + static_cast<long>(std::floor(days / 365.2425));
	while (static_cast<double>(days_from_civil(year, 1, 1)) > days)
		year--;
	while (static_cast<double>(days_from_civil(year + 1, 1, 1)) <= days)
		year++;
	double start_s = 86400.0 * static_cast<double>(days_from_civil(year, 1, 1));
	double end_s = 86400.0 * static_cast<double>(days_from_civil(year + 1, 1, 1));
	return static_cast<double>(year) + (unix_time_s - start_s) / (end_s - start_s);
}

int geomag_decimal_year_parse(const char *date, double *year)
{
	if (!date)
		return -EINVAL;
	long y, m, d;
	if (std::strlen(date) == 10 && date[4] == '-' && date[7] == '-' &&
	    parse_digits(date, 4, &y) && parse_digits(date + 5, 2, &m) &&
	    parse_digits(date + 8, 2, &d)) {
		if (y < 1900 || y > 2500 || m < 1 || m > 12 || d < 1 ||
		    d > days_in_month(y, static_cast<int>(m)))
			return -EINVAL;
		long day_of_year = days_from_civil(y, static_cast<int>(m), static_cast<int>(d)) -
				   days_from_civil(y, 1, 1);
		*year = static_cast<double>(y) +
			static_cast<double>(day_of_year) / (is_leap(y) ? 366.0 : 365.0);
		return 0;
	}
	/* A decimal year: digits, optionally '.' and digits, nothing else. */
	const char *p = date;
	int int_digits = 0, frac_digits = 0;
	while (*p >= '0' && *p <= '9') {
		p++;
		int_digits++;
	}
	if (*p == '.') {
		p++;
		while (*p >= '0' && *p <= '9') {
			p++;
			frac_digits++;
		}
		if (frac_digits == 0)
			return -EINVAL;
	}
	if (*p != '\0' || int_digits != 4)
		return -EINVAL;
	double v = std::strtod(date, nullptr);
	if (!(v >= min_parse_year && v <= max_parse_year))
		return -EINVAL;
	*year = v;
	return 0;
}

} // extern "C"
