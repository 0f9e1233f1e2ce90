/* socket_requests: what each request line of a socket client does (watch, poll, status,
 * version, and the control commands reload and calibrate, which need an authorised peer).
 * The connections themselves are socket_server.c's. */
#include <string.h>

#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "socket_server_internal.h"

static void set_watch(struct socket_server *srv, struct socket_server_client *c, bool enable, bool raw)
{
	bool was_raw = c->peer.watching && c->peer.raw;

	if (enable != c->peer.watching) {
		if (enable)
			srv->stats.watchers++;
		else
			srv->stats.watchers--;
	}
	c->peer.watching = enable;
	c->peer.raw = enable && raw;
	if (was_raw != c->peer.raw) {
		if (c->peer.raw)
			srv->stats.raw_watchers++;
		else
			srv->stats.raw_watchers--;
	}
}

static bool authorise(struct socket_server *srv, const struct socket_server_client *c, char *message, size_t size)
{
	struct peer_identity id;

	memset(&id, 0, sizeof(id));
	id.pid = c->peer.pid;
	id.uid = c->peer.uid;
	id.gid = c->peer.gid;
	/* Only needed (and only looked up) when the quick checks do not decide. */
	if (id.uid != 0 && id.uid != srv->policy.daemon_uid && srv->policy.has_admin_group)
		peer_auth_lookup_groups(&id, NULL);
	return peer_auth_decide(&srv->policy, &id, message, size);
}

static void handle_control(struct socket_server *srv, struct socket_server_client *c, const struct socket_command *cmd)
{
	uint32_t generation = c->generation;
	struct socket_peer peer = c->peer;
	json_t *reply;

	if (cmd->requires_auth) {
		char message[ERROR_INFO_TEXT_MAX];

		if (!authorise(srv, c, message, sizeof(message))) {
			srv->stats.denied++;
			socket_server_client_send_error(srv, c, cmd->name, message);
			return;
		}
	}
	if (!srv->cb.control) {
		socket_server_client_send_error(srv, c, cmd->name, "this server does not take control commands");
		return;
	}
	reply = srv->cb.control(srv->cb.user, cmd, &peer);
	if (!socket_server_client_alive(c, generation)) {
		json_decref(reply);
		return;
	}
	if (!reply) {
		socket_server_client_send_error(srv, c, cmd->name, "the daemon failed to handle the command; see its log");
		return;
	}
	socket_server_client_send_json(srv, c, reply);
}

void socket_requests_handle_line(struct socket_server *srv, struct socket_server_client *c, const char *line, size_t len)
{
	struct socket_command cmd;
	struct error_info err;
	struct socket_status st;

	if (socket_protocol_parse_command(line, len, &cmd, &err) < 0) {
		srv->stats.malformed++;
		socket_server_client_send_error(srv, c, cmd.name, err.text);
		return;
	}
	switch (cmd.kind) {
	case SOCKET_CMD_NONE:
		break;
	case SOCKET_CMD_WATCH:
		set_watch(srv, c, cmd.watch_enable, cmd.watch_raw);
		socket_server_client_send_json(srv, c, socket_protocol_build_watch(c->peer.watching, c->peer.raw));
		break;
	case SOCKET_CMD_POLL:
		if (srv->have_latest && socket_server_latest_line(srv))
			socket_server_client_send(srv, c, srv->heading_line.text, srv->heading_line.len);
		else
			socket_server_client_send_error(srv, c, "poll", "no heading yet: the sensor has not delivered a sample; "
					  "see {\"cmd\":\"status\"} for why");
		break;
	case SOCKET_CMD_STATUS:
		socket_status_init(&st);
		if (srv->cb.status)
			srv->cb.status(srv->cb.user, &st);
		st.clients = srv->stats.clients;
		st.watchers = srv->stats.watchers;
		st.clients_dropped = srv->stats.dropped_slow;
		st.clients_refused = srv->stats.refused_full;
		socket_server_client_send_json(srv, c, socket_protocol_build_status(&st));
		break;
	case SOCKET_CMD_VERSION:
		socket_server_client_send(srv, c, srv->version_line, srv->version_len);
		break;
	case SOCKET_CMD_RELOAD:
	case SOCKET_CMD_CALIBRATE:
		handle_control(srv, c, &cmd);
		break;
	}
	socket_command_release(&cmd);
}
