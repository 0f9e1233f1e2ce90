/* rate_limit: one event per interval (see include/headingd/base/rate_limit.h). */
#include "headingd/base/rate_limit.h"

void rate_limit_init(struct rate_limit *rl, double interval_s)
{
	rl->interval_s = interval_s;
	rl->last_s = 0.0;
	rl->started = false;
	rl->held_back = 0;
}

bool rate_limit_allow(struct rate_limit *rl, double now_s, unsigned long *held_back)
{
	if (rl->started && now_s - rl->last_s < rl->interval_s) {
		rl->held_back++;
		return false;
	}
	*held_back = rl->held_back;
	rl->held_back = 0;
	rl->last_s = now_s;
	rl->started = true;
	return true;
}
