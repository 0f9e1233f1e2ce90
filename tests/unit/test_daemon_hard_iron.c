/* test_daemon_hard_iron: what the daemon does with a hard-iron change the tracker applied
 * (daemon_calibration_hard_iron_tick): it saves it as a new calibration generation that
 * gives the very field the correction gave (ground truth: the engine's corrected body field
 * for the same raw readings, before and after, through a mount with a remap and a
 * boresight and a calibration with soft iron), keeps the previous file for rollback, saves
 * at most once per interval, and `calibrate --rollback` restores the previous offset. The
 * policy: [tracking] hard_iron = auto tracks after a planar calibration only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "headingd/calib/calib_file.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/base/vec3.h"

static const double raw_readings[3][3] = { { 31.0, -4.0, -40.0 }, { -12.0, 22.0, -47.0 }, { 5.0, 5.0, 30.0 } };

static void write_calibration_reason(const char *path, const char *method, const char *reason)
{
	struct calibration cal;
	struct calib_file_meta meta;
	struct error_info err;

	calibration_identity(&cal);
	cal.has_mag = true;
	cal.mag.offset[0] = 10.0;
	cal.mag.offset[1] = -5.0;
	cal.mag.offset[2] = 3.0;
	cal.mag.matrix[0][0] = 1.1;
	cal.mag.matrix[1][1] = 0.9;
	cal.mag.matrix[0][1] = cal.mag.matrix[1][0] = 0.03;
	mat3_from_euler_zyx(0.01, -0.02, 0.015, cal.mag_alignment);
	cal.field_reference_ut = 50.0;
	cal.has_dip_reference = true;
	cal.dip_reference_deg = 66.0;
	memset(&meta, 0, sizeof(meta));
	snprintf(meta.method, sizeof(meta.method), "%s", method);
	snprintf(meta.method_reason, sizeof(meta.method_reason), "%s", reason);
	snprintf(meta.sensor_part, sizeof(meta.sensor_part), "lsm303dlhc");
	meta.sample_count = 100;
	CHECK_INT_EQ(calib_file_write_path(path, &cal, &meta, &err), 0);
}

static void write_calibration(const char *path, const char *method)
{
	write_calibration_reason(path, method, "");
}

/* The engine's corrected body field for raw: M A W (raw - b) - the tracker's correction. */
static void corrected_body(const struct heading_engine *e, const double raw[3], double out[3])
{
	double cal_ut[3], body[3];

	calibration_apply_mag(&e->calibration, raw, cal_ut);
	mount_apply(&e->config.mount, cal_ut, body);
	hard_iron_tracker_correct(&e->hard_iron, body, out);
}

static void test_save_and_rollback(const char *dir)
{
	struct heading_engine_config cfg;
	struct heading_engine engine;
	struct daemon_calibration c;
	struct config_tracking tracking = { CONFIG_HARD_IRON_AUTO, 600.0 };
	struct config_calibration ccfg;
	struct error_info err;
	struct socket_command cmd;
	struct socket_peer peer;
	char path[512], bak[600];
	double before[3][3], after[3][3], offset_before[3];
	json_t *reply;

	snprintf(path, sizeof(path), "%s/calibration.json", dir);
	snprintf(bak, sizeof(bak), "%s.bak", path);
	write_calibration(path, "planar");
	heading_engine_config_defaults(&cfg);
	CHECK_INT_EQ(mount_config_parse_remap("-y, x, z", &cfg.mount), 0);
	mount_config_set_boresight_euler_deg(&cfg.mount, 1.0, -2.0, 3.0);
	heading_engine_init(&engine, &cfg, NULL, NULL);
	CHECK_INT_EQ(daemon_calibration_init(&c, &engine, (struct daemon_note){ 0 }, &err), 0);
	daemon_calibration_set_tracking(&c, &tracking);
	daemon_calibration_load(&c, path);
	CHECK(c.info.loaded);
	CHECK_INT_EQ(engine.hard_iron.state, HARD_IRON_TRACKING);   /* auto + planar */
	memcpy(offset_before, engine.calibration.mag.offset, sizeof(offset_before));

	/* the tracker has applied a 4 uT change (as after a resolved step) */
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 2.0;
	engine.hard_iron.applied_ut[1] = engine.hard_iron.target_ut[1] = -3.0;
	engine.hard_iron.applied_ut[2] = engine.hard_iron.target_ut[2] = 1.5;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	for (int i = 0; i < 3; i++)
		corrected_body(&engine, raw_readings[i], before[i]);
	daemon_calibration_hard_iron_tick(&c, path, 100.0);
	CHECK_INT_EQ(c.hard_iron.saves, 1);
	CHECK(access(bak, F_OK) == 0);
	/* the new generation is in force, the tracker starts afresh from it, and it gives the
	 * same field as the old calibration with the correction */
	CHECK_NEAR(vec3_norm(engine.hard_iron.applied_ut), 0.0, 0.0);
	CHECK_INT_EQ(engine.hard_iron.state, HARD_IRON_TRACKING);
	for (int i = 0; i < 3; i++) {
		corrected_body(&engine, raw_readings[i], after[i]);
		for (int k = 0; k < 3; k++)
			CHECK_NEAR(after[i][k], before[i][k], 1e-9);
	}
	CHECK(strstr(c.info.method, "planar") != NULL);
	/* status: the change since the fit is still the whole 4 uT (the save reset the tracker),
	 * none of it unsaved */
	{
		json_t *st = daemon_calibration_hard_iron_status(&c);
		static const double applied[3] = { 2.0, -3.0, 1.5 };

		CHECK(st != NULL);
		for (int k = 0; k < 3; k++) {
			CHECK_NEAR(json_real_value(json_array_get(json_object_get(st, "offset_change_ut"), k)),
				   applied[k], 1e-12);
			CHECK_NEAR(json_real_value(json_array_get(json_object_get(st, "unsaved_change_ut"), k)), 0.0,
				   0.0);
		}
		json_decref(st);
	}

	/* rate-limited: another change 5 min later is applied but not saved */
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 1.0;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	daemon_calibration_hard_iron_tick(&c, path, 400.0);
	CHECK_INT_EQ(c.hard_iron.saves, 1);
	CHECK_NEAR(engine.hard_iron.applied_ut[0], 1.0, 0.0);
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 0.0;
	engine.hard_iron.state = HARD_IRON_TRACKING;

	/* calibrate --rollback: the offset before the save is back */
	memset(&cmd, 0, sizeof(cmd));
	cmd.name = "calibrate";
	cmd.action = "rollback";
	memset(&peer, 0, sizeof(peer));
	peer.client_id = 1;
	memset(&ccfg, 0, sizeof(ccfg));
	snprintf(ccfg.file, sizeof(ccfg.file), "%s", path);
	ccfg.max_residual_pct = 3.0;
	reply = daemon_calibration_command(&c, &ccfg, "", &cmd, &peer, 500.0);
	CHECK(reply != NULL);
	json_decref(reply);
	for (int k = 0; k < 3; k++)
		CHECK_NEAR(engine.calibration.mag.offset[k], offset_before[k], 1e-12);
	/* ...and the calibration in force is the fitted one again: no change since the fit */
	CHECK_NEAR(vec3_norm(c.hard_iron.saved_change_ut), 0.0, 0.0);

	/* two saves in a row: the change since the fit is their sum, only the latest unsaved */
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 1.0;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	daemon_calibration_hard_iron_tick(&c, path, 1000.0);
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 0.5;
	engine.hard_iron.applied_ut[1] = engine.hard_iron.target_ut[1] = -1.0;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	daemon_calibration_hard_iron_tick(&c, path, 1700.0);
	CHECK_INT_EQ(c.hard_iron.saves, 3);
	engine.hard_iron.applied_ut[2] = engine.hard_iron.target_ut[2] = 0.25;
	{
		json_t *st = daemon_calibration_hard_iron_status(&c);
		static const double since_fit[3] = { 1.5, -1.0, 0.25 };

		for (int k = 0; k < 3; k++)
			CHECK_NEAR(json_real_value(json_array_get(json_object_get(st, "offset_change_ut"), k)),
				   since_fit[k], 1e-12);
		CHECK_NEAR(json_real_value(json_array_get(json_object_get(st, "unsaved_change_ut"), 2)), 0.25, 0.0);
		json_decref(st);
	}
	daemon_calibration_free(&c);
}

/* auto is off after any other calibration; on is on; a small change is not saved. */
static void test_policy(const char *dir)
{
	struct heading_engine engine;
	struct daemon_calibration c;
	struct config_tracking tracking = { CONFIG_HARD_IRON_AUTO, 600.0 };
	struct error_info err;
	char path[512];

	snprintf(path, sizeof(path), "%s/ellipsoid.json", dir);
	write_calibration(path, "ellipsoid");
	heading_engine_init(&engine, NULL, NULL, NULL);
	CHECK_INT_EQ(daemon_calibration_init(&c, &engine, (struct daemon_note){ 0 }, &err), 0);
	daemon_calibration_set_tracking(&c, &tracking);
	daemon_calibration_load(&c, path);
	CHECK_INT_EQ(engine.hard_iron.state, HARD_IRON_OFF);
	tracking.hard_iron = CONFIG_HARD_IRON_ON;
	daemon_calibration_set_tracking(&c, &tracking);
	daemon_calibration_load(&c, path);
	CHECK_INT_EQ(engine.hard_iron.state, HARD_IRON_TRACKING);
	/* 0.3 uT: below twice min_change_ut, not worth a generation */
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 0.3;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	daemon_calibration_hard_iron_tick(&c, path, 10.0);
	CHECK_INT_EQ(c.hard_iron.saves, 0);
	/* what status says */
	{
		json_t *st = daemon_calibration_hard_iron_status(&c);

		CHECK(st != NULL);
		CHECK(!strcmp(json_string_value(json_object_get(st, "state")), "applied"));
		CHECK_NEAR(json_real_value(json_array_get(json_object_get(st, "offset_change_ut"), 0)), 0.3, 1e-12);
		CHECK(json_is_real(json_object_get(st, "coverage_deg")));
		CHECK(json_is_integer(json_object_get(st, "saves")));
		json_decref(st);
	}
	daemon_calibration_free(&c);
}

/* A save's note in method_reason ("; hard iron tracked while driving: offset changed by X, Y,
 * Z uT") when the reason is all but full of earlier saves' notes: the earlier notes give way
 * and the newest is there, with the numbers of the offset change the file itself shows (ground
 * truth: the saved offset minus the one before); the fit's own reason stays. */
static void test_note_when_reason_full(const char *dir)
{
	static char reason[CALIB_FIT_REASON_SIZE];
	struct heading_engine engine;
	struct daemon_calibration c;
	struct config_tracking tracking = { CONFIG_HARD_IRON_ON, 600.0 };
	struct calibration before, after;
	struct calib_file_meta meta;
	struct error_info err;
	char path[512], note[160];
	const char *fit = "planar: the fit's own reason";
	const char *old = "; hard iron tracked while driving: offset changed by 0.10, 0.10, 0.10 uT";
	size_t len;

	snprintf(path, sizeof(path), "%s/full_reason.json", dir);
	snprintf(reason, sizeof(reason), "%s", fit);
	while (strlen(reason) + strlen(old) + 10 < sizeof(reason))
		strcat(reason, old);
	write_calibration_reason(path, "planar", reason);
	CHECK_INT_EQ(calib_file_read_path(path, &before, &meta, &err), 0);
	heading_engine_init(&engine, NULL, NULL, NULL);
	CHECK_INT_EQ(daemon_calibration_init(&c, &engine, (struct daemon_note){ 0 }, &err), 0);
	daemon_calibration_set_tracking(&c, &tracking);
	daemon_calibration_load(&c, path);
	engine.hard_iron.applied_ut[0] = engine.hard_iron.target_ut[0] = 2.0;
	engine.hard_iron.applied_ut[1] = engine.hard_iron.target_ut[1] = -1.0;
	engine.hard_iron.state = HARD_IRON_APPLIED;
	daemon_calibration_hard_iron_tick(&c, path, 100.0);
	CHECK_INT_EQ(c.hard_iron.saves, 1);
	CHECK_INT_EQ(calib_file_read_path(path, &after, &meta, &err), 0);
	snprintf(note, sizeof(note), "; hard iron tracked while driving: offset changed by %.2f, %.2f, %.2f uT",
		 after.mag.offset[0] - before.mag.offset[0], after.mag.offset[1] - before.mag.offset[1],
		 after.mag.offset[2] - before.mag.offset[2]);
	len = strlen(meta.method_reason);
	CHECK(len >= strlen(note) && !strcmp(meta.method_reason + len - strlen(note), note));
	CHECK(!strncmp(meta.method_reason, fit, strlen(fit)));
	daemon_calibration_free(&c);
}

int main(void)
{
	char dir[] = "/tmp/test_daemon_hard_iron.XXXXXX";
	char cmd[600];

	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	test_save_and_rollback(dir);
	test_policy(dir);
	test_note_when_reason_full(dir);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
