/* test_lcm_url: a bad LCM URL is diagnosed with the reason (no provider, not a multicast
 * address, a bad port or address, an unknown provider named), without opening anything. */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "headingd/publish/lcm/lcm_url.h"

static void test_diagnose(void)
{
	struct error_info err;
	error_info_clear(&err);
	CHECK(lcm_url_diagnose("239.255.76.67", NULL, &err) == -EINVAL);
	CHECK(strstr(err.text, "no provider") != NULL);
	CHECK(lcm_url_diagnose("udpm://10.0.0.1:7667", NULL, &err) == -EINVAL);
	CHECK_MSG(strstr(err.text, "not a multicast address") != NULL, "%s", err.text);
	CHECK(lcm_url_diagnose("udpm://239.255.76.67:99999", NULL, &err) == -EINVAL);
	CHECK(lcm_url_diagnose("udpm://not-an-ip:7667", NULL, &err) == -EINVAL);
	CHECK(lcm_url_diagnose("zmq://x", NULL, &err) == -EPROTONOSUPPORT);
	CHECK_MSG(strstr(err.text, "'zmq'") != NULL, "%s", err.text);
}

int main(void)
{
	test_diagnose();
	return check_exit();
}
