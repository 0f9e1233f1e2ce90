/* daemon_disruptors: learnt disruptor fields saved, loaded, reported, forgotten
 * (daemon_disruptors.h).
 *
 * File: {"version": 1, "lines": {NAME: {"state": "learnt", "samples": N, "active_s": S,
 * "drops": N, "ata": [16 numbers], "atb": [4], "btb": X}}}; reals at 17 digits, so that a
 * load refits exactly what was saved. */
#include "headingd/daemon/daemon_disruptors.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/atomic_file.h"
#include "headingd/base/log.h"
#include "headingd/publish/socket/socket_protocol.h"

#define FILE_VERSION 1

static void path_from_calibration(char *out, size_t len, const char *calibration_file)
{
	const char *slash = strrchr(calibration_file, '/');

	if (slash)
		snprintf(out, len, "%.*s/%s", (int)(slash - calibration_file), calibration_file, DAEMON_DISRUPTORS_FILE);
	else
		snprintf(out, len, "%s", DAEMON_DISRUPTORS_FILE);
}

static json_t *reals(const double *v, size_t n)
{
	json_t *a = json_array();

	for (size_t i = 0; i < n; i++)
		json_array_append_new(a, json_real(v[i]));
	return a;
}

static int reals_read(json_t *a, double *v, size_t n)
{
	if (!json_is_array(a) || json_array_size(a) != n)
		return -1;
	for (size_t i = 0; i < n; i++) {
		json_t *x = json_array_get(a, i);

		if (!json_is_number(x) || !isfinite(json_number_value(x)))
			return -1;
		v[i] = json_number_value(x);
	}
	return 0;
}

static json_t *model_to_json(const struct disruptor_model *m)
{
	return json_pack("{s:s,s:I,s:f,s:I,s:o,s:o,s:f}", "state", disruptor_model_state_name(m->state), "samples",
			 (json_int_t)m->samples, "active_s", m->active_s, "drops", (json_int_t)m->drops, "ata",
			 reals(&m->ata[0][0], 16), "atb", reals(m->atb, 4), "btb", m->btb);
}

static int model_from_json(json_t *o, struct disruptor_model *m)
{
	const char *state = json_string_value(json_object_get(o, "state"));
	json_t *samples = json_object_get(o, "samples"), *drops = json_object_get(o, "drops");
	json_t *active = json_object_get(o, "active_s"), *btb = json_object_get(o, "btb");

	disruptor_model_reset(m);
	if (!state || !json_is_integer(samples) || json_integer_value(samples) < 0 || !json_is_number(active) ||
	    !json_is_number(btb) || reals_read(json_object_get(o, "ata"), &m->ata[0][0], 16) < 0 ||
	    reals_read(json_object_get(o, "atb"), m->atb, 4) < 0)
		goto bad;
	if (!strcmp(state, "learnt"))
		m->state = DISRUPTOR_MODEL_LEARNT;
	else if (!strcmp(state, "dropped"))
		m->state = DISRUPTOR_MODEL_DROPPED;
	else if (strcmp(state, "learning") != 0)
		goto bad;
	m->samples = (long)json_integer_value(samples);
	m->active_s = json_number_value(active);
	m->btb = json_number_value(btb);
	m->drops = json_is_integer(drops) ? (unsigned long)json_integer_value(drops) : 0;
	/* nothing learnt yet is nothing to refit */
	if (m->samples == 0)
		return 0;
	if (disruptor_model_refit(m) < 0)
		goto bad;
	return 0;
bad:
	disruptor_model_reset(m);
	return -1;
}

static void remember_saved(struct daemon_disruptors *dd, const struct headingd_config *cfg,
			   const struct heading_engine *engine, double now_s)
{
	for (size_t i = 0; i < cfg->disruptor_count && i < CONFIG_DISRUPTORS_MAX; i++) {
		const struct disruptor_model *m = heading_engine_disruptor(engine, (unsigned)i);

		dd->saved_state[i] = m ? m->state : DISRUPTOR_MODEL_LEARNING;
		dd->saved_samples[i] = m ? m->samples : 0;
	}
	dd->have_saved = true;
	dd->saved_s = now_s;
}

void daemon_disruptors_load(struct daemon_disruptors *dd, const struct headingd_config *cfg,
			    struct heading_engine *engine, struct daemon_note note)
{
	struct error_info err;
	json_error_t jerr;
	json_t *root, *lines;
	char *text = NULL;
	size_t len = 0;
	int rc;

	memset(dd, 0, sizeof(*dd));
	dd->note = note;
	path_from_calibration(dd->path, sizeof(dd->path), cfg->calibration.file);
	for (size_t i = 0; i < DISRUPTOR_MODEL_LINES_MAX; i++)
		heading_engine_set_disruptor(engine, (unsigned)i, NULL);
	rc = atomic_file_read(dd->path, ATOMIC_FILE_STATE_MAX_BYTES, &text, &len, &err);
	if (rc == -ENOENT || cfg->disruptor_count == 0) {
		free(text);
		remember_saved(dd, cfg, engine, -INFINITY);
		return;
	}
	if (rc < 0) {
		log_warning("disruptor models: %s; the lines learn afresh", err.text);
		daemon_note_error(&dd->note, err.text);
		remember_saved(dd, cfg, engine, -INFINITY);
		return;
	}
	root = json_loadb(text, len, 0, &jerr);
	free(text);
	lines = json_object_get(root, "lines");
	if (!json_is_object(root) || json_integer_value(json_object_get(root, "version")) != FILE_VERSION ||
	    !json_is_object(lines)) {
		error_info_set(&err, -EINVAL, "%s is not a disruptor model file of version %d (%s); the lines learn "
			       "afresh (it is replaced at the next save)", dd->path, FILE_VERSION,
			       root ? "wrong layout" : jerr.text);
		log_warning("disruptor models: %s", err.text);
		daemon_note_error(&dd->note, err.text);
		json_decref(root);
		remember_saved(dd, cfg, engine, -INFINITY);
		return;
	}
	for (size_t i = 0; i < cfg->disruptor_count && i < DISRUPTOR_MODEL_LINES_MAX; i++) {
		json_t *o = json_object_get(lines, cfg->disruptors[i].name);
		struct disruptor_model m;

		if (!o)
			continue;
		if (json_integer_value(json_object_get(o, "samples")) == 0)
			continue;   /* nothing learnt: as good as absent */
		if (model_from_json(o, &m) < 0) {
			log_warning("disruptor %s: its saved model in %s is damaged; it learns afresh",
				    cfg->disruptors[i].name, dd->path);
			continue;
		}
		heading_engine_set_disruptor(engine, (unsigned)i, &m);
		log_info("disruptor %s: model loaded (%s, %ld samples)", cfg->disruptors[i].name,
			 disruptor_model_state_name(m.state), m.samples);
	}
	json_decref(root);
	remember_saved(dd, cfg, engine, -INFINITY);
}

static int save(struct daemon_disruptors *dd, const struct headingd_config *cfg, const struct heading_engine *engine,
		struct error_info *err)
{
	json_t *lines = json_object(), *root;
	char *text;
	int rc;

	for (size_t i = 0; i < cfg->disruptor_count && i < DISRUPTOR_MODEL_LINES_MAX; i++)
		json_object_set_new(lines, cfg->disruptors[i].name,
				    model_to_json(heading_engine_disruptor(engine, (unsigned)i)));
	root = json_pack("{s:i,s:o}", "version", FILE_VERSION, "lines", lines);
	text = root ? json_dumps(root, JSON_INDENT(1) | JSON_REAL_PRECISION(17)) : NULL;
	json_decref(root);
	if (!text)
		return error_info_set(err, -ENOMEM, "out of memory formatting %s", dd->path);
	rc = atomic_file_replace(dd->path, text, strlen(text), 0644, false, err);
	free(text);
	return rc;
}

void daemon_disruptors_tick(struct daemon_disruptors *dd, const struct headingd_config *cfg,
			    const struct heading_engine *engine, double now_s, bool force)
{
	struct error_info err;
	bool changed = false, grew = false;

	if (cfg->disruptor_count == 0 || !dd->path[0])
		return;
	for (size_t i = 0; i < cfg->disruptor_count && i < CONFIG_DISRUPTORS_MAX; i++) {
		const struct disruptor_model *m = heading_engine_disruptor(engine, (unsigned)i);

		changed |= !dd->have_saved || m->state != dd->saved_state[i];
		grew |= m->samples != dd->saved_samples[i];
	}
	if (!force && !changed && !(grew && now_s - dd->saved_s >= DAEMON_DISRUPTORS_SAVE_S))
		return;
	if (save(dd, cfg, engine, &err) < 0) {
		log_warning("disruptor models: %s; the models stay in memory", err.text);
		daemon_note_error(&dd->note, err.text);
		/* not again at every sample: after the next interval */
		remember_saved(dd, cfg, engine, now_s);
		return;
	}
	for (size_t i = 0; i < cfg->disruptor_count && i < CONFIG_DISRUPTORS_MAX; i++) {
		const struct disruptor_model *m = heading_engine_disruptor(engine, (unsigned)i);

		if (dd->have_saved && m->state != dd->saved_state[i])
			log_info("disruptor %s: %s (%ld samples%s)", cfg->disruptors[i].name,
				 disruptor_model_state_name(m->state), m->samples,
				 m->state == DISRUPTOR_MODEL_DROPPED ? ": it stopped fitting; the line holds while it "
								       "learns afresh" : "");
	}
	remember_saved(dd, cfg, engine, now_s);
}

json_t *daemon_disruptors_command(struct daemon_disruptors *dd, const struct headingd_config *cfg,
				  struct heading_engine *engine, json_t *args, double now_s)
{
	const char *name = json_string_value(json_object_get(args, "name"));
	char names[CONFIG_DISRUPTORS_MAX * CONFIG_NAME_MAX + 16];
	size_t used = 0;

	for (size_t i = 0; name && i < cfg->disruptor_count && i < DISRUPTOR_MODEL_LINES_MAX; i++) {
		if (strcmp(cfg->disruptors[i].name, name) != 0)
			continue;
		heading_engine_set_disruptor(engine, (unsigned)i, NULL);
		log_info("disruptor %s: model forgotten; the line holds until it is learnt afresh", name);
		daemon_disruptors_tick(dd, cfg, engine, now_s, true);
		return json_pack("{s:s,s:s,s:s,s:s}", "class", "DISRUPTOR", "action", "forget", "name", name, "state",
				 disruptor_model_state_name(DISRUPTOR_MODEL_LEARNING));
	}
	names[0] = '\0';
	for (size_t i = 0; i < cfg->disruptor_count; i++)
		used += (size_t)snprintf(names + used, sizeof(names) - used, "%s%s", i ? ", " : "",
					 cfg->disruptors[i].name);
	char message[sizeof(names) + 96];

	snprintf(message, sizeof(message), "no disruptor line of that name; [disruptors] has %s",
		 cfg->disruptor_count ? names : "none");
	return socket_protocol_build_error("disruptor", message);
}

json_t *daemon_disruptors_status(const struct heading_engine *engine, const struct headingd_config *cfg, size_t i)
{
	const struct disruptor_model *m = heading_engine_disruptor(engine, (unsigned)i);

	if (!m)
		return json_null();
	return json_pack("{s:s,s:o,s:o,s:I,s:f,s:I}", "state",
			 cfg->engine.disruptors.learn ? disruptor_model_state_name(m->state) : "off", "field_ut",
			 m->have_fit ? reals(m->field_ut, 3) : json_null(), "sigma_ut",
			 m->have_fit ? json_real(m->worst_sigma_ut) : json_null(), "samples", (json_int_t)m->samples,
			 "active_s", m->active_s, "drops", (json_int_t)m->drops);
}
