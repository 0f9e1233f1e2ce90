/* socket_requests: what each request line of a socket client does
 * (include/headingd/publish/socket/socket_requests.h). The connections themselves are the
 * socket server's (socket_server.c and its parts); this file reaches them only through the
 * context it is given. */
#include "headingd/publish/socket/socket_requests.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_protocol.h"

static bool send_json(const struct socket_request_context *ctx, json_t *obj)
{
	size_t len;
	char *line = obj ? socket_protocol_serialize(obj, &len) : NULL;
	bool ok;

	json_decref(obj);
	if (!line) {
		static const char oom[] = "{\"class\":\"ERROR\",\"message\":\"out of memory in the daemon\"}\n";

		return ctx->ops->send(ctx->user, oom, sizeof(oom) - 1);
	}
	ok = ctx->ops->send(ctx->user, line, len);
	free(line);
	return ok;
}

static bool send_error(const struct socket_request_context *ctx, const char *cmd, const char *message)
{
	return send_json(ctx, socket_protocol_build_error(cmd, message));
}

static enum socket_request_outcome handle_control(const struct socket_request_context *ctx,
						  const struct socket_command *cmd)
{
	json_t *reply;

	if (cmd->requires_auth) {
		char message[ERROR_INFO_TEXT_MAX];

		if (!peer_auth_check(ctx->policy, &ctx->peer, message, sizeof(message))) {
			send_error(ctx, cmd->name, message);
			return SOCKET_REQUEST_DENIED;
		}
	}
	if (!ctx->takes_control) {
		send_error(ctx, cmd->name, "this server does not take control commands");
		return SOCKET_REQUEST_DONE;
	}
	reply = ctx->ops->control(ctx->user, cmd);
	if (!reply)
		send_error(ctx, cmd->name, "the daemon failed to handle the command; see its log");
	else
		send_json(ctx, reply);
	return cmd->requires_auth ? SOCKET_REQUEST_CONTROLLED : SOCKET_REQUEST_DONE;
}

enum socket_request_outcome socket_requests_handle_line(const struct socket_request_context *ctx, const char *line,
							size_t len)
{
	enum socket_request_outcome outcome = SOCKET_REQUEST_DONE;
	const struct socket_line *latest;
	struct socket_command cmd;
	struct error_info err;
	const char *status;
	size_t status_len;

	if (socket_protocol_parse_command(line, len, &cmd, &err) < 0) {
		send_error(ctx, cmd.name, err.text);
		return SOCKET_REQUEST_MALFORMED;
	}
	switch (cmd.kind) {
	case SOCKET_CMD_NONE:
		break;
	case SOCKET_CMD_WATCH:
		ctx->ops->set_watch(ctx->user, cmd.watch_enable, cmd.watch_raw);
		send_json(ctx, socket_protocol_build_watch(cmd.watch_enable, cmd.watch_enable && cmd.watch_raw));
		break;
	case SOCKET_CMD_POLL:
		latest = ctx->ops->latest(ctx->user);
		if (latest)
			ctx->ops->send(ctx->user, latest->text, latest->len);
		else
			send_error(ctx, "poll", "no heading yet: the sensor has not delivered a sample; "
				   "see {\"cmd\":\"status\"} for why");
		break;
	case SOCKET_CMD_STATUS:
		status = ctx->ops->status_line(ctx->user, &status_len);
		if (status)
			ctx->ops->send(ctx->user, status, status_len);
		else
			send_error(ctx, "status", "out of memory in the daemon");
		break;
	case SOCKET_CMD_VERSION:
		ctx->ops->send(ctx->user, ctx->version_line, ctx->version_len);
		break;
	case SOCKET_CMD_RELOAD:
	case SOCKET_CMD_CALIBRATE:
	case SOCKET_CMD_DISRUPTOR:
		outcome = handle_control(ctx, &cmd);
		break;
	}
	socket_command_release(&cmd);
	return outcome;
}

enum socket_request_outcome socket_requests_handle_overflow(const struct socket_request_context *ctx,
							    size_t max_line_bytes)
{
	char message[160];

	snprintf(message, sizeof(message), "line longer than %zu bytes: ignored; send one short JSON object per line",
		 max_line_bytes);
	send_error(ctx, NULL, message);
	return SOCKET_REQUEST_MALFORMED;
}
