/* daemon_disruptors: the learnt disruptor fields (engine/disruptor_model.h) kept across
 * restarts, reported in status, and forgotten on request.
 *
 * They are saved in disruptors.json beside the calibration file (the state directory), by
 * line name, as each model's normal equations (its whole memory of the data, so that a
 * restart carries on refining where it stopped): atomically, as the calibration is, when a
 * line's state changed (learnt, dropped, forgotten) and otherwise at most every
 * DAEMON_DISRUPTORS_SAVE_S while a model keeps learning. At start and after a reload they are
 * loaded for the lines configured under the same names; an entry for a line no longer
 * configured is left out of the next save. */
#ifndef HEADINGD_DAEMON_DISRUPTORS_H
#define HEADINGD_DAEMON_DISRUPTORS_H

#include <jansson.h>

#include "headingd/config/config_settings.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/engine/heading_engine.h"

#define DAEMON_DISRUPTORS_FILE "disruptors.json"
#define DAEMON_DISRUPTORS_SAVE_S 300.0

struct daemon_disruptors {
	char path[CONFIG_PATH_MAX + 32];
	struct daemon_note note;
	bool have_saved;
	double saved_s;
	enum disruptor_model_state saved_state[CONFIG_DISRUPTORS_MAX];
	long saved_samples[CONFIG_DISRUPTORS_MAX];
};

/* The file's path from cfg's calibration file; the models of cfg's lines loaded into engine
 * from it (a missing file is no error; a damaged one is logged, noted and not used). */
void daemon_disruptors_load(struct daemon_disruptors *dd, const struct headingd_config *cfg,
			    struct heading_engine *engine, struct daemon_note note);

/* Save when a state changed since the last save, or (force) now. */
void daemon_disruptors_tick(struct daemon_disruptors *dd, const struct headingd_config *cfg,
			    const struct heading_engine *engine, double now_s, bool force);

/* {"cmd":"disruptor","action":"forget","name":NAME}: the reply (DISRUPTOR, or ERROR naming
 * the configured lines). */
json_t *daemon_disruptors_command(struct daemon_disruptors *dd, const struct headingd_config *cfg,
				  struct heading_engine *engine, json_t *args, double now_s);

/* Line i's model for status: {"state", "field_ut": [x, y, z] or null, "sigma_ut", "samples",
 * "active_s", "drops"}. */
json_t *daemon_disruptors_status(const struct heading_engine *engine, const struct headingd_config *cfg, size_t i);

#endif
