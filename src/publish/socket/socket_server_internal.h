/* socket_server_internal: what socket_server.c (connections: accept, read, write, close,
 * broadcast) and socket_requests.c (what a client's request lines do) share. Not installed:
 * the public interface is include/headingd/publish/socket/socket_server.h. */
#ifndef HEADINGD_SOCKET_SERVER_INTERNAL_H
#define HEADINGD_SOCKET_SERVER_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "headingd/base/byte_queue.h"
#include "headingd/base/line_buffer.h"
#include "headingd/publish/socket/peer_auth.h"
#include "headingd/publish/socket/socket_listen.h"
#include "headingd/publish/socket/socket_server.h"

struct socket_server_client {
	int fd;                 /* -1: free slot */
	uint32_t generation;    /* bumped on every close so stale epoll events are ignored */
	struct socket_peer peer;
	bool read_closed;       /* peer shut down its writing side */
	bool out_armed;         /* EPOLLOUT registered */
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
	struct socket_listen_file file;
	struct socket_server_client *clients; /* max_clients slots */
	uint64_t next_client_id;
	char *version_line;
	size_t version_len;
	struct socket_heading_line heading_line; /* the latest heading serialised, reused */
	bool latest_serialised; /* heading_line holds latest */
	bool have_latest;       /* the latest heading, kept as a struct so that nobody watching */
	struct heading_output latest; /* costs no JSON formatting (most of the per-sample CPU) */
	int64_t latest_utime_us;
	struct socket_server_stats stats;
};

/* Whether c is still the connection that had this generation (a callback may have closed it). */
bool socket_server_client_alive(const struct socket_server_client *c, uint32_t generation);

/* Write now when nothing is queued, else queue (bounded). false: the client was dropped. */
bool socket_server_client_send(struct socket_server *srv, struct socket_server_client *c, const char *data,
			       size_t len);
/* Serialise obj (the reference is taken) and send it; an ERROR line when out of memory. */
bool socket_server_client_send_json(struct socket_server *srv, struct socket_server_client *c, json_t *obj);
bool socket_server_client_send_error(struct socket_server *srv, struct socket_server_client *c, const char *cmd,
				     const char *message);

/* srv->heading_line holds the latest heading; false when out of memory. */
bool socket_server_latest_line(struct socket_server *srv);

/* One complete request line from c (socket_requests.c): parse it, answer or act. */
void socket_requests_handle_line(struct socket_server *srv, struct socket_server_client *c, const char *line,
				 size_t len);

#endif
