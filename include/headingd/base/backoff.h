/* backoff: when to try again after a failure (sensor absent, LCM without a route).
 * Exponential from initial_s up to max_s, reset on success. Pure: the caller owns the clock. */
#ifndef HEADINGD_BACKOFF_H
#define HEADINGD_BACKOFF_H

#include <stdbool.h>

struct backoff {
	double initial_s;
	double max_s;
	double delay_s;     /* current delay */
	double next_try_s;  /* monotonic time of the next attempt */
	unsigned failures;  /* consecutive failures */
};

void backoff_init(struct backoff *b, double initial_s, double max_s);
/* Record a failure at now_s: schedules the next attempt. */
void backoff_failed(struct backoff *b, double now_s);
/* Record a success: the next failure starts from initial_s again. */
void backoff_succeeded(struct backoff *b);
bool backoff_due(const struct backoff *b, double now_s);

#endif
