/* daemon_reference: the site's geomagnetic reference into the engine
 * (include/headingd/daemon/daemon_reference.h). */
#include "headingd/daemon/daemon_reference.h"

#include <stddef.h>

#include "headingd/base/clock.h"
#include "headingd/base/error_info.h"
#include "headingd/base/log.h"
#include "headingd/config/site_reference.h"

void daemon_reference_init(struct daemon_reference *r, struct heading_engine *engine, struct daemon_note note)
{
	r->engine = engine;
	r->note = note;
}

void daemon_reference_update(struct daemon_reference *r, const struct config_location *loc, double now_s)
{
	struct heading_reference ref;
	struct error_info err;
	double year = geomag_decimal_year((double)clock_realtime_us() / 1e6);
	double lo, hi;

	r->updated_s = now_s;
	if (loc->has_location && !r->geomag) {
		r->geomag = site_reference_open_model(loc, &err);
		if (!r->geomag) {
			log_error("magnetic model: %s; true and grid headings are unavailable", err.text);
			daemon_note_error(&r->note, err.text);
		}
	}
	if (site_reference_compute(r->geomag, loc, year, &ref, &err) < 0) {
		if (r->geomag) {
			log_error("magnetic model: %s", err.text);
			daemon_note_error(&r->note, err.text);
		}
		heading_engine_set_reference(r->engine, &ref);
		return;
	}
	heading_engine_set_reference(r->engine, &ref);
	if (!ref.has_location)
		return;
	if (ref.outside_model_validity) {
		geomag_validity_years(r->geomag, &lo, &hi);
		log_warning("magnetic model %s is valid for %.1f-%.1f, not %.1f: declination is flagged; "
			    "install a newer model (GEOGRAPHICLIB_MAGNETIC_PATH)",
			    geomag_model_name(r->geomag), lo, hi, year);
	}
	log_info("site %.5f, %.5f: declination %.2f deg, inclination %.2f deg, field %.1f uT, convergence %.2f deg",
		 loc->latitude_deg, loc->longitude_deg, ref.declination_deg, ref.inclination_deg,
		 ref.total_field_ut, ref.convergence_deg);
}

void daemon_reference_close(struct daemon_reference *r)
{
	if (r->geomag)
		geomag_close(r->geomag);
	r->geomag = NULL;
}
