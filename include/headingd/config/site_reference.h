/* site_reference: the geomagnetic reference at the configured site, from the magnetic model:
 * what the heading engine needs for true and grid north and for its field and dip gates
 * (struct heading_reference). Shared by the daemon, `replay` and `fit`; the callers open the
 * model (geomag_open) once and keep it. */
#ifndef HEADINGD_SITE_REFERENCE_H
#define HEADINGD_SITE_REFERENCE_H

#include "headingd/config/config_settings.h"
#include "headingd/base/error_info.h"
#include "headingd/geo/geomag.h"
#include "headingd/engine/heading.h"

/* Open the model the [location] section names (its model and model_dir); NULL with err
 * filled when it cannot be found. */
struct geomag *site_reference_open_model(const struct config_location *loc, struct error_info *err);

/* Fill ref for loc at the decimal year. Without a location: has_location false and the
 * angles NAN (0 returned). With one: 0, or the model's error (ref then has no location).
 * ref->outside_model_validity says whether the year is outside the model's window. */
int site_reference_compute(const struct geomag *model, const struct config_location *loc, double year,
			   struct heading_reference *ref, struct error_info *err);

#endif
