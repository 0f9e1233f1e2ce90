/* replay_run.h: run `headingd replay ARGS` (HEADINGD_BIN, else the build's) as the unit tests of
 * replay that judge its stdout against the recording's truth do: each stdout line parsed as JSON
 * goes to a callback (NULL for a line that is not JSON), stderr is kept. */
#ifndef HEADINGD_TESTS_REPLAY_RUN_H
#define HEADINGD_TESTS_REPLAY_RUN_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

typedef void (*replay_run_line_fn)(json_t *line, void *ctx);

/* pclose's status, or -1 when replay could not be started; err holds its stderr. */
static inline int replay_run(const char *args, replay_run_line_fn fn, void *ctx, char *err, size_t err_len)
{
	const char *bin = getenv("HEADINGD_BIN");
	char cmd[2048], line[4096], errpath[] = "/tmp/headingd_replay_run_err_XXXXXX";
	int efd = mkstemp(errpath), status;
	FILE *p, *e;

	err[0] = '\0';
	if (efd >= 0)
		close(efd);
	snprintf(cmd, sizeof(cmd), "'%s' replay %s 2>%s", bin ? bin : HEADINGD_BINARY_DIR "/headingd", args, errpath);
	p = popen(cmd, "r");
	if (!p) {
		unlink(errpath);
		return -1;
	}
	while (fgets(line, sizeof(line), p)) {
		json_t *o = json_loads(line, 0, NULL);

		fn(o, ctx);
		json_decref(o);
	}
	status = pclose(p);
	e = fopen(errpath, "r");
	if (e) {
		size_t n = fread(err, 1, err_len - 1, e);

		err[n] = '\0';
		fclose(e);
	}
	unlink(errpath);
	return status;
}

#endif
