/* test_replay_disruptors: `headingd replay` learns a disruptor's field offline from a recorded
 * CSV with a disruptor_NAME column, as the daemon does live (issue 15 item 3). The recording is
 * the simulated drive of disruptor_drive.h (an 8 uT motor on 30 % of the time, written as
 * `headingd record` writes it, with ground truth); the replayed headings are compared with
 * the truth: from 60 s on >= 99 % valid, the RMS error with the motor on within 0.3 deg of
 * the motor-off one; with `[disruptors] learn = off` the line holds as before (60 % valid). */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <jansson.h>

#include "check.h"
#include "disruptor_drive.h"
#include "replay_run.h"

struct tally {
	int status;
	long counted, valid, on_counted, on_valid, n_on, n_off;
	double sq_on, sq_off;
	char err[4096];
};

/* One replayed heading into the tally. */
static void tally_line(json_t *o, void *ctx)
{
	struct tally *t = ctx;
	double tt = json_number_value(json_object_get(o, "t"));
	bool on = disruptor_drive_line_on(tt), valid = json_is_true(json_object_get(o, "valid"));

	if (!o || tt < 60.0)
		return;
	t->counted++;
	t->on_counted += on;
	if (valid) {
		double err = angle_diff_deg(json_number_value(json_object_get(o, "heading_mag")),
					    json_number_value(json_object_get(o, "true_heading_mag")));

		t->valid++;
		t->on_valid += on;
		if (on) {
			t->sq_on += err * err;
			t->n_on++;
		} else {
			t->sq_off += err * err;
			t->n_off++;
		}
	}
}

static void replay(const char *csv, const char *conf, struct tally *t)
{
	char args[1024];

	memset(t, 0, sizeof(*t));
	snprintf(args, sizeof(args), "--input '%s' %s%s%s", csv, conf ? "--config '" : "", conf ? conf : "",
		 conf ? "'" : "");
	t->status = replay_run(args, tally_line, t, t->err, sizeof(t->err));
}

int main(void)
{
	const struct disruptor_drive_cell cell = { 51.0, 66.0, SIM_PART_LSM303DLHC, 1.0, 100.0, false };
	char dir[] = "/tmp/test_replay_disruptors_XXXXXX", csv[128], conf[128], rm[200];
	struct tally on, off;
	FILE *f;

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	snprintf(csv, sizeof(csv), "%s/drive.csv", dir);
	snprintf(conf, sizeof(conf), "%s/off.conf", dir);
	CHECK_INT_EQ(disruptor_drive_record(&cell, 5, 120.0, csv), 0);
	f = fopen(conf, "w");
	CHECK(f != NULL);
	if (f) {
		fputs("[disruptors]\nlearn = off\n", f);
		fclose(f);
	}

	replay(csv, NULL, &on);
	CHECK_INT_EQ(on.status, 0);
	CHECK_MSG(strstr(on.err, "disruptor motor: learnt, field") != NULL, "stderr: %s", on.err);
	CHECK(on.counted > 5900);
	CHECK_MSG(on.valid >= 0.99 * (double)on.counted, "valid %ld of %ld", on.valid, on.counted);
	CHECK_MSG(on.on_valid >= 0.98 * (double)on.on_counted, "on: valid %ld of %ld", on.on_valid, on.on_counted);
	CHECK(on.n_on > 1700 && on.n_off > 4000);
	if (on.n_on && on.n_off)
		CHECK_NEAR(sqrt(on.sq_on / (double)on.n_on), sqrt(on.sq_off / (double)on.n_off), 0.3);

	replay(csv, conf, &off);
	CHECK_INT_EQ(off.status, 0);
	CHECK_MSG(strstr(off.err, "disruptor motor: learning, 0 samples") != NULL, "stderr: %s", off.err);
	CHECK_NEAR(100.0 * (double)off.valid / (double)off.counted, 60.0, 2.0);
	CHECK_INT_EQ(off.on_valid, 0);

	snprintf(rm, sizeof(rm), "rm -rf '%s'", dir);
	if (system(rm) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
