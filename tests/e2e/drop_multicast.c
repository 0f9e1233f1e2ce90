/* drop_multicast: an LD_PRELOAD shim for test_daemon_motion.sh. Every sendto/sendmsg to an
 * IPv4 multicast address "succeeds" without sending, as when a firewall drops the group's
 * packets on a machine that has a multicast route: LCM's udpm self-test then never sees its
 * own packet. Built by the test with the system compiler. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <netinet/in.h>
#include <sys/socket.h>

static int is_multicast(const struct sockaddr *addr)
{
	return addr && addr->sa_family == AF_INET &&
	       IN_MULTICAST(ntohl(((const struct sockaddr_in *)addr)->sin_addr.s_addr));
}

ssize_t sendto(int fd, const void *buf, size_t len, int flags, const struct sockaddr *addr, socklen_t addrlen)
{
	static ssize_t (*real)(int, const void *, size_t, int, const struct sockaddr *, socklen_t);

	if (!real)
		real = (ssize_t(*)(int, const void *, size_t, int, const struct sockaddr *, socklen_t))dlsym(RTLD_NEXT,
													 "sendto");
	if (is_multicast(addr))
		return (ssize_t)len;
	return real(fd, buf, len, flags, addr, addrlen);
}

ssize_t sendmsg(int fd, const struct msghdr *msg, int flags)
{
	static ssize_t (*real)(int, const struct msghdr *, int);

	if (!real)
		real = (ssize_t(*)(int, const struct msghdr *, int))dlsym(RTLD_NEXT, "sendmsg");
	if (msg && is_multicast((const struct sockaddr *)msg->msg_name)) {
		size_t total = 0;

		for (size_t i = 0; i < msg->msg_iovlen; i++)
			total += msg->msg_iov[i].iov_len;
		return (ssize_t)total;
	}
	return real(fd, msg, flags);
}
