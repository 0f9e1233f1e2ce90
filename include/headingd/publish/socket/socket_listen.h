/* socket_listen: the listening Unix socket file, set up safely.
 *
 * An existing file at the path is removed only when it is a socket that nobody listens on
 * (a daemon that crashed left it behind); a live socket means another instance runs and a
 * non-socket is somebody's file: both are errors. The socket is created with the wanted mode
 * already in force (umask around bind, so there is no window with looser permissions), then
 * chown'ed to the configured group and chmod'ed. */
#ifndef HEADINGD_SOCKET_LISTEN_H
#define HEADINGD_SOCKET_LISTEN_H

#include <sys/types.h>

#include "headingd/base/error_info.h"

struct socket_listen_file {
	dev_t dev;    /* identity of the socket file we created, so we only ever remove ours */
	ino_t ino;
};

/* Returns a non-blocking, close-on-exec listening fd or a negative errno with err filled.
 * group may be NULL or "" (keep the process's group). */
int socket_listen_open(const char *path, unsigned mode, const char *group, int backlog,
		       struct socket_listen_file *file, struct error_info *err);

/* Unlink path if it is still the socket file we created. */
void socket_listen_remove(const char *path, const struct socket_listen_file *file);

#endif
