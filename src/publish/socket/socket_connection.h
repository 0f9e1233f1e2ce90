/* socket_connection: one client connection of the socket server: the epoll events it is
 * watched for, its output (written straight away when nothing is pending, else queued and
 * flushed on EPOLLOUT; a reader too far behind is dropped), and its close. What it reads is
 * socket_connection_read.c's.
 *
 * Private to src/publish/socket/ (the server's parts, on socket_server_state.h). */
#ifndef HEADINGD_SRC_PUBLISH_SOCKET_CONNECTION_H
#define HEADINGD_SRC_PUBLISH_SOCKET_CONNECTION_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "socket_server_state.h"

/* The epoll tag of c: its slot (from 1; 0 is the listener) and generation. */
static inline uint64_t socket_connection_event_tag(const struct socket_server *srv, const struct socket_server_client *c)
{
	return ((uint64_t)c->generation << 32) | (uint64_t)(c - srv->clients + 1);
}

/* Whether c is still the connection it was at generation (not closed, not reused). */
static inline bool socket_connection_alive(const struct socket_server_client *c, uint32_t generation)
{
	return c->fd >= 0 && c->generation == generation;
}

/* Re-register c for EPOLLIN (unless its reading side is closed or it is throttled) and
 * EPOLLOUT (while output is pending). Returns epoll_ctl's result. */
int socket_connection_update_events(struct socket_server *srv, struct socket_server_client *c);

/* Close c and free its slot (nothing when it is free); notify = tell the owner
 * (callbacks.disconnected). */
void socket_connection_close(struct socket_server *srv, struct socket_server_client *c, bool notify);

/* Send data to c, or queue it. Returns false when the client was dropped. */
bool socket_connection_send(struct socket_server *srv, struct socket_server_client *c, const char *data,
			    size_t len);

/* Write what is queued for c (EPOLLOUT); once all is out, read it again, or close it when it
 * hung up and watches nothing. */
void socket_connection_flush(struct socket_server *srv, struct socket_server_client *c);

#endif
