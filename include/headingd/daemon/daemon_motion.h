/* daemon_motion: the daemon's odometry input. With [motion] channel set, an lcm_motion
 * receiver on the event loop hands each headingd.motion_t report to the heading engine
 * (heading_engine_set_motion), timed by its arrival; `headingd status` shows it under
 * "motion".
 *
 * A leaf of the daemon: it is given the loop to watch its descriptor on, the engine the
 * reports go to and a note for its problems. */
#ifndef HEADINGD_DAEMON_MOTION_H
#define HEADINGD_DAEMON_MOTION_H

#include <jansson.h>
#include <stdbool.h>

#include "headingd/base/event_loop.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/lcm/lcm_motion.h"

struct daemon_motion {
	struct lcm_motion lcm;           /* active when open */
	bool open;
	struct event_loop *loop;
	struct heading_engine *engine;
	struct daemon_note note;
};

/* Before the first open; nothing to undo. */
void daemon_motion_init(struct daemon_motion *m, struct event_loop *loop, struct heading_engine *engine,
			struct daemon_note note);
/* Listen on cfg's channel, on its url or else lcm_url; nothing without a channel. Never
 * fatal: no route = retry. */
void daemon_motion_open(struct daemon_motion *m, const struct config_motion *cfg, const char *lcm_url, double now_s);
void daemon_motion_close(struct daemon_motion *m);
/* Once per sample tick: reconnect when due (and watch the new descriptor). */
void daemon_motion_tick(struct daemon_motion *m, double now_s);
/* {"channel", "url", "state": "off"|"ok"|"retrying: why", "reports", "bad", "age_s",
 *  "corrected"} (new reference); corrected is the engine's count of corrected samples. */
json_t *daemon_motion_status(const struct daemon_motion *m, unsigned long corrected, double now_s);

#endif
