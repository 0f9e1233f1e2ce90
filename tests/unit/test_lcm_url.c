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

static void expect_refused(const char *url, const char *fragment)
{
	char why[256] = "";

	CHECK_MSG(lcm_url_check(url, why, sizeof(why)) == -EINVAL, "'%s' accepted", url);
	CHECK_MSG(strstr(why, fragment) != NULL, "'%s': '%s' lacks '%s'", url, why, fragment);
}

/* Issue 13 item 1: only udpm, memq and tcpq, with the options LCM reads for them. */
static void test_check(void)
{
	static const char *const good[] = {
		"udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67:7667", "udpm://", "udpm://224.0.0.1:1?ttl=255",
		"udpm://239.255.76.67:7668?ttl=1&recv_buf_size=2097152&transmit_only=true", "memq://",
		"tcpq://localhost:7700", "tcpq://10.0.0.2:7700", "tcpq://",
	};
	char why[256];

	for (size_t i = 0; i < sizeof(good) / sizeof(good[0]); i++)
		CHECK_MSG(lcm_url_check(good[i], why, sizeof(why)) == 0, "'%s' refused: %s", good[i], why);
	expect_refused("file:///etc/passwd?mode=w", "provider 'file' is not allowed (LCM's file provider writes");
	expect_refused("file://x.log", "provider 'file' is not allowed");
	expect_refused("garbage", "'garbage' names no provider");
	expect_refused("", "names no provider");
	expect_refused("zmq://x", "provider 'zmq' is not allowed");
	expect_refused("udpm://10.0.0.1:7667", "IPv4 multicast group");
	expect_refused("udpm://239.255.76.67:0", "IPv4 multicast group");
	expect_refused("udpm://239.255.76.67:70000", "IPv4 multicast group");
	expect_refused("udpm://239.255.76.67:7667?ttl=256", "ttl = '256' is invalid");
	expect_refused("udpm://239.255.76.67:7667?ttl=-1", "ttl = '-1' is invalid");
	expect_refused("udpm://239.255.76.67:7667?ttl", "ttl = '' is invalid");
	expect_refused("udpm://239.255.76.67:7667?ttl=0&ttl=1", "ttl is given twice");
	expect_refused("udpm://239.255.76.67:7667?mode=w", "udpm option 'mode' is unknown");
	expect_refused("udpm://239.255.76.67:7667?ttl=0&", "end with '&'");
	expect_refused("udpm://239.255.76.67:7667?recv_buf_size=0", "recv_buf_size = '0' is invalid");
	expect_refused("udpm://239.255.76.67:7667?transmit_only=yes", "transmit_only = 'yes' is invalid");
	expect_refused("memq://x", "memq takes no address or options");
	expect_refused("memq://?x=1", "memq takes no address or options");
	expect_refused("tcpq://host:7700?x=1", "tcpq takes no options");
	expect_refused("tcpq://ho/st:7700", "is not a host name");
	expect_refused("tcpq://host:0", "not a port from 1 to 65535");
	expect_refused("udpm://239.255.76.67:7667?ttl=0 ", "no blanks");
}

/* The loopback probe asks only about udpm: for another provider (or a URL it cannot read) it
 * must answer "go ahead" at once, so LCM reports the problem itself. Whether a udpm packet
 * comes back is test_daemon_motion's (a private network namespace, and a shim that drops
 * multicast). */
static void test_loopback_probe_other_providers(void)
{
	CHECK_INT_EQ(lcm_url_udpm_loopback_probe("memq://", 50), 0);
	CHECK_INT_EQ(lcm_url_udpm_loopback_probe("tcpq://127.0.0.1:7700", 50), 0);
	CHECK_INT_EQ(lcm_url_udpm_loopback_probe("udpm://not-an-address:7667", 50), 0);
}

int main(void)
{
	test_diagnose();
	test_check();
	test_loopback_probe_other_providers();
	return check_exit();
}
