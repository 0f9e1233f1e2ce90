/* atomic_file: content after replace and restore; a child killed with SIGKILL at random
 * points during replace never leaves a torn or missing file. */
#include "check.h"

#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "headingd/atomic_file.h"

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
	return check_exit();
}
