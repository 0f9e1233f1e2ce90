/* socket_connection_read: one client's turn at being read (see socket_connection_read.h). */
#include "socket_connection_read.h"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>

#include "headingd/base/clock.h"
#include "headingd/base/log.h"
#include "headingd/publish/socket/socket_requests.h"

#include "socket_connection.h"

/* A client's budget per event: at most SERVER_REQUESTS_PER_TURN lines out of at most
 * SERVER_READ_CHUNK bytes (socket_server.c bounds the events per dispatch). */
#define SERVER_READ_CHUNK 4096
#define SERVER_REQUESTS_PER_TURN 4

/* The connection a request line came on, as socket_requests' ops see it: the slot and its
 * generation then, so that nothing reaches a connection closed (and maybe reused) while a
 * callback ran. */
struct request_origin {
	struct socket_server *srv;
	struct socket_server_client *c;
	uint32_t generation;
};

static bool origin_send(void *user, const char *data, size_t len)
{
	struct request_origin *o = user;

	return socket_connection_alive(o->c, o->generation) && socket_connection_send(o->srv, o->c, data, len);
}

/* The watcher counts follow each change at once: a client dropped while its reply is sent
 * must find them counting it. */
static void origin_set_watch(void *user, bool enable, bool raw)
{
	struct request_origin *o = user;
	struct socket_peer *peer = &o->c->peer;
	bool was_raw = peer->watching && peer->raw;

	if (enable != peer->watching) {
		if (enable)
			o->srv->stats.watchers++;
		else
			o->srv->stats.watchers--;
	}
	peer->watching = enable;
	peer->raw = enable && raw;
	if (was_raw != peer->raw) {
		if (peer->raw)
			o->srv->stats.raw_watchers++;
		else
			o->srv->stats.raw_watchers--;
	}
}

static const struct socket_line *origin_latest(void *user)
{
	struct request_origin *o = user;

	return o->srv->have_latest && socket_server_state_latest_line(o->srv) ? &o->srv->heading_line : NULL;
}

static const char *origin_status_line(void *user, size_t *len)
{
	struct socket_server *srv = ((struct request_origin *)user)->srv;
	struct socket_status st;
	json_t *obj;

	if (!srv->status_text) {
		socket_status_init(&st);
		if (srv->cb.status)
			srv->cb.status(srv->cb.user, &st);
		st.clients = srv->stats.clients;
		st.watchers = srv->stats.watchers;
		st.clients_dropped = srv->stats.dropped_slow;
		st.clients_refused = srv->stats.refused_full;
		st.clients_idle_closed = srv->stats.idle_closed;
		st.commands_denied = srv->stats.denied;
		obj = socket_protocol_build_status(&st);
		srv->status_text = obj ? socket_protocol_serialize(obj, &srv->status_len) : NULL;
		json_decref(obj);
	}
	*len = srv->status_len;
	return srv->status_text;
}

static json_t *origin_control(void *user, const struct socket_command *cmd)
{
	struct request_origin *o = user;
	/* a copy: the callback may close the connection */
	struct socket_peer peer = o->c->peer;
	json_t *reply = o->srv->cb.control(o->srv->cb.user, cmd, &peer);

	socket_server_state_status_line_forget(o->srv);
	return reply;
}

static const struct socket_request_ops request_ops = {
	.send = origin_send,
	.set_watch = origin_set_watch,
	.latest = origin_latest,
	.status_line = origin_status_line,
	.control = origin_control,
};

static void request_context_init(struct socket_request_context *ctx, struct request_origin *o)
{
	const struct socket_server *srv = o->srv;

	memset(ctx, 0, sizeof(*ctx));
	ctx->peer.pid = o->c->peer.pid;
	ctx->peer.uid = o->c->peer.uid;
	ctx->peer.gid = o->c->peer.gid;
	ctx->policy = &srv->policy;
	ctx->takes_control = srv->cb.control != NULL;
	ctx->version_line = srv->version_line;
	ctx->version_len = srv->version_len;
	ctx->ops = &request_ops;
	ctx->user = o;
}

static void request_count(struct socket_server *srv, const struct socket_peer *peer,
			  enum socket_request_outcome outcome)
{
	unsigned long held_back;

	if (outcome == SOCKET_REQUEST_MALFORMED)
		srv->stats.malformed++;
	if (outcome != SOCKET_REQUEST_DENIED)
		return;
	srv->stats.denied++;
	if (rate_limit_allow(&srv->denied_log, clock_monotonic_s(), &held_back))
		log_warning("socket: denied a state-changing command to client %llu (uid %ld, pid %ld): not root, "
			    "the daemon's user or in [socket] admin_group (%lu more denials not logged; "
			    "%lu in all)", (unsigned long long)peer->client_id, (long)peer->uid, (long)peer->pid,
			    held_back, srv->stats.denied);
}

/* line_buffer sink: the client is alive while these return true. */
static bool client_on_line(void *user, const char *line, size_t len)
{
	struct socket_server_client *c = user;
	struct request_origin origin = { c->srv, c, c->generation };
	struct socket_request_context ctx;
	struct socket_peer peer = c->peer;   /* a copy: the line may close the connection */
	enum socket_request_outcome outcome;

	request_context_init(&ctx, &origin);
	outcome = socket_requests_handle_line(&ctx, line, len);
	request_count(c->srv, &peer, outcome);
	if (!socket_connection_alive(c, origin.generation))
		return false;
	if (outcome == SOCKET_REQUEST_CONTROLLED)
		c->in_control = true;
	return true;
}

/* An over-long line gets one ERROR and is skipped up to its newline; the connection stays. */
static bool client_on_overflow(void *user)
{
	struct socket_server_client *c = user;
	struct request_origin origin = { c->srv, c, c->generation };
	struct socket_request_context ctx;

	request_context_init(&ctx, &origin);
	request_count(c->srv, &c->peer, socket_requests_handle_overflow(&ctx, c->srv->cfg.max_line_bytes));
	return socket_connection_alive(c, origin.generation);
}

/* Bytes of buf up to and including its first newline, or all of them. */
static size_t first_line_bytes(const char *buf, size_t n)
{
	const char *nl = memchr(buf, '\n', n);

	return nl ? (size_t)(nl - buf) + 1 : n;
}

static void client_read_eof(struct socket_server *srv, struct socket_server_client *c)
{
	const struct line_buffer_sink sink = { client_on_line, client_on_overflow, c };

	/* Half-close: a last line without newline still counts, replies still go out; watchers
	 * keep streaming until their socket fails. */
	if (!line_buffer_finish(&c->in, &sink))
		return;
	c->read_closed = true;
	if (byte_queue_size(&c->out) == 0 && !c->peer.watching)
		socket_connection_close(srv, c, true);
	else if (socket_connection_update_events(srv, c) < 0)
		socket_connection_close(srv, c, true);
}

/* One turn of a client: peek at what it sent and take it off the socket one line at a time,
 * at most SERVER_REQUESTS_PER_TURN lines, and none while its output queue is half full (then
 * it is not read again until the queue has drained: throttled, not dropped; what it sent
 * waits in its socket, and once that is full its writes block, which is the back-pressure a
 * pipelining client should feel). */
void socket_connection_read(struct socket_server *srv, struct socket_server_client *c)
{
	const struct line_buffer_sink sink = { client_on_line, client_on_overflow, c };
	char buf[SERVER_READ_CHUNK];
	size_t have, off = 0;
	int lines;
	ssize_t n = recv(c->fd, buf, sizeof(buf), MSG_PEEK | MSG_DONTWAIT);

	if (n < 0) {
		if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
			socket_connection_close(srv, c, true);
		return;
	}
	if (n == 0) {
		client_read_eof(srv, c);
		return;
	}
	have = (size_t)n;
	c->last_active_s = clock_monotonic_s();
	for (lines = 0; lines < SERVER_REQUESTS_PER_TURN && off < have; lines++) {
		size_t len = first_line_bytes(buf + off, have - off);

		if (byte_queue_size(&c->out) >= srv->cfg.max_output_bytes / 2) {
			c->throttled = true;
			if (socket_connection_update_events(srv, c) < 0)
				socket_connection_close(srv, c, true);
			return;
		}
		/* The bytes just peeked, taken for real into the same place. */
		if (recv(c->fd, buf + off, len, MSG_DONTWAIT) != (ssize_t)len) {
			socket_connection_close(srv, c, true);
			return;
		}
		if (!line_buffer_feed(&c->in, buf + off, len, &sink))
			return;
		off += len;
	}
}
