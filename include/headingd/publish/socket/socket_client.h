/* socket_client: the client side of the daemon's Unix socket (newline-delimited JSON),
 * shared by `headingd status`, `watch`, `record` and `calibrate`. */
#ifndef HEADINGD_SOCKET_CLIENT_H
#define HEADINGD_SOCKET_CLIENT_H

#include <jansson.h>
#include <stddef.h>

#include "headingd/base/error_info.h"

#define SOCKET_CLIENT_DEFAULT_PATH "/run/headingd/headingd.sock"
#define SOCKET_CLIENT_LINE_MAX 65536

struct socket_client {
	int fd;
	char buf[SOCKET_CLIENT_LINE_MAX];
	size_t used;
};

/* Connect and consume the server's VERSION greeting. */
int socket_client_connect(struct socket_client *client, const char *path, struct error_info *err);
void socket_client_close(struct socket_client *client);

/* Send one JSON object as a line. */
int socket_client_send(struct socket_client *client, json_t *object, struct error_info *err);

/* Receive the next JSON object (timeout_ms < 0: wait forever). Returns 0 with *out set (caller
 * decrefs), -ETIMEDOUT, -EPIPE when the daemon closed the connection, or another error. */
int socket_client_receive(struct socket_client *client, int timeout_ms, json_t **out, struct error_info *err);

/* Send a command and wait for the first reply whose "class" is one of the wanted (comma list)
 * or "ERROR". */
int socket_client_request(struct socket_client *client, json_t *command, const char *wanted_classes,
			  int timeout_ms, json_t **reply, struct error_info *err);

#endif
