/* socket_listen: safe creation of the listening socket file (see include/headingd/publish/socket/socket_listen.h). */
#include "headingd/publish/socket/socket_listen.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "headingd/publish/socket/peer_auth.h"

static int fill_address(const char *path, struct sockaddr_un *addr, struct error_info *err)
{
	size_t len = path ? strlen(path) : 0;

	memset(addr, 0, sizeof(*addr));
	addr->sun_family = AF_UNIX;
	if (len == 0 || len >= sizeof(addr->sun_path))
		return error_info_set(err, -ENAMETOOLONG,
				      "socket path \"%s\" is empty or longer than %zu bytes: choose a shorter path",
				      path ? path : "", sizeof(addr->sun_path) - 1);
	memcpy(addr->sun_path, path, len);
	return 0;
}

/* A left-over socket file: remove it if nobody answers on it. */
static int remove_stale(const char *path, const struct sockaddr_un *addr, struct error_info *err)
{
	struct stat st;
	int probe, rc;

	if (lstat(path, &st) < 0) {
		if (errno == ENOENT)
			return 0;
		return error_info_set(err, -errno, "cannot inspect %s: %s; check the directory's permissions",
				      path, strerror(errno));
	}
	if (!S_ISSOCK(st.st_mode))
		return error_info_set(err, -EEXIST,
				      "%s exists and is not a socket: remove it or configure another socket path", path);
	probe = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (probe < 0)
		return error_info_set(err, -errno, "socket(): %s", strerror(errno));
	rc = connect(probe, (const struct sockaddr *)addr, sizeof(*addr));
	/* EAGAIN: the listener's backlog is full, which also means it is alive. */
	if (rc == 0 || errno == EAGAIN || errno == EINPROGRESS) {
		close(probe);
		return error_info_set(err, -EADDRINUSE,
				      "another process is listening on %s: stop it first (systemctl stop headingd) "
				      "or configure another socket path", path);
	}
	close(probe);
	if (unlink(path) < 0 && errno != ENOENT)
		return error_info_set(err, -errno, "cannot remove the stale socket %s: %s", path, strerror(errno));
	return 0;
}

int socket_listen_open(const char *path, unsigned mode, const char *group, int backlog,
		       struct socket_listen_file *file, struct error_info *err)
{
	struct sockaddr_un addr;
	struct stat st;
	gid_t gid = (gid_t)-1;
	mode_t old_umask;
	char bind_storage[sizeof(addr.sun_path)];
	const char *bind_path = path;
	int fd, rc;

	rc = fill_address(path, &addr, err);
	if (rc < 0)
		return rc;
	if (group && group[0]) {
		rc = peer_auth_resolve_group(group, &gid, err);
		if (rc < 0)
			return error_info_prefix(err, "socket group");
	}
	rc = remove_stale(path, &addr, err);
	if (rc < 0)
		return rc;
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return error_info_set(err, -errno, "socket(): %s", strerror(errno));
	/* Bind under a temporary name and rename it into place once it listens: a client that
	 * sees the socket file can then always connect (bind-then-listen leaves a window in
	 * which connect() is refused). Paths too long for the suffix bind directly. */
	{
		struct sockaddr_un tmp_addr = addr;
		size_t len = strlen(path);

		if (len + 16 < sizeof(tmp_addr.sun_path)) {
			snprintf(tmp_addr.sun_path + len, sizeof(tmp_addr.sun_path) - len, ".%ld.tmp", (long)getpid());
			unlink(tmp_addr.sun_path);
			memcpy(bind_storage, tmp_addr.sun_path, sizeof(bind_storage));
			bind_path = bind_storage;
			addr = tmp_addr;
		}
	}
	/* The loop is single-threaded, so changing the process umask for one call is safe. */
	old_umask = umask((mode_t)(0777 & ~mode));
	rc = bind(fd, (const struct sockaddr *)&addr, sizeof(addr));
	umask(old_umask);
	if (rc < 0) {
		rc = -errno;
		close(fd);
		return error_info_set(err, rc, "cannot bind %s: %s; check that its directory exists and is "
				      "writable by the daemon (RuntimeDirectory=headingd)", path, strerror(-rc));
	}
	if (gid != (gid_t)-1 && chown(bind_path, (uid_t)-1, gid) < 0) {
		rc = -errno;
		goto fail;
	}
	if (chmod(bind_path, (mode_t)(mode & 07777)) < 0 || lstat(bind_path, &st) < 0) {
		rc = -errno;
		goto fail;
	}
	file->dev = st.st_dev;
	file->ino = st.st_ino;
	if (listen(fd, backlog) < 0) {
		rc = -errno;
		unlink(bind_path);
		close(fd);
		return error_info_set(err, rc, "listen on %s: %s", path, strerror(-rc));
	}
	if (bind_path != path && rename(bind_path, path) < 0) {
		rc = -errno;
		unlink(bind_path);
		close(fd);
		return error_info_set(err, rc, "cannot move the socket into place as %s: %s", path, strerror(-rc));
	}
	return fd;
fail:
	unlink(bind_path);
	close(fd);
	return error_info_set(err, rc, "cannot set owner group \"%s\" / mode %03o on %s: %s; the daemon's user "
			      "must be a member of that group", group ? group : "", mode, path, strerror(-rc));
}

void socket_listen_remove(const char *path, const struct socket_listen_file *file)
{
	struct stat st;

	if (lstat(path, &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == file->dev && st.st_ino == file->ino)
		unlink(path);
}
