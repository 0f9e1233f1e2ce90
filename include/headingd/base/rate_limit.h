/* rate_limit: at most one event per interval, counting the ones held back, for log lines a
 * client can provoke at will (refusals, denied commands): the log must say it happened
 * without letting a client flood it. Pure (the caller passes the time). */
#ifndef HEADINGD_RATE_LIMIT_H
#define HEADINGD_RATE_LIMIT_H

#include <stdbool.h>

struct rate_limit {
	double interval_s;
	double last_s;              /* when the last event was let through */
	bool started;
	unsigned long held_back;    /* events not let through since then */
};

void rate_limit_init(struct rate_limit *rl, double interval_s);

/* true when this event may be logged; *held_back then gets how many were held back since
 * the last one let through (to say so in the line), and the count starts again. */
bool rate_limit_allow(struct rate_limit *rl, double now_s, unsigned long *held_back);

#endif
