/* socket_accept: the socket server's listener turn: each pending connection is given a free
 * slot, as socket_admission decides from the limits (max_clients, the reserved slots,
 * max_clients_per_uid, the descriptors kept for the daemon), with SO_PEERCRED's identity
 * and the VERSION line; or it is told why not, closed, counted and logged (rate-limited).
 * Out of descriptors, the spare descriptor is given up for a moment to do that.
 *
 * Private to src/publish/socket/ (the server's parts, on socket_server_state.h). */
#ifndef HEADINGD_SRC_PUBLISH_SOCKET_ACCEPT_H
#define HEADINGD_SRC_PUBLISH_SOCKET_ACCEPT_H

#include "socket_server_state.h"

/* Accept what is pending on the listener, at most SERVER_ACCEPTS_PER_EVENT connections (the
 * rest waits for the next dispatch). */
void socket_accept_clients(struct socket_server *srv);

#endif
