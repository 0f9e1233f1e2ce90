/* atomic_file: content after replace and restore; a child killed with SIGKILL at random
 * points during replace never leaves a torn or missing file. */
#include "check.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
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
	CHECK_INT_EQ(atomic_file_restore_backup(path, &err), 0);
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
	return check_exit();
}
