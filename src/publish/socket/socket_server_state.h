/* socket_server_state: the server's own structs, the connection slots and the server that
 * holds them (struct socket_server, opaque in socket_server.h).
 *
 * Private to src/publish/socket/: the server (socket_server.c) and the files it is split into
 * (socket_accept.c, socket_connection.c, socket_connection_read.c, socket_broadcast.c) share
 * them; socket_requests.c never sees them, and the rest of the tree has only socket_server.h.
 * The two memoised lines (the latest heading's, the STATUS reply's) are inline here: the
 * broadcasts (socket_broadcast.c, once per sample) and the requests (socket_connection_read.c)
 * and the dispatch (socket_server.c) all use them. */
#ifndef HEADINGD_SRC_PUBLISH_SOCKET_SERVER_STATE_H
#define HEADINGD_SRC_PUBLISH_SOCKET_SERVER_STATE_H

#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

#include "headingd/base/byte_queue.h"
#include "headingd/base/line_buffer.h"
#include "headingd/base/rate_limit.h"
#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_line.h"
#include "headingd/engine/heading.h"
#include "headingd/publish/socket/socket_listen.h"
#include "headingd/publish/socket/socket_server_types.h"

struct socket_server_client {
	int fd;                 /* -1: free slot */
	uint32_t generation;    /* bumped on every close so stale epoll events are ignored */
	struct socket_peer peer;
	bool read_closed;       /* peer shut down its writing side */
	bool out_armed;         /* EPOLLOUT registered */
	bool throttled;         /* not read until its output queue has drained */
	bool in_control;        /* gave an authorised control command: may wait without sending */
	double last_active_s;   /* connected, sent a line or was sent a reply to a command */
	struct line_buffer in;  /* bounded at max_line_bytes */
	struct byte_queue out;  /* bounded at max_output_bytes */
	struct socket_server *srv;
};

struct socket_server {
	struct socket_server_config cfg;
	char *path;
	char *group;
	char *admin_group;
	struct socket_server_callbacks cb;
	struct peer_auth_policy policy;
	int epoll_fd;
	int listen_fd;
	int spare_fd;           /* reserve for turning clients away when out of descriptors */
	int timer_fd;           /* the idle sweep, -1 without idle_timeout_s */
	struct rate_limit refusal_log;
	struct rate_limit denied_log;
	struct socket_listen_file file;
	struct socket_server_client *clients; /* max_clients slots */
	uint64_t next_client_id;
	char *version_line;
	size_t version_len;
	struct socket_line heading_line; /* the latest heading serialised, reused */
	struct socket_line raw_line;     /* the latest sample's RAW line, reused */
	bool latest_serialised; /* heading_line holds latest */
	bool have_latest;       /* the latest heading, kept as a struct so that nobody watching */
	struct heading_output latest; /* costs no JSON formatting (most of the per-sample CPU) */
	int64_t latest_utime_us;
	char *status_text;      /* the STATUS line of this dispatch, NULL until asked */
	size_t status_len;
	struct socket_server_stats stats;
};

/* Serialise the latest heading once per sample, whoever asks first (watchers or a poll). */
static inline bool socket_server_state_latest_line(struct socket_server *srv)
{
	if (!srv->latest_serialised)
		srv->latest_serialised =
			socket_line_heading_format(&srv->heading_line, &srv->latest, srv->latest_utime_us) == 0;
	return srv->latest_serialised;
}

/* Forget the STATUS line: a new dispatch, a new sample or a command that changed state. */
static inline void socket_server_state_status_line_forget(struct socket_server *srv)
{
	if (!srv->status_text)
		return;  /* the usual case at every sample: no call into the allocator */
	free(srv->status_text);
	srv->status_text = NULL;
}

#endif
