/* backoff: retry schedule (see backoff.h). */
#include "headingd/base/backoff.h"

void backoff_init(struct backoff *b, double initial_s, double max_s)
{
	b->initial_s = initial_s;
	b->max_s = max_s;
	b->delay_s = 0.0;
	b->next_try_s = 0.0;
	b->failures = 0;
}

void backoff_failed(struct backoff *b, double now_s)
{
	b->delay_s = b->failures == 0 ? b->initial_s : b->delay_s * 2.0;
	if (b->delay_s > b->max_s)
		b->delay_s = b->max_s;
	b->failures++;
	b->next_try_s = now_s + b->delay_s;
}

void backoff_succeeded(struct backoff *b)
{
	b->delay_s = 0.0;
	b->failures = 0;
	b->next_try_s = 0.0;
}

bool backoff_due(const struct backoff *b, double now_s)
{
	return b->failures == 0 || now_s >= b->next_try_s;
}
