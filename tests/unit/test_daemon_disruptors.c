/* test_daemon_disruptors: the learnt disruptor fields saved beside the calibration, loaded by
 * line name, reported and forgotten (daemon_disruptors.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_disruptors.h"

static const double d_ut[3] = { 3.0, -6.0, 2.0 };

/* A level robot turning once at 51 uT / 66 deg with the line active: a learnt model. */
static void learnt(struct disruptor_model *m)
{
	struct disruptor_model_config cfg;

	disruptor_model_config_defaults(&cfg);
	disruptor_model_reset(m);
	for (int k = 0; k < 1000; k++) {
		double h = k * 0.0063, hz = 51.0 * cos(66.0 * RAD_PER_DEG), vz = 51.0 * sin(66.0 * RAD_PER_DEG);
		struct disruptor_observation obs = {
			.t_s = k * 0.01,
			.mag_body_ut = { hz * cos(h) + d_ut[0] + 0.2 * sin(k * 1.7), hz * sin(h) + d_ut[1] + 0.2 * cos(k * 2.3),
					 -vz + d_ut[2] + 0.2 * sin(k * 0.9) },
			.up = { 0.0, 0.0, 1.0 },
			.field_ut = 51.0,
			.dip_deg = 66.0,
		};

		disruptor_model_learn(m, &cfg, &obs);
	}
}

static int notes;
static void on_note(void *user, const char *text)
{
	(void)user;
	(void)text;
	notes++;
}

static void config_with(struct headingd_config *cfg, const char *dir, const char *a, const char *b)
{
	config_defaults(cfg);
	snprintf(cfg->calibration.file, sizeof(cfg->calibration.file), "%s/calibration.json", dir);
	cfg->disruptor_count = 0;
	if (a)
		snprintf(cfg->disruptors[cfg->disruptor_count++].name, CONFIG_NAME_MAX, "%s", a);
	if (b)
		snprintf(cfg->disruptors[cfg->disruptor_count++].name, CONFIG_NAME_MAX, "%s", b);
}

int main(void)
{
	char dir[] = "/tmp/test_daemon_disruptors_XXXXXX", path[128], rm[200];
	struct daemon_note note = { on_note, NULL };
	static struct heading_engine engine, again;
	struct daemon_disruptors dd, dd2;
	struct headingd_config cfg, renamed;
	struct disruptor_model m;
	json_t *reply, *st;
	FILE *f;

	if (!mkdtemp(dir))
		return 1;
	snprintf(path, sizeof(path), "%s/" DAEMON_DISRUPTORS_FILE, dir);
	config_with(&cfg, dir, "left", "right");
	heading_engine_init(&engine, &cfg.engine, NULL, NULL);

	/* no file yet: nothing loaded, no error */
	daemon_disruptors_load(&dd, &cfg, &engine, note);
	CHECK_INT_EQ(notes, 0);
	CHECK(!strcmp(dd.path, path));
	CHECK(heading_engine_disruptor(&engine, 1)->state == DISRUPTOR_MODEL_LEARNING);

	/* a state change is saved at once; an unchanged state not again */
	learnt(&m);
	CHECK_INT_EQ(m.state, DISRUPTOR_MODEL_LEARNT);
	heading_engine_set_disruptor(&engine, 1, &m);
	daemon_disruptors_tick(&dd, &cfg, &engine, 10.0, false);
	CHECK(access(path, F_OK) == 0);
	CHECK(dd.saved_s == 10.0);
	daemon_disruptors_tick(&dd, &cfg, &engine, 11.0, false);
	CHECK(dd.saved_s == 10.0);

	/* loaded by name: reordered lines find their models, a new name starts learning */
	config_with(&renamed, dir, "right", "pump");
	heading_engine_init(&again, &renamed.engine, NULL, NULL);
	daemon_disruptors_load(&dd2, &renamed, &again, note);
	CHECK(heading_engine_disruptor(&again, 0)->state == DISRUPTOR_MODEL_LEARNT);
	for (int i = 0; i < 3; i++)
		CHECK_NEAR(heading_engine_disruptor(&again, 0)->field_ut[i], m.field_ut[i], 1e-9);
	CHECK_NEAR(heading_engine_disruptor(&again, 0)->field_ut[1], d_ut[1], 0.05);
	CHECK(heading_engine_disruptor(&again, 1)->state == DISRUPTOR_MODEL_LEARNING);

	/* status: the model, and "off" when learning is off */
	st = daemon_disruptors_status(&engine, &cfg, 1);
	CHECK(!strcmp(json_string_value(json_object_get(st, "state")), "learnt"));
	CHECK_NEAR(json_number_value(json_array_get(json_object_get(st, "field_ut"), 0)), m.field_ut[0], 1e-9);
	CHECK_INT_EQ(json_integer_value(json_object_get(st, "samples")), 1000);
	json_decref(st);
	cfg.engine.disruptors.learn = false;
	st = daemon_disruptors_status(&engine, &cfg, 1);
	CHECK(!strcmp(json_string_value(json_object_get(st, "state")), "off"));
	json_decref(st);
	cfg.engine.disruptors.learn = true;

	/* forget: the engine's model and the file's */
	json_t *args = json_pack("{s:s,s:s,s:s}", "cmd", "disruptor", "action", "forget", "name", "right");
	reply = daemon_disruptors_command(&dd, &cfg, &engine, args, 20.0);
	CHECK(!strcmp(json_string_value(json_object_get(reply, "class")), "DISRUPTOR"));
	CHECK(heading_engine_disruptor(&engine, 1)->state == DISRUPTOR_MODEL_LEARNING);
	json_decref(reply);
	json_decref(args);
	daemon_disruptors_load(&dd2, &cfg, &again, note);
	CHECK(heading_engine_disruptor(&again, 1)->state == DISRUPTOR_MODEL_LEARNING);
	CHECK_INT_EQ(heading_engine_disruptor(&again, 1)->samples, 0);
	args = json_pack("{s:s,s:s,s:s}", "cmd", "disruptor", "action", "forget", "name", "middle");
	reply = daemon_disruptors_command(&dd, &cfg, &engine, args, 21.0);
	CHECK(!strcmp(json_string_value(json_object_get(reply, "class")), "ERROR"));
	CHECK_MSG(strstr(json_string_value(json_object_get(reply, "message")), "[disruptors] has left, right") != NULL,
		  "%s", json_string_value(json_object_get(reply, "message")));
	json_decref(reply);
	json_decref(args);

	/* a damaged file: noted, nothing loaded */
	f = fopen(path, "w");
	if (f) {
		fputs("{\"version\": 1, \"lines\": {\"left\": {\"state\": \"learnt\", \"samples\": 5}}}", f);
		fclose(f);
	}
	heading_engine_set_disruptor(&again, 0, &m);
	daemon_disruptors_load(&dd2, &cfg, &again, note);
	CHECK(heading_engine_disruptor(&again, 0)->state == DISRUPTOR_MODEL_LEARNING);
	f = fopen(path, "w");
	if (f) {
		fputs("not json", f);
		fclose(f);
	}
	notes = 0;
	daemon_disruptors_load(&dd2, &cfg, &again, note);
	CHECK_INT_EQ(notes, 1);

	snprintf(rm, sizeof(rm), "rm -rf '%s'", dir);
	if (system(rm) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_exit();
}
