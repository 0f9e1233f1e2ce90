/* socket_requests: what each request line of a socket client does (watch, poll, status,
 * version, and the control commands reload and calibrate, which need an authorised peer).
 *
 * It knows nothing of the server around it: the server (socket_connection_read.c) lends it a
 * struct socket_request_context for each line, with the peer's credentials, who may change
 * state, and the few things a request may do to its client or ask of the server. The
 * connections, their queues and the server's counters stay the server's. */
#ifndef HEADINGD_SOCKET_REQUESTS_H
#define HEADINGD_SOCKET_REQUESTS_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_line.h"
#include "headingd/publish/socket/socket_protocol.h"

/* What the server does for a request; user is the context's. */
struct socket_request_ops {
	/* Send len bytes to the client. false: it has gone (dropped as a slow reader, or
	 * closed while a callback ran), and nothing more is sent for this line. */
	bool (*send)(void *user, const char *data, size_t len);
	/* Watch headings (raw: RAW objects too), or stop watching. */
	void (*set_watch)(void *user, bool enable, bool raw);
	/* The latest HEADING line; NULL before the first heading, or when out of memory. */
	const struct socket_line *(*latest)(void *user);
	/* The STATUS line (with its newline): the daemon's status and the server's client
	 * counters, built at most once per dispatch of the server (a flood of status requests
	 * costs one build per turn, not one each). NULL when out of memory. */
	const char *(*status_line)(void *user, size_t *len);
	/* Run an authorised control command: the reply object (a new reference, sent and
	 * released here) or NULL for an internal-error reply. Only called when the context
	 * says the server takes control commands. */
	json_t *(*control)(void *user, const struct socket_command *cmd);
};

/* One request line's view of its client and server, valid for one call. */
struct socket_request_context {
	struct peer_identity peer;              /* pid, uid, gid (SO_PEERCRED); groups not looked up */
	const struct peer_auth_policy *policy;  /* who may change state */
	bool takes_control;                     /* false: a read-only server */
	const char *version_line;               /* the VERSION line each client gets on connect */
	size_t version_len;
	const struct socket_request_ops *ops;
	void *user;
};

/* How a line went, for the server's counters. */
enum socket_request_outcome {
	SOCKET_REQUEST_DONE,        /* answered or acted on (an empty line needs neither) */
	SOCKET_REQUEST_MALFORMED,   /* not a request: an ERROR went back */
	SOCKET_REQUEST_DENIED,      /* a control command the peer may not give: an ERROR went back */
	SOCKET_REQUEST_CONTROLLED,  /* an authorised state-changing command ran (the client may now
				     * wait on the daemon, e.g. a calibration, without sending) */
};

/* One complete request line: parse it, answer or act. */
enum socket_request_outcome socket_requests_handle_line(const struct socket_request_context *ctx, const char *line,
							size_t len);
/* A line longer than max_line_bytes, which the server skips: say so (the connection stays). */
enum socket_request_outcome socket_requests_handle_overflow(const struct socket_request_context *ctx,
							    size_t max_line_bytes);

#endif
