/* socket_broadcast: the latest heading and raw sample out to the watchers (socket_server.h's
 * broadcast functions). The heading is kept as a struct and serialised only when somebody
 * watches or polls it. */
#include "headingd/publish/socket/socket_server.h"

#include <stdbool.h>
#include <stddef.h>

#include "socket_connection.h"
#include "socket_server_state.h"

static void broadcast(struct socket_server *srv, const char *line, size_t len, bool raw_only)
{
	unsigned i;

	for (i = 0; i < srv->cfg.max_clients; i++) {
		struct socket_server_client *c = &srv->clients[i];

		if (c->fd >= 0 && c->peer.watching && (!raw_only || c->peer.raw))
			socket_connection_send(srv, c, line, len);
	}
}

void socket_server_broadcast_heading(struct socket_server *srv, const struct heading_output *h, int64_t utime_us)
{
	srv->latest = *h;
	srv->latest_utime_us = utime_us;
	srv->have_latest = true;
	srv->latest_serialised = false;
	socket_server_state_status_line_forget(srv);
	if (srv->stats.watchers == 0)
		return; /* serialised on demand if someone polls */
	if (socket_server_state_latest_line(srv))
		broadcast(srv, srv->heading_line.text, srv->heading_line.len, false);
}

void socket_server_broadcast_raw(struct socket_server *srv, const struct sample *s, const struct raw_truth *truth,
				 const char *const *line_names, size_t line_count, unsigned lines)
{
	if (srv->stats.raw_watchers == 0)
		return;
	if (socket_line_raw_format(&srv->raw_line, s, truth, line_names, line_count, lines) == 0)
		broadcast(srv, srv->raw_line.text, srv->raw_line.len, true);
}

bool socket_server_wants_raw(const struct socket_server *srv)
{
	return srv->stats.raw_watchers > 0;
}
