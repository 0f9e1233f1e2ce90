/* socket_server: non-blocking Unix-socket server for an epoll loop (see
 * include/headingd/publish/socket/socket_server.h): its life cycle (open, close, the admin
 * group), the dispatch of its epoll events and the idle sweep. Its parts share its structs
 * (socket_server_state.h): accepting connections (socket_accept.c), one connection's reading
 * (socket_connection_read.c) and writing and close (socket_connection.c), the broadcasts
 * (socket_broadcast.c). What a request line does is socket_requests.c's, which the reading
 * calls with a narrow context (socket_requests.h) and which never sees those structs. */
#include "headingd/publish/socket/socket_server.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include "headingd/base/byte_queue.h"
#include "headingd/base/clock.h"
#include "headingd/base/rate_limit.h"
#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_listen.h"
#include "headingd/publish/socket/socket_line.h"

#include "socket_accept.h"
#include "socket_connection.h"
#include "socket_connection_read.h"
#include "socket_server_state.h"

/* Work done per dispatch is bounded so that a flood of requests cannot starve the loop (the
 * sample timer waits behind each dispatch): at most SERVER_EVENTS_PER_DISPATCH events, and a
 * client gets a budget of lines and bytes per event (socket_connection_read.c). What is left
 * stays in its socket, which keeps it readable (epoll is level-triggered): the next dispatch
 * picks it up, after the loop has served its timers. 15 clients pipelining 100 status
 * requests each cost 16 x 4 replies per dispatch at most instead of all 1500 at once. */
#define SERVER_EVENTS_PER_DISPATCH 16
#define SERVER_LISTEN_BACKLOG 16
#define SERVER_LISTEN_TAG 0
#define SERVER_TIMER_TAG UINT64_MAX  /* never a client's: slots stop at 4096 */
#define SERVER_LOG_INTERVAL_S 10.0  /* refusals and denials a client can provoke at will */

void socket_server_config_defaults(struct socket_server_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->path = SOCKET_SERVER_DEFAULT_PATH;
	cfg->mode = 0660;
	cfg->max_clients = 16;
	cfg->max_line_bytes = 4096;
	cfg->max_output_bytes = 65536;
	cfg->idle_timeout_s = 60.0;
	cfg->max_clients_per_uid = 8;
	cfg->reserved_clients = 2;
	cfg->reserved_fds = 32;
}

/* Close the connections that neither watch, nor wait on a command they gave, nor sent
 * anything for idle_timeout_s, after saying why: each holds a slot someone else may need. */
static void close_idle(struct socket_server *srv)
{
	uint64_t expirations;
	double now = clock_monotonic_s();
	unsigned i;

	if (read(srv->timer_fd, &expirations, sizeof(expirations)) < 0) {
		/* spurious wake-up: sweep anyway */
	}
	for (i = 0; i < srv->cfg.max_clients; i++) {
		struct socket_server_client *c = &srv->clients[i];
		char line[256];
		int len;

		if (c->fd < 0 || c->peer.watching || c->in_control || byte_queue_size(&c->out) > 0 ||
		    now - c->last_active_s < srv->cfg.idle_timeout_s)
			continue;
		len = snprintf(line, sizeof(line), "{\"class\":\"ERROR\",\"message\":\"closing this connection: idle "
			       "for %.0f s, neither watching nor asking ([socket] idle_timeout_s)\"}\n",
			       srv->cfg.idle_timeout_s);
		if (send(c->fd, line, (size_t)len, MSG_NOSIGNAL | MSG_DONTWAIT) < 0) {
			/* closing it either way */
		}
		srv->stats.idle_closed++;
		socket_connection_close(srv, c, true);
	}
}

int socket_server_dispatch(struct socket_server *srv)
{
	struct epoll_event events[SERVER_EVENTS_PER_DISPATCH];
	int n, i;

	socket_server_state_status_line_forget(srv);
	n = epoll_wait(srv->epoll_fd, events, SERVER_EVENTS_PER_DISPATCH, 0);
	if (n < 0)
		return errno == EINTR ? 0 : -errno;
	for (i = 0; i < n; i++) {
		uint64_t tag = events[i].data.u64;
		uint32_t slot = (uint32_t)(tag & 0xffffffffu);
		uint32_t generation = (uint32_t)(tag >> 32);
		struct socket_server_client *c;

		if (tag == SERVER_LISTEN_TAG) {
			socket_accept_clients(srv);
			continue;
		}
		if (tag == SERVER_TIMER_TAG) {
			close_idle(srv);
			continue;
		}
		if (slot == 0 || slot > srv->cfg.max_clients)
			continue;
		c = &srv->clients[slot - 1];
		/* Closed earlier in this batch (maybe reused): the event belongs to the old one. */
		if (!socket_connection_alive(c, generation))
			continue;
		if (events[i].events & (EPOLLERR | EPOLLHUP)) {
			socket_connection_close(srv, c, true);
			continue;
		}
		if (events[i].events & EPOLLIN)
			socket_connection_read(srv, c);
		if (socket_connection_alive(c, generation) && (events[i].events & EPOLLOUT))
			socket_connection_flush(srv, c);
	}
	return n;
}

int socket_server_send(struct socket_server *srv, uint64_t client_id, const json_t *obj)
{
	unsigned i;

	for (i = 0; i < srv->cfg.max_clients; i++) {
		struct socket_server_client *c = &srv->clients[i];

		if (c->fd >= 0 && c->peer.client_id == client_id) {
			size_t len;
			char *line = socket_protocol_serialize(obj, &len);
			bool ok;

			if (!line)
				return -ENOMEM;
			c->last_active_s = clock_monotonic_s();
			ok = socket_connection_send(srv, c, line, len);
			free(line);
			return ok ? 0 : -ENOENT;
		}
	}
	return -ENOENT;
}

int socket_server_fd(const struct socket_server *srv)
{
	return srv->epoll_fd;
}

void socket_server_get_stats(const struct socket_server *srv, struct socket_server_stats *stats)
{
	*stats = srv->stats;
}

size_t socket_server_list_clients(const struct socket_server *srv, struct socket_peer *out, size_t max)
{
	size_t count = 0;
	unsigned i;

	for (i = 0; i < srv->cfg.max_clients; i++) {
		if (srv->clients[i].fd < 0)
			continue;
		if (count < max)
			out[count] = srv->clients[i].peer;
		count++;
	}
	return count;
}

static char *dup_or_null(const char *text)
{
	return text && text[0] ? strdup(text) : NULL;
}

static int resolve_admin(const char *admin_group, struct peer_auth_policy *policy, struct error_info *err)
{
	gid_t gid;
	int rc;

	policy->has_admin_group = false;
	if (!admin_group || !admin_group[0])
		return 0;
	rc = peer_auth_resolve_group(admin_group, &gid, err);
	if (rc < 0)
		return error_info_prefix(err, "admin_group");
	policy->has_admin_group = true;
	policy->admin_gid = gid;
	return 0;
}

int socket_server_set_admin_group(struct socket_server *srv, const char *admin_group, struct error_info *err)
{
	struct peer_auth_policy policy = srv->policy;
	char *copy = dup_or_null(admin_group);
	int rc;

	if (admin_group && admin_group[0] && !copy)
		return error_info_set(err, -ENOMEM, "out of memory");
	rc = resolve_admin(admin_group, &policy, err);
	if (rc < 0) {
		free(copy);
		return rc;
	}
	free(srv->admin_group);
	srv->admin_group = copy;
	policy.admin_group_name = copy;
	srv->policy = policy;
	return 0;
}

/* The idle sweep runs a few times per idle_timeout_s, at most once a second. */
static int idle_timer_open(struct socket_server *srv, struct error_info *err)
{
	double period_s = srv->cfg.idle_timeout_s / 4.0;
	struct itimerspec its = { 0 };
	struct epoll_event ev = { .events = EPOLLIN, .data.u64 = SERVER_TIMER_TAG };

	if (period_s > 1.0)
		period_s = 1.0;
	if (period_s < 0.01)
		period_s = 0.01;
	its.it_interval.tv_sec = (time_t)period_s;
	its.it_interval.tv_nsec = (long)((period_s - (double)(time_t)period_s) * 1e9);
	its.it_value = its.it_interval;
	srv->timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (srv->timer_fd < 0 || timerfd_settime(srv->timer_fd, 0, &its, NULL) < 0 ||
	    epoll_ctl(srv->epoll_fd, EPOLL_CTL_ADD, srv->timer_fd, &ev) < 0)
		return error_info_set(err, -errno, "cannot set up the idle timer: %s", strerror(errno));
	return 0;
}

struct socket_server *socket_server_open(const struct socket_server_config *cfg,
					 const struct socket_server_callbacks *cb, struct error_info *err)
{
	struct socket_server *srv;
	struct epoll_event ev = { 0 };
	json_t *version;
	unsigned i;
	int rc;

	if (cfg->max_clients == 0 || cfg->max_clients > 4096 || cfg->max_line_bytes < 64 ||
	    cfg->max_output_bytes < cfg->max_line_bytes || cfg->reserved_clients >= cfg->max_clients ||
	    !(cfg->idle_timeout_s >= 0.0)) {
		error_info_set(err, -EINVAL, "socket limits out of range: max_clients 1..4096, max_line_bytes >= 64, "
			       "max_output_bytes >= max_line_bytes, reserved_clients < max_clients, "
			       "idle_timeout_s >= 0");
		return NULL;
	}
	srv = calloc(1, sizeof(*srv));
	if (!srv) {
		error_info_set(err, -ENOMEM, "out of memory");
		return NULL;
	}
	srv->cfg = *cfg;
	srv->epoll_fd = srv->listen_fd = srv->timer_fd = -1;
	rate_limit_init(&srv->refusal_log, SERVER_LOG_INTERVAL_S);
	rate_limit_init(&srv->denied_log, SERVER_LOG_INTERVAL_S);
	srv->spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
	srv->next_client_id = 1;
	srv->path = strdup(cfg->path ? cfg->path : SOCKET_SERVER_DEFAULT_PATH);
	srv->group = dup_or_null(cfg->group);
	srv->clients = calloc(cfg->max_clients, sizeof(*srv->clients));
	version = socket_protocol_build_version();
	srv->version_line = version ? socket_protocol_serialize(version, &srv->version_len) : NULL;
	json_decref(version);
	if (!srv->path || (cfg->group && cfg->group[0] && !srv->group) || !srv->clients || !srv->version_line) {
		error_info_set(err, -ENOMEM, "out of memory");
		goto fail;
	}
	srv->cfg.path = srv->path;
	srv->cfg.group = srv->group;
	srv->cfg.admin_group = NULL;
	for (i = 0; i < cfg->max_clients; i++)
		srv->clients[i].fd = -1;
	if (cb)
		srv->cb = *cb;
	srv->policy.daemon_uid = geteuid();
	if (socket_server_set_admin_group(srv, cfg->admin_group, err) < 0)
		goto fail;
	srv->epoll_fd = epoll_create1(EPOLL_CLOEXEC);
	if (srv->epoll_fd < 0) {
		error_info_set(err, -errno, "epoll_create1: %s", strerror(errno));
		goto fail;
	}
	rc = socket_listen_open(srv->path, cfg->mode, srv->group, SERVER_LISTEN_BACKLOG, &srv->file, err);
	if (rc < 0)
		goto fail;
	srv->listen_fd = rc;
	ev.events = EPOLLIN;
	ev.data.u64 = SERVER_LISTEN_TAG;
	if (epoll_ctl(srv->epoll_fd, EPOLL_CTL_ADD, srv->listen_fd, &ev) < 0) {
		error_info_set(err, -errno, "epoll_ctl: %s", strerror(errno));
		goto fail;
	}
	if (cfg->idle_timeout_s > 0.0 && idle_timer_open(srv, err) < 0)
		goto fail;
	return srv;
fail:
	socket_server_close(srv);
	return NULL;
}

void socket_server_close(struct socket_server *srv)
{
	unsigned i;

	if (!srv)
		return;
	for (i = 0; srv->clients && i < srv->cfg.max_clients; i++)
		socket_connection_close(srv, &srv->clients[i], false);
	if (srv->listen_fd >= 0) {
		close(srv->listen_fd);
		socket_listen_remove(srv->path, &srv->file);
	}
	if (srv->epoll_fd >= 0)
		close(srv->epoll_fd);
	if (srv->spare_fd >= 0)
		close(srv->spare_fd);
	if (srv->timer_fd >= 0)
		close(srv->timer_fd);
	free(srv->clients);
	free(srv->path);
	free(srv->group);
	free(srv->admin_group);
	free(srv->version_line);
	free(srv->status_text);
	socket_line_free(&srv->heading_line);
	socket_line_free(&srv->raw_line);
	free(srv);
}
