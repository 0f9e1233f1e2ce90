/* daemon_motion: the daemon's odometry input. With [motion] channel set, an lcm_motion
 * receiver on the event loop hands each headingd.motion_t report to the heading engine
 * (heading_engine_set_motion), timed by its arrival; `headingd status` shows it under
 * "motion". */
#ifndef HEADINGD_DAEMON_MOTION_H
#define HEADINGD_DAEMON_MOTION_H

#include <jansson.h>

struct daemon_state;

/* After the event loop exists; nothing without a channel. Never fatal: no route = retry. */
void daemon_motion_open(struct daemon_state *d);
void daemon_motion_close(struct daemon_state *d);
/* Once per sample tick: reconnect when due (and watch the new descriptor). */
void daemon_motion_tick(struct daemon_state *d, double now_s);
/* {"channel", "url", "state": "off"|"ok"|"retrying: why", "reports", "bad", "age_s",
 *  "corrected"} (new reference). */
json_t *daemon_motion_status(struct daemon_state *d);

#endif
