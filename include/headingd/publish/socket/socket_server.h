/* socket_server: the Unix-socket publisher (newline-delimited JSON, see socket_protocol.h).
 *
 * Built for a single-threaded epoll loop the caller owns: the server keeps its own epoll fd
 * (listening socket + clients) and exposes it through socket_server_fd(); an epoll fd is
 * itself pollable, so the caller adds it to its loop with EPOLLIN and calls
 * socket_server_dispatch() when it is readable. Nothing blocks: all sockets are
 * non-blocking, each client has a bounded input line (max_line_bytes) and a bounded output
 * queue (max_output_bytes); a client whose queue would overflow (a slow or stuck reader) is
 * dropped at once, so it never delays the loop or the other clients. EPOLLOUT is armed only
 * while a client's queue is non-empty. Requests are throttled, not dropped: each client gets
 * a budget per dispatch (SERVER_REQUESTS_PER_TURN lines, SERVER_READ_CHUNK bytes; the rest
 * waits in its socket), and a client whose queue is half full is not read until the queue has
 * drained, so a pipelined burst is answered in full at the pace the client reads. A connection
 * that cannot be taken (no free slot, the slots kept for root, the daemon's user and the
 * admin group, max_clients_per_uid, the descriptors kept for the daemon) gets one ERROR line
 * saying why and is closed; so does one idle for idle_timeout_s. The peer's uid/gid/pid are taken with SO_PEERCRED on accept; state-changing
 * commands are authorised with peer_auth before they reach the control callback.
 *
 * Callbacks are invoked from inside socket_server_dispatch() only; they may call
 * socket_server_send()/broadcast. No callbacks run during socket_server_close(). */
#ifndef HEADINGD_SOCKET_SERVER_H
#define HEADINGD_SOCKET_SERVER_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "headingd/base/error_info.h"
#include "headingd/engine/heading.h"
#include "headingd/base/sample.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "headingd/publish/socket/socket_server_types.h"

#define SOCKET_SERVER_DEFAULT_PATH "/run/headingd/headingd.sock"

/* The defaults named in struct socket_server_config (socket_server_types.h). */
void socket_server_config_defaults(struct socket_server_config *cfg);

struct socket_server;

/* Bind and listen. An existing file at path is removed only if it is a socket nobody
 * listens on; a live socket (another daemon) or a non-socket is an error. cb may be NULL
 * (read-only server). Returns NULL with err filled on failure. */
struct socket_server *socket_server_open(const struct socket_server_config *cfg,
					 const struct socket_server_callbacks *cb, struct error_info *err);
/* Closes every client and the listening socket, removes the socket file if it is still ours. */
void socket_server_close(struct socket_server *srv);

/* The pollable epoll fd to add to the caller's loop (EPOLLIN). */
int socket_server_fd(const struct socket_server *srv);
/* Handle whatever is ready, without blocking. Returns the number of events handled or a
 * negative errno when the epoll fd itself failed. */
int socket_server_dispatch(struct socket_server *srv);

/* Send a HEADING to every watcher and keep it for poll. */
void socket_server_broadcast_heading(struct socket_server *srv, const struct heading_output *h,
				     int64_t utime_us);
/* Send a RAW object to the watchers that asked for raw (truth may be NULL), with the
 * [disruptors] lines (line_count names, bit i of lines = names[i] active; 0 names: none). */
void socket_server_broadcast_raw(struct socket_server *srv, const struct sample *s,
				 const struct raw_truth *truth, const char *const *line_names, size_t line_count,
				 unsigned lines);
/* Whether anybody watches raw samples (skip building them otherwise). */
bool socket_server_wants_raw(const struct socket_server *srv);
/* Send any object to one client (calibration progress). -ENOENT when it has gone, -ENOMEM. */
int socket_server_send(struct socket_server *srv, uint64_t client_id, const json_t *obj);

/* Change the admin group (on reload). On failure the old policy stays. */
int socket_server_set_admin_group(struct socket_server *srv, const char *admin_group,
				  struct error_info *err);

void socket_server_get_stats(const struct socket_server *srv, struct socket_server_stats *stats);
/* Copy up to max connected peers into out; returns how many are connected. */
size_t socket_server_list_clients(const struct socket_server *srv, struct socket_peer *out, size_t max);

#endif
