/* socket_accept: new connections taken into a free slot or turned away (see socket_accept.h). */
#include "socket_accept.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include "headingd/base/clock.h"
#include "headingd/base/log.h"
#include "headingd/publish/socket/socket_admission.h"

#include "socket_connection.h"

#define SERVER_ACCEPTS_PER_EVENT 16

/* Tell a connection we cannot take why, close it, count it and log it (rate-limited: a client
 * can provoke this at will). The client's message says "see its log": here it is. */
static void refuse(struct socket_server *srv, int fd, const struct ucred *cred, const char *message)
{
	char line[320];
	unsigned long held_back;
	int len = snprintf(line, sizeof(line), "{\"class\":\"ERROR\",\"message\":\"%s\"}\n", message);

	/* Best effort: a fresh socket buffer always has room for one short line. */
	if (len > 0 && send(fd, line, (size_t)len, MSG_NOSIGNAL | MSG_DONTWAIT) < 0) {
		/* nothing more to do for a client we are turning away */
	}
	close(fd);
	srv->stats.refused_full++;
	if (rate_limit_allow(&srv->refusal_log, clock_monotonic_s(), &held_back)) {
		if (cred)
			log_warning("socket: refused a connection from uid %ld (pid %ld): %s (%lu more refusals "
				    "not logged; %lu in all)", (long)cred->uid, (long)cred->pid, message, held_back,
				    srv->stats.refused_full);
		else
			log_warning("socket: refused a connection: %s (%lu more refusals not logged; %lu in all)",
				    message, held_back, srv->stats.refused_full);
	}
}

/* Out of descriptors: a pending connection would keep the level-triggered listener readable
 * forever. Free the spare, take the connection, say why and close it, take the spare back. */
static void refuse_without_descriptor(struct socket_server *srv)
{
	int fd;

	close(srv->spare_fd);
	fd = accept4(srv->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
	if (fd >= 0)
		refuse(srv, fd, NULL, "the daemon has no free client slot: it is out of file descriptors; see its log");
	srv->spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
}

static unsigned clients_of_uid(const struct socket_server *srv, uid_t uid)
{
	unsigned i, count = 0;

	for (i = 0; i < srv->cfg.max_clients; i++)
		if (srv->clients[i].fd >= 0 && srv->clients[i].peer.uid == uid)
			count++;
	return count;
}

/* The free slot a new connection may have (socket_admission decides), or NULL with the
 * sentence that says why in why. */
static struct socket_server_client *admit(struct socket_server *srv, int fd, const struct ucred *cred,
					  char *why, size_t why_size)
{
	struct peer_identity id = { .pid = cred->pid, .uid = cred->uid, .gid = cred->gid };
	struct socket_admission_request req = { .uid = cred->uid, .fd = fd };
	struct socket_admission_limits limits = {
		.max_clients = srv->cfg.max_clients,
		.reserved_clients = srv->cfg.reserved_clients,
		.max_clients_per_uid = srv->cfg.max_clients_per_uid,
		.reserved_fds = srv->cfg.reserved_fds,
	};
	struct socket_server_client *slot = NULL;
	struct rlimit lim;
	unsigned i;

	for (i = 0; i < srv->cfg.max_clients; i++)
		if (srv->clients[i].fd < 0 && req.free_slots++ == 0)
			slot = &srv->clients[i];
	if (getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
		req.fd_limit = (unsigned long long)lim.rlim_cur;
	req.of_uid = clients_of_uid(srv, cred->uid);
	switch (socket_admission_decide(&limits, &req, why, why_size)) {
	case SOCKET_ADMISSION_ADMIT:
		return slot;
	case SOCKET_ADMISSION_PRIVILEGED_ONLY:
		/* the group lookup only for a connection that needs it */
		return peer_auth_check(&srv->policy, &id, NULL, 0) ? slot : NULL;
	case SOCKET_ADMISSION_REFUSE:
		break;
	}
	return NULL;
}

void socket_accept_clients(struct socket_server *srv)
{
	int round;

	for (round = 0; round < SERVER_ACCEPTS_PER_EVENT; round++) {
		struct epoll_event ev = { 0 };
		struct ucred cred;
		socklen_t cred_len = sizeof(cred);
		struct socket_server_client *c;
		char why[256];
		int fd = accept4(srv->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);

		if (fd < 0) {
			if ((errno == EMFILE || errno == ENFILE) && srv->spare_fd >= 0)
				refuse_without_descriptor(srv);
			return;
		}
		if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &cred_len) < 0) {
			/* Unknown peer: never authorised, so record "nobody". */
			cred.pid = 0;
			cred.uid = (uid_t)-1;
			cred.gid = (gid_t)-1;
		}
		c = admit(srv, fd, &cred, why, sizeof(why));
		if (!c) {
			refuse(srv, fd, &cred, why);
			continue;
		}
		if (line_buffer_init(&c->in, srv->cfg.max_line_bytes) < 0) {
			close(fd);
			return;
		}
		byte_queue_init(&c->out, srv->cfg.max_output_bytes);
		c->srv = srv;
		c->fd = fd;
		c->read_closed = c->out_armed = c->throttled = c->in_control = false;
		c->last_active_s = clock_monotonic_s();
		c->peer.client_id = srv->next_client_id++;
		c->peer.pid = cred.pid;
		c->peer.uid = cred.uid;
		c->peer.gid = cred.gid;
		ev.events = EPOLLIN;
		ev.data.u64 = socket_connection_event_tag(srv, c);
		if (epoll_ctl(srv->epoll_fd, EPOLL_CTL_ADD, fd, &ev) < 0) {
			close(fd);
			c->fd = -1;
			line_buffer_free(&c->in);
			return;
		}
		srv->stats.clients++;
		srv->stats.accepted++;
		socket_connection_send(srv, c, srv->version_line, srv->version_len);
	}
}
