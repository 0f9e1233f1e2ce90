/* socket_server_types: the socket server's vocabulary (see socket_server.h, which includes
 * this): its settings, who a client is, the callbacks to its owner and its counters.
 *
 * Apart from socket_server.h so that the server's private parts (socket_server_state.h) can
 * hold them without depending on the server's whole interface. */
#ifndef HEADINGD_SOCKET_SERVER_TYPES_H
#define HEADINGD_SOCKET_SERVER_TYPES_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "headingd/publish/socket/socket_protocol.h"

struct socket_server_config {
	const char *path;           /* default SOCKET_SERVER_DEFAULT_PATH */
	unsigned mode;              /* permission bits of the socket file, default 0660 */
	const char *group;          /* group of the socket file; NULL or "" keeps the process's */
	const char *admin_group;    /* may change state besides root and the daemon's user; NULL = none */
	unsigned max_clients;       /* default 16 */
	size_t max_line_bytes;      /* longest accepted command line, default 4096 */
	size_t max_output_bytes;    /* per-client output queue bound, default 65536 */
	double idle_timeout_s;      /* close a connection that neither watches nor sends for this
				     * long (after saying why); 0 = never; default 60 */
	unsigned max_clients_per_uid; /* connections one uid may hold; 0 = no limit; default 8 */
	unsigned reserved_clients;  /* of max_clients, the slots only root, the daemon's user and
				     * the admin group may take; default 2 */
	unsigned reserved_fds;      /* descriptors below RLIMIT_NOFILE that clients never take, kept
				     * for the daemon (reload, rollback, calibration save); default 32 */
};

/* Who sent a command (from SO_PEERCRED at connect time). */
struct socket_peer {
	uint64_t client_id;         /* unique for the server's lifetime, never 0 */
	pid_t pid;
	uid_t uid;
	gid_t gid;
	bool watching;
	bool raw;
};

struct socket_server_callbacks {
	void *user;
	/* Fill st for {"cmd":"status"} (the server adds its own client counters afterwards). */
	void (*status)(void *user, struct socket_status *st);
	/* Authorised state-changing (or calibrate progress) command: return the reply object
	 * (a new reference, which the server releases) or NULL for an internal-error reply. */
	json_t *(*control)(void *user, const struct socket_command *cmd, const struct socket_peer *peer);
	/* A client went away (closed, dropped as slow, error): e.g. cancel its calibration. */
	void (*disconnected)(void *user, uint64_t client_id);
};

struct socket_server_stats {
	unsigned clients;
	unsigned watchers;
	unsigned raw_watchers;
	unsigned long accepted;
	unsigned long dropped_slow;     /* output queue overflowed */
	unsigned long refused_full;     /* turned away: no free slot (max_clients, the reserved slots,
					 * max_clients_per_uid) or out of descriptors */
	unsigned long idle_closed;      /* closed after idle_timeout_s */
	unsigned long closed;           /* every client that went away, for any reason */
	unsigned long malformed;        /* ERROR replies to bad input */
	unsigned long denied;           /* refused by peer_auth */
};

#endif
