/* backoff: the retry schedule doubles up to its cap and resets on success. */
#include "check.h"

#include "headingd/base/backoff.h"

int main(void)
{
	struct backoff b;

	backoff_init(&b, 0.25, 2.0);
	CHECK(backoff_due(&b, 0.0));
	backoff_failed(&b, 10.0);
	CHECK_NEAR(b.next_try_s, 10.25, 1e-12);
	CHECK(!backoff_due(&b, 10.2));
	CHECK(backoff_due(&b, 10.25));
	backoff_failed(&b, 10.25); /* 0.5 */
	backoff_failed(&b, 10.75); /* 1.0 */
	backoff_failed(&b, 11.75); /* 2.0 */
	backoff_failed(&b, 13.75); /* capped at 2.0 */
	CHECK_NEAR(b.delay_s, 2.0, 1e-12);
	CHECK_NEAR(b.next_try_s, 15.75, 1e-12);
	CHECK_INT_EQ(b.failures, 5);
	backoff_succeeded(&b);
	CHECK(backoff_due(&b, 0.0));
	backoff_failed(&b, 20.0);
	CHECK_NEAR(b.delay_s, 0.25, 1e-12);
	return check_exit();
}
