/* test_rate_limit: one event per interval is let through, the rest are counted and the
 * count is handed over with the next one let through. */
#include "check.h"
#include "headingd/base/rate_limit.h"

int main(void)
{
	struct rate_limit rl;
	unsigned long held = 99, allowed = 0;
	int i;

	rate_limit_init(&rl, 10.0);
	CHECK(rate_limit_allow(&rl, 1000.0, &held));
	CHECK_INT_EQ(held, 0);
	/* 1000 events within the interval (0.009 s apart): none through, all counted */
	for (i = 1; i <= 1000; i++)
		if (rate_limit_allow(&rl, 1000.0 + i * 0.009, &held))
			allowed++;
	CHECK_INT_EQ(allowed, 0);
	CHECK_INT_EQ(rl.held_back, 1000);
	/* the first one after the interval goes through with the count */
	CHECK(rate_limit_allow(&rl, 1010.0, &held));
	CHECK_INT_EQ(held, 1000);
	CHECK(!rate_limit_allow(&rl, 1019.9, &held));
	CHECK(rate_limit_allow(&rl, 1020.0, &held));
	CHECK_INT_EQ(held, 1);
	/* 100 s of one event a second at a 10 s interval: 10 let through */
	rate_limit_init(&rl, 10.0);
	allowed = 0;
	for (i = 0; i < 100; i++)
		if (rate_limit_allow(&rl, (double)i, &held))
			allowed++;
	CHECK_INT_EQ(allowed, 10);
	return check_exit();
}
