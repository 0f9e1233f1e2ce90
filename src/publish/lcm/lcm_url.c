/* lcm_url: what an LCM provider URL names, and why lcm_create on it failed
 * (include/headingd/publish/lcm/lcm_url.h). */
#include "headingd/publish/lcm/lcm_url.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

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
	if (plen == 4 && strncmp(url, "memq", 4) == 0)
		return error_info_set(err, -ENOMEM, "lcm_create(%s) failed: out of memory?", url);
	if (plen == 4 && strncmp(url, "file", 4) == 0)
		return error_info_set(err, -EIO,
				      "lcm_create(%s) failed: cannot open the log file: check the path and "
				      "that the daemon may write there", url);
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
