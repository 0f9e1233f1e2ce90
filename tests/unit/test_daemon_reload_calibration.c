/* test_daemon_reload_calibration: a reload (SIGHUP, daemon_reload) reads the calibration file
 * again. When the file holds the calibration in force, the engine's state must stay: a step
 * hold's open episode (gate_step.h) thrown away lets the disturbed field be learnt as clean
 * and its headings (up to 7 deg off at 42 uT / -13 deg for 5 uT) published as valid; the
 * hard-iron tracker's unsaved learning is lost the same way. A file that changed starts the
 * engine afresh (the frame of everything it learnt changed).
 *
 * Ground truth: the engine on a level turn at 30 deg/s at 42 uT / -13 deg (0.3 uT of noise,
 * 100 Hz) through an identity calibration, with a 5 uT step along body y from t = 5 s; the
 * test knows every reading from 5 s on carries it. Checked: the same file loaded again at
 * 6 s: the episode holds on and every reading to 8.5 s (inside step_hold_s) is held; a file
 * with another offset loaded: the episode ends (the gate starts afresh). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/calib/calib_file.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/engine/heading_engine.h"
#include "level_turn_sample.h"

#define RATE_HZ 100.0
#define STEP_AT_S 5.0

static void write_calibration(const char *path, double offset_x_ut)
{
	struct calibration cal;
	struct calib_file_meta meta;
	struct error_info err;

	calibration_identity(&cal);
	cal.has_mag = true;
	cal.mag.offset[0] = offset_x_ut;
	cal.field_reference_ut = 42.0;
	cal.has_dip_reference = true;
	cal.dip_reference_deg = -13.0;
	memset(&meta, 0, sizeof(meta));
	snprintf(meta.method, sizeof(meta.method), "ellipsoid");
	snprintf(meta.sensor_part, sizeof(meta.sensor_part), "lsm303dlhc");
	meta.sample_count = 100;
	CHECK_INT_EQ(calib_file_write_path(path, &cal, &meta, &err), 0);
}

/* the readings from t_from_s to t_to_s; returns how many were published valid */
static long drive(struct heading_engine *e, double t_from_s, double t_to_s)
{
	long valid = 0;

	for (long i = lround(t_from_s * RATE_HZ); i < lround(t_to_s * RATE_HZ); i++) {
		double t = (double)i / RATE_HZ;
		struct heading_output out;
		struct sample s;

		level_turn_sample(t, 42.0, -13.0, t >= STEP_AT_S ? 5.0 : 0.0, 53, i, &s);
		heading_engine_step(e, &s, false, &out);
		valid += out.valid;
	}
	return valid;
}

int main(void)
{
	char dir[] = "/tmp/test_daemon_reload_calibration.XXXXXX", path[256], cmd[300];
	static struct heading_engine engine;
	struct daemon_calibration c;
	struct error_info err;
	long valid;

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	snprintf(path, sizeof(path), "%s/calibration.json", dir);
	write_calibration(path, 0.0);
	heading_engine_init(&engine, NULL, NULL, NULL);
	CHECK_INT_EQ(daemon_calibration_init(&c, &engine, (struct daemon_note){ 0 }, &err), 0);
	daemon_calibration_load(&c, path);
	CHECK(c.info.loaded);
	valid = drive(&engine, 0.0, STEP_AT_S);
	CHECK_MSG(valid > 4 * (long)RATE_HZ, "%ld of %ld valid before the step", valid, (long)(STEP_AT_S * RATE_HZ));
	drive(&engine, STEP_AT_S, 6.0);
	CHECK(engine.step.state == GATE_STEP_EPISODE);

	/* the reload: the same file */
	daemon_calibration_load(&c, path);
	CHECK_MSG(engine.step.state == GATE_STEP_EPISODE, "the same calibration loaded again ended the episode");
	valid = drive(&engine, 6.0, 8.5);
	printf("after loading the same file mid-episode: %ld of %ld readings with the step on published\n", valid,
	       lround(2.5 * RATE_HZ));
	CHECK_INT_EQ(valid, 0);

	/* another file: a new frame, started afresh */
	write_calibration(path, 1.0);
	daemon_calibration_load(&c, path);
	CHECK(c.info.loaded);
	CHECK(engine.calibration.mag.offset[0] == 1.0);
	CHECK(engine.step.state == GATE_STEP_IDLE);

	daemon_calibration_free(&c);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
