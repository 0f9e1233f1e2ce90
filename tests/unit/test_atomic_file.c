/* atomic_file: content after replace and restore; a child killed with SIGKILL at random
 * points during replace never leaves a torn or missing file. */
#include "check.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "headingd/base/atomic_file.h"

static char dir_template[] = "/tmp/headingd-atomic.XXXXXX";

static int file_equals(const char *path, const char *expect)
{
	char *data = NULL;
	size_t len = 0;
	int same;

	if (atomic_file_read(path, 1 << 22, &data, &len, NULL) < 0)
		return 0;
	same = len == strlen(expect) && !memcmp(data, expect, len);
	free(data);
	return same;
}

/* Entries of dir named <base>.tmp.<digits> or <base>.bak.tmp.<digits>. */
static int count_stale(const char *dir, const char *base)
{
	DIR *d = opendir(dir);
	struct dirent *ent;
	int n = 0;
	size_t blen = strlen(base);

	if (!d)
		return -1;
	while ((ent = readdir(d)) != NULL) {
		const char *rest = ent->d_name + blen;

		if (strncmp(ent->d_name, base, blen) != 0)
			continue;
		if (strncmp(rest, ".bak", 4) == 0)
			rest += 4;
		if (strncmp(rest, ".tmp.", 5) != 0 || rest[5] == '\0' || strspn(rest + 5, "0123456789") != strlen(rest + 5))
			continue;
		n++;
	}
	closedir(d);
	return n;
}

static int refuse_all(const char *data, size_t len, const char *name, void *user, struct error_info *err)
{
	(void)data;
	(void)len;
	(void)user;
	return error_info_set(err, -EINVAL, "%s: refused by the validator", name);
}

/* Issue 13 item 5: rollback validates and refuses what is not a plain file of its own; a
 * kill at any instant of the swap leaves both generations. */
static void test_restore(const char *dir)
{
	char path[256], bak[256], target[256];
	struct error_info err;
	struct stat st;

	snprintf(path, sizeof(path), "%s/r.json", dir);
	snprintf(bak, sizeof(bak), "%s/r.json.bak", dir);
	snprintf(target, sizeof(target), "%s/foreign", dir);

	/* the backup a symlink to another file: refused, nothing moved */
	CHECK_INT_EQ(atomic_file_replace(path, "current", 7, 0600, false, &err), 0);
	CHECK_INT_EQ(atomic_file_replace(target, "secret", 6, 0644, false, &err), 0);
	CHECK_INT_EQ(symlink(target, bak), 0);
	CHECK_INT_EQ(atomic_file_restore_backup(path, NULL, NULL, &err), -ELOOP);
	CHECK_MSG(strstr(err.text, "is a symbolic link") && !strstr(err.text, "secret"), "%s", err.text);
	CHECK(file_equals(path, "current"));
	unlink(bak);
	/* a FIFO: refused without blocking */
	CHECK_INT_EQ(mkfifo(bak, 0600), 0);
	CHECK_INT_EQ(atomic_file_restore_backup(path, NULL, NULL, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "is a FIFO") != NULL, "%s", err.text);
	unlink(bak);
	/* the validator's refusal stops the swap */
	CHECK_INT_EQ(atomic_file_replace(bak, "previous", 8, 0644, false, &err), 0);
	CHECK_INT_EQ(atomic_file_restore_backup(path, refuse_all, NULL, &err), -EINVAL);
	CHECK(strstr(err.text, "refused by the validator") != NULL);
	CHECK(file_equals(path, "current") && file_equals(bak, "previous"));
	/* accepted: swapped, and the restored file has the mode the current one had */
	CHECK_INT_EQ(atomic_file_restore_backup(path, NULL, NULL, &err), 0);
	CHECK(file_equals(path, "previous") && file_equals(bak, "current"));
	CHECK_INT_EQ(stat(path, &st), 0);
	CHECK_INT_EQ(st.st_mode & 07777, 0600);
	/* the current file a symlink: refused too */
	unlink(path);
	CHECK_INT_EQ(symlink(target, path), 0);
	CHECK_INT_EQ(atomic_file_restore_backup(path, NULL, NULL, &err), -EINVAL);
	CHECK(strstr(err.text, "is a symbolic link") != NULL);
	unlink(path);
	CHECK(file_equals(target, "secret"));

	/* kill -9 during rollbacks: the two names always hold the two generations. */
	CHECK_INT_EQ(atomic_file_replace(path, "generation-A", 12, 0644, false, &err), 0);
	CHECK_INT_EQ(atomic_file_replace(bak, "generation-B", 12, 0644, false, &err), 0);
	int lost = 0;
	srand(11);
	for (int i = 0; i < 120; i++) {
		pid_t pid = fork();

		if (pid == 0)
			for (;;)
				atomic_file_restore_backup(path, NULL, NULL, NULL);
		struct timespec ts = { 0, (long)(rand() % 2000) * 1000L };
		nanosleep(&ts, NULL);
		kill(pid, SIGKILL);
		waitpid(pid, NULL, 0);
		atomic_file_clean_stale(path);
		if (!((file_equals(path, "generation-A") && file_equals(bak, "generation-B")) ||
		      (file_equals(path, "generation-B") && file_equals(bak, "generation-A"))))
			lost++;
	}
	CHECK_INT_EQ(lost, 0);
	unlink(path);
	unlink(bak);
	unlink(target);
}

int main(void)
{
	char path[256], bak[256];
	struct error_info err;
	char *dir = mkdtemp(dir_template);
	static char big_a[200000], big_b[200000];

	CHECK(dir != NULL);
	snprintf(path, sizeof(path), "%s/calibration.json", dir);
	snprintf(bak, sizeof(bak), "%s/calibration.json.bak", dir);

	CHECK_INT_EQ(atomic_file_replace(path, "one", 3, 0644, true, &err), 0);
	CHECK(file_equals(path, "one"));
	CHECK_INT_EQ(access(bak, F_OK), -1); /* no previous file, no backup */
	CHECK_INT_EQ(atomic_file_replace(path, "two", 3, 0644, true, &err), 0);
	CHECK(file_equals(path, "two"));
	CHECK(file_equals(bak, "one"));
	CHECK_INT_EQ(atomic_file_restore_backup(path, NULL, NULL, &err), 0);
	CHECK(file_equals(path, "one"));
	CHECK(file_equals(bak, "two"));
	CHECK_INT_EQ(atomic_file_replace("/nonexistent-dir/x.json", "x", 1, 0644, true, &err), -ENOENT);
	CHECK(strstr(err.text, "state directory") != NULL);

	/* kill -9 loop: the file is always exactly A or exactly B. */
	memset(big_a, 'a', sizeof(big_a) - 1);
	memset(big_b, 'b', sizeof(big_b) - 1);
	CHECK_INT_EQ(atomic_file_replace(path, big_a, strlen(big_a), 0644, true, &err), 0);
	srand(7);
	int torn = 0;
	for (int i = 0; i < 60; i++) {
		pid_t pid = fork();

		if (pid == 0) {
			for (;;) {
				atomic_file_replace(path, big_b, strlen(big_b), 0644, true, NULL);
				atomic_file_replace(path, big_a, strlen(big_a), 0644, true, NULL);
			}
		}
		struct timespec ts = { 0, (long)(rand() % 3000) * 1000L };
		nanosleep(&ts, NULL);
		kill(pid, SIGKILL);
		waitpid(pid, NULL, 0);
		if (!file_equals(path, big_a) && !file_equals(path, big_b))
			torn++;
	}
	CHECK_INT_EQ(torn, 0);

	/* What the killed writers left: <path>.tmp.<pid> / <path>.bak.tmp.<pid> of dead pids.
	 * Plant one more of a dead pid (a reaped child) and one of a live one (ourselves'
	 * parent, still running), and one that only looks similar. */
	{
		char name[512], live[512], other[512];
		pid_t dead = fork();

		if (dead == 0)
			_exit(0);
		waitpid(dead, NULL, 0);
		snprintf(name, sizeof(name), "%s.tmp.%ld", path, (long)dead);
		snprintf(live, sizeof(live), "%s.tmp.%ld", path, (long)getppid());
		snprintf(other, sizeof(other), "%s.tmp.notapid", path);
		CHECK(fclose(fopen(name, "w")) == 0);
		CHECK(fclose(fopen(live, "w")) == 0);
		CHECK(fclose(fopen(other, "w")) == 0);
		int stale = count_stale(dir, "calibration.json");
		CHECK(stale >= 2); /* the planted dead one and the live one, at least */
		int removed = atomic_file_clean_stale(path);
		CHECK_INT_EQ(removed, stale - 1);
		CHECK_INT_EQ(count_stale(dir, "calibration.json"), 1);
		CHECK(access(live, F_OK) == 0 && access(other, F_OK) == 0 && access(name, F_OK) != 0);
		CHECK(file_equals(path, big_a) || file_equals(path, big_b));
		CHECK(access(bak, F_OK) == 0);
		unlink(live);
		unlink(other);
		CHECK_INT_EQ(atomic_file_clean_stale("/nonexistent-dir/calibration.json"), -ENOENT);
	}
	test_restore(dir);
	return check_exit();
}
