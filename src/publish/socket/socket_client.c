/* socket_client: connect, send a command line, read reply lines (see socket_client.h). */
#include "headingd/publish/socket/socket_client.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "headingd/base/clock.h"

int socket_client_connect(struct socket_client *client, const char *path, struct error_info *err)
{
	struct sockaddr_un addr = { .sun_family = AF_UNIX };
	json_t *greeting = NULL;
	int rc;

	client->used = 0;
	if (strlen(path) >= sizeof(addr.sun_path))
		return error_info_set(err, -ENAMETOOLONG, "socket path too long: %s", path);
	strcpy(addr.sun_path, path);
	client->fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (client->fd < 0)
		return error_info_set(err, -errno, "cannot create a socket: %s", strerror(errno));
	if (connect(client->fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
		int e = errno;

		close(client->fd);
		client->fd = -1;
		if (e == ENOENT || e == ECONNREFUSED)
			return error_info_set(err, -e,
					      "headingd is not running (no socket at %s): start it with "
					      "`systemctl start headingd`, or pass --socket PATH", path);
		if (e == EACCES)
			return error_info_set(err, -e,
					      "permission denied on %s: add your user to the socket's group "
					      "(`ls -l %s`), or run as root", path, path);
		return error_info_set(err, -e, "cannot connect to %s: %s", path, strerror(e));
	}
	rc = socket_client_receive(client, 2000, &greeting, err);
	if (rc < 0) {
		socket_client_close(client);
		return error_info_prefix(err, "no greeting from headingd at %s", path);
	}
	if (strcmp(json_string_value(json_object_get(greeting, "class")) ?: "", "ERROR") == 0) {
		/* Turned away (no free client slot, out of descriptors, ...): the daemon says why. */
		rc = error_info_set(err, -ECONNREFUSED, "headingd at %s turned the connection away: %s", path,
				    json_string_value(json_object_get(greeting, "message")) ?: "(no reason given)");
		json_decref(greeting);
		socket_client_close(client);
		return rc;
	}
	if (strcmp(json_string_value(json_object_get(greeting, "class")) ?: "", "VERSION") != 0) {
		json_decref(greeting);
		socket_client_close(client);
		return error_info_set(err, -EPROTO, "%s did not greet with a VERSION object: not headingd?", path);
	}
	json_decref(greeting);
	return 0;
}

void socket_client_close(struct socket_client *client)
{
	if (client->fd >= 0)
		close(client->fd);
	client->fd = -1;
}

int socket_client_send(struct socket_client *client, json_t *object, struct error_info *err)
{
	char *text = json_dumps(object, JSON_COMPACT);
	size_t len, off = 0;
	int rc = 0;

	if (!text)
		return error_info_set(err, -ENOMEM, "cannot encode the command");
	len = strlen(text);
	text[len] = '\n'; /* replaces the NUL; we send len + 1 bytes */
	while (off < len + 1) {
		ssize_t n = send(client->fd, text + off, len + 1 - off, MSG_NOSIGNAL);

		if (n < 0) {
			if (errno == EINTR)
				continue;
			rc = error_info_set(err, -errno, "cannot send to headingd: %s", strerror(errno));
			break;
		}
		off += (size_t)n;
	}
	free(text);
	return rc;
}

/* Take one complete line out of the buffer, if there is one. */
static int take_line(struct socket_client *client, json_t **out, struct error_info *err)
{
	char *nl = memchr(client->buf, '\n', client->used);
	json_error_t jerr;
	size_t line_len;

	if (!nl)
		return -EAGAIN;
	line_len = (size_t)(nl - client->buf);
	*out = json_loadb(client->buf, line_len, 0, &jerr);
	memmove(client->buf, nl + 1, client->used - line_len - 1);
	client->used -= line_len + 1;
	if (!*out)
		return error_info_set(err, -EPROTO, "headingd sent a line that is not JSON: %s", jerr.text);
	return 0;
}

int socket_client_receive(struct socket_client *client, int timeout_ms, json_t **out, struct error_info *err)
{
	double deadline = 1e3 * clock_monotonic_s() + timeout_ms;

	for (;;) {
		struct pollfd pfd = { .fd = client->fd, .events = POLLIN };
		int rc = take_line(client, out, err);
		int wait_ms = -1;
		ssize_t n;

		if (rc != -EAGAIN)
			return rc;
		if (client->used == sizeof(client->buf))
			return error_info_set(err, -EMSGSIZE, "headingd sent a line longer than %zu bytes",
					      sizeof(client->buf));
		if (timeout_ms >= 0) {
			wait_ms = (int)(deadline - 1e3 * clock_monotonic_s());
			if (wait_ms <= 0)
				return error_info_set(err, -ETIMEDOUT, "no answer from headingd in %d ms", timeout_ms);
		}
		rc = poll(&pfd, 1, wait_ms);
		if (rc < 0 && errno != EINTR)
			return error_info_set(err, -errno, "poll: %s", strerror(errno));
		if (rc <= 0)
			continue;
		n = recv(client->fd, client->buf + client->used, sizeof(client->buf) - client->used, 0);
		if (n == 0)
			return error_info_set(err, -EPIPE, "headingd closed the connection");
		if (n < 0) {
			if (errno == EINTR || errno == EAGAIN)
				continue;
			return error_info_set(err, -errno, "cannot read from headingd: %s", strerror(errno));
		}
		client->used += (size_t)n;
	}
}

static int class_wanted(const char *cls, const char *wanted)
{
	size_t n = strlen(cls);
	const char *p = wanted;

	while ((p = strstr(p, cls)) != NULL) {
		if ((p == wanted || p[-1] == ',') && (p[n] == '\0' || p[n] == ','))
			return 1;
		p += n;
	}
	return 0;
}

int socket_client_request(struct socket_client *client, json_t *command, const char *wanted_classes,
			  int timeout_ms, json_t **reply, struct error_info *err)
{
	double deadline = 1e3 * clock_monotonic_s() + timeout_ms;
	int rc = socket_client_send(client, command, err);

	while (rc == 0) {
		json_t *msg = NULL;
		const char *cls;
		int left = timeout_ms < 0 ? -1 : (int)(deadline - 1e3 * clock_monotonic_s());

		if (timeout_ms >= 0 && left <= 0)
			return error_info_set(err, -ETIMEDOUT, "no answer from headingd in %d ms", timeout_ms);
		rc = socket_client_receive(client, left, &msg, err);
		if (rc < 0)
			return rc;
		cls = json_string_value(json_object_get(msg, "class")) ?: "";
		if (!strcmp(cls, "ERROR") || class_wanted(cls, wanted_classes)) {
			*reply = msg;
			return 0;
		}
		json_decref(msg); /* e.g. a HEADING from an earlier watch */
	}
	return rc;
}
