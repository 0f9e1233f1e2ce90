/* daemon_reference: the geomagnetic reference at the configured site (declination,
 * inclination, total field, grid convergence) handed to the heading engine, from the
 * magnetic model opened on first need, and recomputed daily (declination drifts
 * ~0.1 deg/year) and at each reload.
 *
 * A leaf of the daemon: it is given the engine the reference goes to and a note for its
 * problems. */
#ifndef HEADINGD_DAEMON_REFERENCE_H
#define HEADINGD_DAEMON_REFERENCE_H

#include <stdbool.h>

#include "headingd/config/config_settings.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/geo/geomag.h"

#define DAEMON_REFERENCE_MAX_AGE_S 86400.0

struct daemon_reference {
	struct geomag *geomag;          /* NULL until a location asks for it, or when it cannot be had */
	double updated_s;               /* monotonic time of the last update, 0 = never */
	struct heading_engine *engine;
	struct daemon_note note;
};

/* Before the first update; nothing to undo. */
void daemon_reference_init(struct daemon_reference *r, struct heading_engine *engine, struct daemon_note note);

/* Today's reference at loc into the engine (none without a location); a model that cannot be
 * opened or used is logged and noted, and true and grid headings are then unavailable. */
void daemon_reference_update(struct daemon_reference *r, const struct config_location *loc, double now_s);

/* Close the model (a reload may name another site or model path). */
void daemon_reference_close(struct daemon_reference *r);

/* Whether the reference is older than DAEMON_REFERENCE_MAX_AGE_S. Inline: asked once per
 * sample. */
static inline bool daemon_reference_due(const struct daemon_reference *r, double now_s)
{
	return now_s - r->updated_s > DAEMON_REFERENCE_MAX_AGE_S;
}

#endif
