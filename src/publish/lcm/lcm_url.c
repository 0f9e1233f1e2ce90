/* lcm_url: what an LCM provider URL names, and why lcm_create on it failed
 * (include/headingd/publish/lcm/lcm_url.h). */
#include "headingd/publish/lcm/lcm_url.h"

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "headingd/base/clock.h"

/* LCM's own udpm defaults, for the parts a URL leaves out. */
#define LCM_UDPM_DEFAULT_GROUP "239.255.76.67"
#define LCM_UDPM_DEFAULT_PORT 7667

/* Split "udpm://239.255.76.67:7667?ttl=0" into group and port (LCM's defaults fill gaps). */
static int udpm_parse_target(const char *network, struct sockaddr_in *addr)
{
	char group[64] = LCM_UDPM_DEFAULT_GROUP;
	long port = LCM_UDPM_DEFAULT_PORT;
	size_t len = strcspn(network, "?");
	if (len > 0) {
		const char *colon = memchr(network, ':', len);
		size_t glen = colon ? (size_t)(colon - network) : len;
		if (glen >= sizeof(group))
			return -EINVAL;
		if (glen > 0) {
			memcpy(group, network, glen);
			group[glen] = '\0';
		}
		if (colon) {
			char *end = NULL;
			port = strtol(colon + 1, &end, 10);
			if (end != network + len || port <= 0 || port > 65535)
				return -EINVAL;
		}
	}
	memset(addr, 0, sizeof(*addr));
	addr->sin_family = AF_INET;
	addr->sin_port = htons((uint16_t)port);
	if (inet_pton(AF_INET, group, &addr->sin_addr) != 1)
		return -EINVAL;
	return 0;
}

int lcm_url_udpm_target(const char *url, struct sockaddr_in *addr)
{
	if (strncmp(url, "udpm://", 7) != 0)
		return -EINVAL;
	return udpm_parse_target(url + 7, addr);
}

#define LCM_URL_ALLOWED "udpm://GROUP:PORT?ttl=0, memq:// or tcpq://HOST:PORT"
/* SO_RCVBUF beyond this is not a receive buffer but a typo (the kernel caps it anyway). */
#define LCM_URL_RECV_BUF_MAX (1L << 30)

/* A decimal integer from lo to hi, the whole of text[0..len). */
static bool integer_in(const char *text, size_t len, long lo, long hi)
{
	long v = 0;

	if (len == 0 || len > 10 || strspn(text, "0123456789") < len)
		return false;
	for (size_t i = 0; i < len; i++)
		v = v * 10 + (text[i] - '0');
	return v >= lo && v <= hi;
}

static bool word_is(const char *text, size_t len, const char *word)
{
	return strlen(word) == len && strncmp(text, word, len) == 0;
}

/* udpm's "?opt=v&opt=v" (LCM 1.3.1 lcm_udpm.c reads ttl, recv_buf_size, transmit_only). */
static int udpm_check_options(const char *opts, char *why, size_t why_len)
{
	static const char *const names[] = { "ttl", "recv_buf_size", "transmit_only" };
	bool seen[3] = { false, false, false };

	while (*opts) {
		size_t len = strcspn(opts, "&");
		const char *eq = memchr(opts, '=', len);
		size_t nlen = eq ? (size_t)(eq - opts) : len;
		const char *val = eq ? eq + 1 : opts + len;
		size_t vlen = (size_t)(opts + len - val);
		int which = -1;

		for (int i = 0; i < 3; i++)
			if (word_is(opts, nlen, names[i]))
				which = i;
		if (which < 0) {
			snprintf(why, why_len, "udpm option '%.*s' is unknown; valid: ttl, recv_buf_size, transmit_only",
				 (int)nlen, opts);
			return -EINVAL;
		}
		if (seen[which]) {
			snprintf(why, why_len, "udpm option %s is given twice", names[which]);
			return -EINVAL;
		}
		seen[which] = true;
		bool ok = eq && (which == 0   ? integer_in(val, vlen, 0, 255)
				 : which == 1 ? integer_in(val, vlen, 1, LCM_URL_RECV_BUF_MAX)
					      : word_is(val, vlen, "true") || word_is(val, vlen, "false"));
		if (!ok) {
			snprintf(why, why_len, "udpm option %s = '%.*s' is invalid; valid: %s", names[which], (int)vlen, val,
				 which == 0 ? "an integer from 0 to 255" : which == 1 ? "bytes, from 1 to 1073741824"
										 : "true or false");
			return -EINVAL;
		}
		opts += len;
		if (*opts == '&' && *++opts == '\0') {
			snprintf(why, why_len, "the udpm options end with '&'");
			return -EINVAL;
		}
	}
	return 0;
}

/* tcpq://[HOST][:PORT]: a host name or IPv4 address (letters, digits, '.', '-'). */
static int tcpq_check(const char *network, char *why, size_t why_len)
{
	size_t len = strlen(network);
	const char *colon = strchr(network, ':');
	size_t hlen = colon ? (size_t)(colon - network) : len;

	if (strcspn(network, "?") != len) {
		snprintf(why, why_len, "tcpq takes no options; valid: tcpq://HOST:PORT");
		return -EINVAL;
	}
	if (strspn(network, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-") != hlen) {
		snprintf(why, why_len, "tcpq host '%.*s' is not a host name or IPv4 address", (int)hlen, network);
		return -EINVAL;
	}
	if (colon && !integer_in(colon + 1, strlen(colon + 1), 1, 65535)) {
		snprintf(why, why_len, "tcpq port '%s' is not a port from 1 to 65535", colon + 1);
		return -EINVAL;
	}
	return 0;
}

int lcm_url_check(const char *url, char *why, size_t why_len)
{
	const char *sep = strstr(url, "://");
	size_t plen = sep ? (size_t)(sep - url) : 0;
	const char *network = sep ? sep + 3 : "";
	struct sockaddr_in target;

	if (!sep) {
		snprintf(why, why_len, "'%s' names no provider; valid: %s", url, LCM_URL_ALLOWED);
		return -EINVAL;
	}
	for (const char *c = url; *c; c++)
		if ((unsigned char)*c <= ' ' || (unsigned char)*c >= 0x7f) {
			snprintf(why, why_len, "an LCM URL holds no blanks, control or non-ASCII characters");
			return -EINVAL;
		}
	if (word_is(url, plen, "memq")) {
		if (*network) {
			snprintf(why, why_len, "memq takes no address or options; valid: memq://");
			return -EINVAL;
		}
		return 0;
	}
	if (word_is(url, plen, "tcpq"))
		return tcpq_check(network, why, why_len);
	if (!word_is(url, plen, "udpm")) {
		snprintf(why, why_len, "provider '%.*s' is not allowed%s; valid: %s", (int)plen, url,
			 word_is(url, plen, "file") ? " (LCM's file provider writes the file it names)" : "",
			 LCM_URL_ALLOWED);
		return -EINVAL;
	}
	if (udpm_parse_target(network, &target) < 0 || !IN_MULTICAST(ntohl(target.sin_addr.s_addr))) {
		snprintf(why, why_len, "expected udpm://GROUP:PORT with an IPv4 multicast group (224.0.0.0/4) and a "
			 "port from 1 to 65535, e.g. %s", LCM_URL_DEFAULT);
		return -EINVAL;
	}
	const char *q = strchr(network, '?');
	return q ? udpm_check_options(q + 1, why, why_len) : 0;
}

/* Why did lcm_create fail? LCM 1.3.1 only returns NULL (and prints to stderr), so ask the
 * kernel the same question its udpm self-test depends on: is there a route to the group?
 * connect() on a UDP socket sends nothing; it only resolves the route. */
int lcm_url_diagnose(const char *url, const char *fallback, struct error_info *err)
{
	const char *sep = strstr(url, "://");
	if (!sep)
		return error_info_set(err, -EINVAL,
				      "LCM URL '%s' has no provider: use udpm://GROUP:PORT?ttl=0 or memq://", url);
	size_t plen = (size_t)(sep - url);
	const char *network = sep + 3;
	char why[256];
	bool memq_or_tcpq = plen == 4 && (strncmp(url, "memq", 4) == 0 || strncmp(url, "tcpq", 4) == 0);
	if (memq_or_tcpq && lcm_url_check(url, why, sizeof(why)) < 0)
		return error_info_set(err, -EINVAL, "LCM URL '%s': %s", url, why);
	if (plen == 4 && strncmp(url, "memq", 4) == 0)
		return error_info_set(err, -ENOMEM, "lcm_create(%s) failed: out of memory?", url);
	if (plen == 4 && strncmp(url, "file", 4) == 0)
		return error_info_set(err, -EPROTONOSUPPORT,
				      "LCM URL '%s' is refused: the file provider writes the file it names; use "
				      "udpm:// or memq://", url);
	if (plen == 4 && strncmp(url, "tcpq", 4) == 0)
		return error_info_set(err, -ECONNREFUSED,
				      "lcm_create(%s) failed: no tcpq server answering: start lcm-server or "
				      "fix host:port", url);
	if (!(plen == 4 && strncmp(url, "udpm", 4) == 0))
		return error_info_set(err, -EPROTONOSUPPORT,
				      "LCM provider '%.*s' in '%s' is not supported by LCM 1.3.1: use udpm:// "
				      "or memq://", (int)plen, url, url);

	struct sockaddr_in target;
	if (udpm_parse_target(network, &target) < 0)
		return error_info_set(err, -EINVAL,
				      "LCM URL '%s': expected udpm://GROUP:PORT?ttl=0 with an IPv4 multicast "
				      "group (e.g. %s)", url, LCM_URL_DEFAULT);
	char group[INET_ADDRSTRLEN] = "";
	inet_ntop(AF_INET, &target.sin_addr, group, sizeof(group));
	if (!IN_MULTICAST(ntohl(target.sin_addr.s_addr)))
		return error_info_set(err, -EINVAL,
				      "LCM URL '%s': %s is not a multicast address (224.0.0.0/4): use e.g. %s",
				      url, group, LCM_URL_DEFAULT);
	if (lcm_url_check(url, why, sizeof(why)) < 0)
		return error_info_set(err, -EINVAL, "LCM URL '%s': %s", url, why);
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return error_info_set(err, -errno, "LCM: cannot create a UDP socket: %s", strerror(errno));
	int rc = connect(fd, (const struct sockaddr *)&target, sizeof(target));
	int saved = errno;
	close(fd);
	if (rc < 0 && (saved == ENETUNREACH || saved == EHOSTUNREACH))
		return error_info_set(err, -ENETUNREACH,
				      "no multicast route to %s: bring up a network interface or add "
				      "`ip route add 224.0.0.0/4 dev lo`, or %s", group,
				      fallback ? fallback
					       : "set [lcm] url = memq:// for local-only (in-process: no other "
						 "program receives it; the Unix socket still serves clients)");
	if (rc < 0)
		return error_info_set(err, -saved, "LCM: cannot reach multicast group %s: %s", group,
				      strerror(saved));
	return error_info_set(err, -EHOSTUNREACH,
			      "LCM udpm self-test failed on %s: multicast packets to %s:%u are not looped "
			      "back: check that the interface has MULTICAST (`ip link`) and no firewall "
			      "drops UDP port %u, or %s",
			      url, group, (unsigned)ntohs(target.sin_port), (unsigned)ntohs(target.sin_port),
			      fallback ? fallback : "set [lcm] url = memq:// for local-only");
}

int lcm_url_udpm_loopback_probe(const char *url, int timeout_ms)
{
	struct sockaddr_in group, any;
	struct ip_mreq join;
	unsigned char loop = 1, ttl = 0;
	char nonce[64], got[64];
	int one = 1, fd, rc = -EHOSTUNREACH;
	double deadline;

	if (lcm_url_udpm_target(url, &group) < 0)
		return 0;
	fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0)
		return 0;
	memset(&any, 0, sizeof(any));
	any.sin_family = AF_INET;
	any.sin_port = group.sin_port;
	any.sin_addr.s_addr = htonl(INADDR_ANY);
	join.imr_multiaddr = group.sin_addr;
	join.imr_interface.s_addr = htonl(INADDR_ANY);
	/* shared with every LCM instance bound to the port, as LCM binds it */
	setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
#ifdef SO_REUSEPORT
	setsockopt(fd, SOL_SOCKET, SO_REUSEPORT, &one, sizeof(one));
#endif
	if (bind(fd, (const struct sockaddr *)&any, sizeof(any)) < 0 ||
	    setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof(join)) < 0 ||
	    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof(loop)) < 0 ||
	    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl)) < 0) {
		close(fd);
		return 0;
	}
	/* not an LCM packet (no LCM magic): LCM receivers on the group drop it */
	snprintf(nonce, sizeof(nonce), "headingd loopback probe %ld %.9f", (long)getpid(), clock_monotonic_s());
	if (sendto(fd, nonce, strlen(nonce), 0, (const struct sockaddr *)&group, sizeof(group)) < 0) {
		close(fd);
		return -errno;
	}
	deadline = clock_monotonic_s() + timeout_ms * 1e-3;
	for (;;) {
		double left_ms = (deadline - clock_monotonic_s()) * 1e3;
		struct pollfd p = { .fd = fd, .events = POLLIN };
		ssize_t n;

		if (left_ms <= 0.0 || poll(&p, 1, (int)ceil(left_ms)) <= 0)
			break;
		n = recv(fd, got, sizeof(got) - 1, 0);
		if (n == (ssize_t)strlen(nonce) && memcmp(got, nonce, (size_t)n) == 0) {
			rc = 0;
			break;
		}
	}
	close(fd);
	return rc;
}
