/* atomic_file: crash-safe replacement of small state files (see atomic_file.h). */
#include "headingd/base/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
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

int atomic_file_restore_backup(const char *path, struct error_info *err)
{
	char backup[PATH_MAX + 8];
	char *data = NULL;
	size_t len = 0;
	int rc;

	snprintf(backup, sizeof(backup), "%s.bak", path);
	rc = atomic_file_read(backup, 1u << 20, &data, &len, err);
	if (rc < 0)
		return rc == -ENOENT ? error_info_set(err, -ENOENT, "there is no previous calibration to "
						      "restore (%s does not exist)", backup)
				     : rc;
	rc = atomic_file_replace(path, data, len, 0644, true, err);
	free(data);
	return rc;
}

int atomic_file_read(const char *path, size_t max_len, char **data, size_t *len, struct error_info *err)
{
	FILE *f = fopen(path, "rbe");
	char *buf;
	size_t n;

	if (!f)
		return error_info_set(err, -errno, "cannot open %s: %s", path, strerror(errno));
	buf = malloc(max_len + 1);
	if (!buf) {
		fclose(f);
		return error_info_set(err, -ENOMEM, "out of memory reading %s", path);
	}
	n = fread(buf, 1, max_len + 1, f);
	if (ferror(f)) {
		int e = errno;

		fclose(f);
		free(buf);
		return error_info_set(err, -e, "cannot read %s: %s", path, strerror(e));
	}
	fclose(f);
	if (n > max_len) {
		free(buf);
		return error_info_set(err, -EFBIG, "%s is larger than %zu bytes: not a headingd file?", path,
				      max_len);
	}
	buf[n] = '\0';
	*data = buf;
	*len = n;
	return 0;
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
