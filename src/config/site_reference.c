/* site_reference: declination, inclination, total field and grid convergence at the site
 * (see site_reference.h). */
#include "headingd/config/site_reference.h"

#include <errno.h>
#include <math.h>
#include <string.h>

struct geomag *site_reference_open_model(const struct config_location *loc, struct error_info *err)
{
	return geomag_open(loc->model, loc->model_dir[0] ? loc->model_dir : NULL, err);
}

int site_reference_compute(const struct geomag *model, const struct config_location *loc, double year,
			   struct heading_reference *ref, struct error_info *err)
{
	struct geomag_field field;
	double convergence_deg;
	int rc;

	memset(ref, 0, sizeof(*ref));
	ref->declination_deg = NAN;
	ref->convergence_deg = NAN;
	ref->inclination_deg = NAN;
	ref->total_field_ut = NAN;
	if (!loc->has_location)
		return 0;
	if (!model)
		return error_info_set(err, -ENOENT, "no magnetic model is open for the site");
	rc = geomag_field_at(model, loc->latitude_deg, loc->longitude_deg, loc->height_m, year, &field, err);
	if (rc == 0)
		rc = geomag_grid_convergence(loc->latitude_deg, loc->longitude_deg, &convergence_deg, NULL, NULL, err);
	if (rc < 0)
		return rc;
	ref->has_location = true;
	ref->declination_deg = field.declination_deg;
	ref->inclination_deg = field.inclination_deg;
	ref->total_field_ut = field.total_field_ut;
	ref->convergence_deg = convergence_deg;
	ref->outside_model_validity = !field.in_validity_window;
	return 0;
}
