/* socket_connection: one client connection's output and end (see socket_connection.h). */
#include "socket_connection.h"

#include <errno.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "headingd/base/log.h"

int socket_connection_update_events(struct socket_server *srv, struct socket_server_client *c)
{
	struct epoll_event ev = { 0 };

	ev.events = (c->read_closed || c->throttled ? 0u : (uint32_t)EPOLLIN) |
		    (c->out_armed ? (uint32_t)EPOLLOUT : 0u);
	ev.data.u64 = socket_connection_event_tag(srv, c);
	return epoll_ctl(srv->epoll_fd, EPOLL_CTL_MOD, c->fd, &ev);
}

void socket_connection_close(struct socket_server *srv, struct socket_server_client *c, bool notify)
{
	uint64_t id = c->peer.client_id;

	if (c->fd < 0)
		return;
	epoll_ctl(srv->epoll_fd, EPOLL_CTL_DEL, c->fd, NULL);
	close(c->fd);
	c->fd = -1;
	c->generation++;
	line_buffer_free(&c->in);
	byte_queue_free(&c->out);
	if (c->peer.watching)
		srv->stats.watchers--;
	if (c->peer.watching && c->peer.raw)
		srv->stats.raw_watchers--;
	memset(&c->peer, 0, sizeof(c->peer));
	srv->stats.clients--;
	srv->stats.closed++;
	if (notify && srv->cb.disconnected)
		srv->cb.disconnected(srv->cb.user, id);
}

/* Queue (or write straight away when nothing is pending, which keeps latency at one
 * syscall). Returns false when the client was dropped. */
bool socket_connection_send(struct socket_server *srv, struct socket_server_client *c, const char *data, size_t len)
{
	if (byte_queue_size(&c->out) == 0) {
		ssize_t n = send(c->fd, data, len, MSG_NOSIGNAL | MSG_DONTWAIT);

		if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
			socket_connection_close(srv, c, true);
			return false;
		}
		if (n > 0) {
			data += n;
			len -= (size_t)n;
		}
		if (len == 0)
			return true;
	}
	if (!byte_queue_push(&c->out, data, len)) {
		/* A reader this far behind is stuck or too slow: dropping it is the only way to
		 * keep its backlog from costing memory and time to everyone else. */
		srv->stats.dropped_slow++;
		log_warning("socket: dropped client %llu (pid %ld, uid %ld): it did not read its messages "
			    "(%zu bytes queued)", (unsigned long long)c->peer.client_id, (long)c->peer.pid,
			    (long)c->peer.uid, byte_queue_size(&c->out));
		socket_connection_close(srv, c, true);
		return false;
	}
	if (!c->out_armed) {
		c->out_armed = true;
		if (socket_connection_update_events(srv, c) < 0) {
			socket_connection_close(srv, c, true);
			return false;
		}
	}
	return true;
}

void socket_connection_flush(struct socket_server *srv, struct socket_server_client *c)
{
	while (byte_queue_size(&c->out) > 0) {
		size_t pending;
		const char *data = byte_queue_peek(&c->out, &pending);
		ssize_t n = send(c->fd, data, pending, MSG_NOSIGNAL | MSG_DONTWAIT);

		if (n < 0) {
			if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
				return;
			socket_connection_close(srv, c, true);
			return;
		}
		byte_queue_consume(&c->out, (size_t)n);
	}
	c->out_armed = false;
	c->throttled = false;   /* all it asked for is out: read its next requests */
	if (c->read_closed && !c->peer.watching) {
		/* Said everything it asked for and hung up its side: done. */
		socket_connection_close(srv, c, true);
		return;
	}
	if (socket_connection_update_events(srv, c) < 0)
		socket_connection_close(srv, c, true);
}
