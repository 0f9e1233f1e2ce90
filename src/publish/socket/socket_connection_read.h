/* socket_connection_read: one client connection's turn at being read: what it sent, taken off
 * its socket a line at a time within a budget (throttled while its output queue is half
 * full), each line handed to socket_requests with a context that reaches the connection only
 * while it is alive (its replies, watch state, the latest heading, the STATUS reply, control
 * commands to the server's owner); denials and malformed lines counted. Its half-close too.
 *
 * Private to src/publish/socket/ (the server's parts, on socket_server_state.h). */
#ifndef HEADINGD_SRC_PUBLISH_SOCKET_CONNECTION_READ_H
#define HEADINGD_SRC_PUBLISH_SOCKET_CONNECTION_READ_H

#include "socket_server_state.h"

/* One turn of c on EPOLLIN (the connection may be closed on return). */
void socket_connection_read(struct socket_server *srv, struct socket_server_client *c);

#endif
