/* atomic_file: crash-safe replacement of small state files (see atomic_file.h). */
#include "headingd/base/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int fsync_directory_of(const char *path, struct error_info *err)
{
	char copy[PATH_MAX];
	int fd, rc = 0;

	if ((size_t)snprintf(copy, sizeof(copy), "%s", path) >= sizeof(copy))
		return error_info_set(err, -ENAMETOOLONG, "path too long: %s", path);
	fd = open(dirname(copy), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (fd < 0)
		return error_info_set(err, -errno, "cannot open the directory of %s to sync it: %s", path,
				      strerror(errno));
	if (fsync(fd) < 0)
		rc = error_info_set(err, -errno, "cannot sync the directory of %s: %s", path, strerror(errno));
	close(fd);
	return rc;
}

static int write_all(int fd, const void *data, size_t len)
{
	const char *p = data;

	while (len > 0) {
		ssize_t n = write(fd, p, len);

		if (n < 0) {
			if (errno == EINTR)
				continue;
			return -errno;
		}
		p += n;
		len -= (size_t)n;
	}
	return 0;
}

/* Point <path>.bak at the current <path> without ever removing <path>. */
static int link_backup(const char *path, const char *backup, struct error_info *err)
{
	char tmp_link[PATH_MAX + 32];

	if (access(path, F_OK) < 0)
		return 0; /* nothing to back up yet */
	snprintf(tmp_link, sizeof(tmp_link), "%s.tmp.%ld", backup, (long)getpid());
	unlink(tmp_link);
	if (link(path, tmp_link) < 0)
		return error_info_set(err, -errno, "cannot keep a backup of %s as %s: %s", path, backup,
				      strerror(errno));
	if (rename(tmp_link, backup) < 0) {
		int e = errno;

		unlink(tmp_link);
		return error_info_set(err, -e, "cannot keep a backup of %s as %s: %s", path, backup, strerror(e));
	}
	return 0;
}

int atomic_file_replace(const char *path, const void *data, size_t len, mode_t mode, bool keep_backup,
			struct error_info *err)
{
	char tmp[PATH_MAX], backup[PATH_MAX];
	int fd, rc;

	if ((size_t)snprintf(tmp, sizeof(tmp), "%s.tmp.%ld", path, (long)getpid()) >= sizeof(tmp) ||
	    (size_t)snprintf(backup, sizeof(backup), "%s.bak", path) >= sizeof(backup))
		return error_info_set(err, -ENAMETOOLONG, "path too long: %s", path);
	fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
	if (fd < 0)
		return error_info_set(err, -errno,
				      "cannot create %s: %s (check that the state directory exists and is "
				      "writable by the daemon's user)", tmp, strerror(errno));
	rc = write_all(fd, data, len);
	if (rc == 0 && fsync(fd) < 0)
		rc = -errno;
	if (close(fd) < 0 && rc == 0)
		rc = -errno;
	if (rc < 0) {
		unlink(tmp);
		return error_info_set(err, rc, "cannot write %s: %s (is the disk full?)", tmp, strerror(-rc));
	}
	if (keep_backup) {
		rc = link_backup(path, backup, err);
		if (rc < 0) {
			unlink(tmp);
			return rc;
		}
	}
	if (rename(tmp, path) < 0) {
		rc = -errno;
		unlink(tmp);
		return error_info_set(err, rc, "cannot move %s into place as %s: %s", tmp, path, strerror(-rc));
	}
	return fsync_directory_of(path, err);
}

/* What a file that is not a regular one is, for messages. */
static const char *file_kind(mode_t mode)
{
	if (S_ISDIR(mode))
		return "a directory";
	if (S_ISFIFO(mode))
		return "a FIFO";
	if (S_ISLNK(mode))
		return "a symbolic link";
	if (S_ISSOCK(mode))
		return "a socket";
	if (S_ISCHR(mode) || S_ISBLK(mode))
		return "a device";
	return "not a regular file";
}

/* Read the regular file fd (at most max_len bytes) into a NUL-terminated malloc'd buffer;
 * st gets its fstat. */
static int read_fd(int fd, const char *path, size_t max_len, char **data, size_t *len, struct stat *st,
		   struct error_info *err)
{
	char *buf;
	size_t n = 0;

	if (fstat(fd, st) < 0)
		return error_info_set(err, -errno, "cannot stat %s: %s", path, strerror(errno));
	if (S_ISDIR(st->st_mode))
		return error_info_set(err, -EISDIR, "%s is a directory, not a file: name the file in it", path);
	if (!S_ISREG(st->st_mode))
		return error_info_set(err, -EINVAL, "%s is %s, not a regular file: replace it with the file itself",
				      path, file_kind(st->st_mode));
	/* refused from its size, before reading a byte of it */
	if ((uintmax_t)st->st_size > max_len)
		return error_info_set(err, -EFBIG, "%s is larger than %zu bytes: not a headingd file?", path, max_len);
	buf = malloc(max_len + 1);
	if (!buf)
		return error_info_set(err, -ENOMEM, "out of memory reading %s", path);
	/* up to max_len + 1: a file that grew after fstat is still caught */
	while (n <= max_len) {
		ssize_t got = read(fd, buf + n, max_len + 1 - n);

		if (got < 0 && errno == EINTR)
			continue;
		if (got < 0) {
			int e = errno;

			free(buf);
			return error_info_set(err, -e, "cannot read %s: %s", path, strerror(e));
		}
		if (got == 0)
			break;
		n += (size_t)got;
	}
	if (n > max_len) {
		free(buf);
		return error_info_set(err, -EFBIG, "%s is larger than %zu bytes: not a headingd file?", path, max_len);
	}
	buf[n] = '\0';
	*data = buf;
	*len = n;
	return 0;
}

/* O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, and the whole
 * daemon with it; read_fd then refuses it for not being a regular file. */
static int read_regular(const char *path, int extra_flags, size_t max_len, char **data, size_t *len,
			struct stat *st, struct error_info *err)
{
	int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC | extra_flags);
	int rc;

	if (fd < 0) {
		if (errno == ELOOP && (extra_flags & O_NOFOLLOW))
			return error_info_set(err, -ELOOP, "%s is a symbolic link: the state directory holds only "
					      "the daemon's own files; remove it", path);
		return error_info_set(err, -errno, "cannot open %s: %s", path, strerror(errno));
	}
	rc = read_fd(fd, path, max_len, data, len, st, err);
	close(fd);
	return rc;
}

int atomic_file_read(const char *path, size_t max_len, char **data, size_t *len, struct error_info *err)
{
	struct stat st;

	return read_regular(path, 0, max_len, data, len, &st, err);
}

/* The swap is one renameat2(RENAME_EXCHANGE): the two names trade files in a single step, so
 * a kill at any instant leaves either (current, backup) or (backup, current), never one
 * generation under both names. The backup is read through O_NOFOLLOW, checked by the
 * caller's validate, given the current file's mode, and must still be the same inode when
 * the names are exchanged (the state directory belongs to the daemon's user: only it could
 * swap the file in between, and then the rollback is refused, not misapplied). */
int atomic_file_restore_backup(const char *path, atomic_file_validate_fn validate, void *user,
			       struct error_info *err)
{
	char backup[PATH_MAX + 8];
	struct stat bak_st, cur_st, now_st;
	char *data = NULL;
	size_t len = 0;
	int rc, fd;

	if ((size_t)snprintf(backup, sizeof(backup), "%s.bak", path) >= sizeof(backup))
		return error_info_set(err, -ENAMETOOLONG, "path too long: %s", path);
	if (lstat(path, &cur_st) < 0)
		return error_info_set(err, -errno, "cannot restore over %s: %s", path, strerror(errno));
	if (!S_ISREG(cur_st.st_mode))
		return error_info_set(err, -EINVAL, "%s is %s, not a regular file: the state directory holds only "
				      "the daemon's own files; remove it", path, file_kind(cur_st.st_mode));
	rc = read_regular(backup, O_NOFOLLOW, ATOMIC_FILE_STATE_MAX_BYTES, &data, &len, &bak_st, err);
	if (rc == -ENOENT)
		return error_info_set(err, -ENOENT, "there is no previous calibration to restore (%s does not exist)",
				      backup);
	if (rc < 0)
		return rc;
	rc = validate ? validate(data, len, backup, user, err) : 0;
	free(data);
	if (rc < 0)
		return rc;
	fd = open(backup, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
	if (fd < 0)
		return error_info_set(err, -errno, "cannot open %s: %s", backup, strerror(errno));
	if (fstat(fd, &now_st) < 0 || now_st.st_ino != bak_st.st_ino || now_st.st_dev != bak_st.st_dev) {
		close(fd);
		return error_info_set(err, -EAGAIN, "%s changed while it was checked: try the rollback again", backup);
	}
	if (fchmod(fd, cur_st.st_mode & 07777) < 0 || fsync(fd) < 0) {
		rc = -errno;
		close(fd);
		return error_info_set(err, rc, "cannot prepare %s: %s", backup, strerror(-rc));
	}
	close(fd);
	if (renameat2(AT_FDCWD, backup, AT_FDCWD, path, RENAME_EXCHANGE) < 0)
		return error_info_set(err, -errno, "cannot exchange %s and %s: %s (the file system must support "
				      "renameat2 RENAME_EXCHANGE)", path, backup, strerror(errno));
	return fsync_directory_of(path, err);
}

/* "<base>.tmp.<digits>" or "<base>.bak.tmp.<digits>": the pid, or 0 when name is neither. */
static long stale_pid(const char *name, const char *base)
{
	size_t blen = strlen(base);
	const char *rest, *p;
	long pid = 0;

	if (strncmp(name, base, blen) != 0)
		return 0;
	rest = name + blen;
	if (strncmp(rest, ".bak", 4) == 0)
		rest += 4;
	if (strncmp(rest, ".tmp.", 5) != 0)
		return 0;
	p = rest + 5;
	if (*p == '\0')
		return 0;
	for (; *p; p++) {
		if (*p < '0' || *p > '9' || pid > 4194304L) /* above Linux's pid_max: not ours */
			return 0;
		pid = pid * 10 + (*p - '0');
	}
	return pid;
}

int atomic_file_clean_stale(const char *path)
{
	char dir_buf[PATH_MAX], base_buf[PATH_MAX], victim[PATH_MAX * 2 + 2];
	const char *dir, *base;
	struct dirent *ent;
	DIR *d;
	int removed = 0;

	if (strlen(path) >= sizeof(dir_buf))
		return -ENAMETOOLONG;
	snprintf(dir_buf, sizeof(dir_buf), "%s", path);
	snprintf(base_buf, sizeof(base_buf), "%s", path);
	dir = dirname(dir_buf);
	base = basename(base_buf);
	d = opendir(dir);
	if (!d)
		return -errno;
	while ((ent = readdir(d)) != NULL) {
		long pid = stale_pid(ent->d_name, base);

		if (pid <= 0 || pid == (long)getpid())
			continue;
		if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
			continue; /* alive (or not ours to ask about): it may still be writing */
		snprintf(victim, sizeof(victim), "%s/%s", dir, ent->d_name);
		if (unlink(victim) == 0)
			removed++;
	}
	closedir(d);
	return removed;
}
