/* test_daemon_status_step: `headingd status` says when the step hold (gate_step.h) holds the
 * heading. Its reject bit is field or dip, while |m| and the dip may look right to a user: the
 * status names the episode, how long it has held and the step's size.
 *
 * Ground truth: the engine on a level turn at 30 deg/s at 51 uT / 66 deg (0.3 uT of noise,
 * 100 Hz) with a 5 uT step along body y from t = 5 s that stays; the test knows when it came.
 * Checked at 6 s: holding, for 1 s (within two readings), a step of 5 uT (within 1 uT:
 * 0.3 uT per axis over its 4 confirming readings); at 10 s, past step_hold_s (4 s): not holding,
 * for_s and step_ut null; and on a clean turn: never holding. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/base/vec3.h"
#include "headingd/daemon/daemon_status.h"
#include "headingd/engine/heading_engine.h"
#include "level_turn_sample.h"

#define RATE_HZ 100.0
#define STEP_AT_S 5.0

/* the engine stepped on the turn (sensor frame = body frame: identity mount) up to t_end_s */
static void drive(struct heading_engine *e, bool step, double t_from_s, double t_end_s)
{
	for (long i = lround(t_from_s * RATE_HZ); i <= lround(t_end_s * RATE_HZ); i++) {
		double t = (double)i / RATE_HZ;
		struct heading_output out;
		struct sample s;

		level_turn_sample(t, 51.0, 66.0, step && t >= STEP_AT_S ? 5.0 : 0.0, 47, i, &s);
		heading_engine_step(e, &s, false, &out);
	}
}

static void engine_start(struct heading_engine *e)
{
	struct heading_reference ref;
	struct heading_engine_config cfg;

	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = 51.0;
	ref.inclination_deg = 66.0;
	heading_engine_config_defaults(&cfg);
	heading_engine_init(e, &cfg, NULL, &ref);
}

static void check_status(const struct heading_engine *e, bool holding, double for_s, double step_ut)
{
	json_t *st = daemon_status_step_hold(e);
	json_t *h = json_object_get(st, "holding"), *f = json_object_get(st, "for_s"), *d = json_object_get(st, "step_ut");
	char *text = json_dumps(st, JSON_COMPACT);

	printf("step_hold %s\n", text);
	free(text);
	CHECK(json_is_boolean(h) && json_is_true(h) == holding);
	if (holding) {
		CHECK(json_is_real(f) && fabs(json_real_value(f) - for_s) <= 2.0 / RATE_HZ);
		CHECK(json_is_real(d) && fabs(json_real_value(d) - step_ut) <= 1.0);
	} else {
		CHECK(json_is_null(f) && json_is_null(d));
	}
	json_decref(st);
}

int main(void)
{
	static struct heading_engine e;

	engine_start(&e);
	drive(&e, true, 0.0, 6.0);
	check_status(&e, true, 6.0 - STEP_AT_S, 5.0);
	drive(&e, true, 6.0 + 1.0 / RATE_HZ, 10.0);
	check_status(&e, false, 0.0, 0.0);

	engine_start(&e);
	drive(&e, false, 0.0, 10.0);
	check_status(&e, false, 0.0, 0.0);
	return check_exit();
}
