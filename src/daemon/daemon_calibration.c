/* daemon_calibration: stored calibration and live recalibration (see daemon_calibration.h).
 *
 * Recalibration protocol ({"cmd":"calibrate","action":...}, replies of class CALIBRATE):
 *   start    {"method":"auto|ellipsoid|minmax|planar|...","accel":bool,"timeout":s}
 *            -> {"state":"collecting"}; then progress objects pushed to that client every
 *            0.5 s: {"state":"collecting","coverage":0..1,"goal":..,"samples":n,"guidance":..}
 *            and {"state":"ready"} once the coverage goal is reached, {"state":"timeout"}.
 *   fit      -> at once {"action":"progress","state":"fitting"} (the fit runs on its own thread:
 *            sampling and every client go on; progress objects keep coming every 0.5 s with
 *            state "fitting"), then {"action":"fit","state":"fitted","report":{...}}
 *            (report.accepted says if it may be applied), or an ERROR for the fit
 *   apply    -> saves atomically (previous file kept as .bak) and applies at once:
 *            {"state":"applied","path":..}
 *   cancel   -> {"state":"cancelled"}: nothing changes (a fit running is dropped)
 *   rollback -> restores the .bak and applies it: {"state":"rolled-back"}
 *   progress -> the current progress object
 * Only authorised peers get here (socket_server checks peer_auth for calibrate). */
#include "headingd/daemon/daemon_calibration.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/atomic_file.h"
#include "headingd/calib/calib_file.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/base/log.h"
#include "headingd/base/vec3.h"

#define PROGRESS_INTERVAL_S 0.5

static void info_from_meta(struct daemon_calibration_info *info, const struct calibration *cal,
			   const struct calib_file_meta *meta, double inclination_deg)
{
	double cos_i = cos((isfinite(inclination_deg) ? inclination_deg : 60.0) * M_PI / 180.0);

	info->loaded = true;
	snprintf(info->method, sizeof(info->method), "%s", meta->method);
	snprintf(info->saved_at, sizeof(info->saved_at), "%s", meta->created);
	info->residual_pct = meta->has_quality ? meta->quality.residual_rms_pct : NAN;
	info->expected_error_deg = meta->has_quality
		? atan(meta->quality.residual_rms_pct / 100.0 / (cos_i < 0.1 ? 0.1 : cos_i)) * 180.0 / M_PI
		: NAN;
	info->has_accel = cal->has_accel;
	info->problem[0] = '\0';
}

static double site_inclination_deg(const struct heading_engine *engine)
{
	return engine->reference.has_location ? engine->reference.inclination_deg : NAN;
}

int daemon_calibration_init(struct daemon_calibration *c, struct heading_engine *engine, struct daemon_note note,
			    struct error_info *err)
{
	memset(c, 0, sizeof(*c));
	c->engine = engine;
	c->note = note;
	c->hard_iron.mode = CONFIG_HARD_IRON_AUTO;
	c->hard_iron.saved_s = NAN;
	return daemon_fit_worker_init(&c->worker, err);
}

int daemon_calibration_fd(const struct daemon_calibration *c)
{
	return daemon_fit_worker_fd(&c->worker);
}

/* Tracking on or off for the calibration just loaded (config_hard_iron_apply, which
 * `headingd replay` applies too): into the engine's config, and (hard_iron_policy) the
 * tracker's counters as logged start from the new tracker's. */
static void hard_iron_policy_apply(struct daemon_calibration *c)
{
	struct heading_engine_config cfg = c->engine->config;

	config_hard_iron_apply(c->hard_iron.mode, c->info.loaded ? c->info.method : NULL, &cfg);
	heading_engine_set_config(c->engine, &cfg);
}

static void hard_iron_policy(struct daemon_calibration *c)
{
	hard_iron_policy_apply(c);
	c->hard_iron.detections_seen = c->hard_iron.accepted_seen = c->hard_iron.dismissed_seen = 0;
	c->hard_iron.undecided_logged = false;
}

/* A damaged file (rc < 0, not -ENOENT): with a good calibration in force (a reload, an
 * apply or a rollback) that one stays, since a damaged file on disk says nothing against
 * it; with none (start-up) the daemon runs uncalibrated and every heading is flagged
 * "calibration" until a good one is applied. Either way the refusal is logged, noted and
 * counted for status. */
static void refuse_file(struct daemon_calibration *c, const struct error_info *err)
{
	struct calibration none;

	c->files_refused++;
	daemon_note_error(&c->note, err->text);
	if (c->info.loaded) {
		log_error("calibration refused: %s; keeping the calibration in force (%s, saved %s)", err->text,
			  c->info.method, c->info.saved_at[0] ? c->info.saved_at : "at an unknown time");
		return;
	}
	log_error("calibration refused: %s; running uncalibrated (headings flagged \"calibration\") until "
		  "`headingd calibrate` or `headingd calibrate --rollback`", err->text);
	snprintf(c->info.problem, sizeof(c->info.problem), "%s", err->text);
	calibration_identity(&none);
	heading_engine_set_calibration(c->engine, &none);
	heading_engine_set_calibration_refused(c->engine, true);
	hard_iron_policy(c);
}

static bool model_same(const struct calib_model *a, const struct calib_model *b)
{
	return memcmp(a->offset, b->offset, sizeof(a->offset)) == 0 && memcmp(a->matrix, b->matrix, sizeof(a->matrix)) == 0;
}

/* field by field: the struct's padding says nothing */
static bool calibration_same(const struct calibration *a, const struct calibration *b)
{
	return a->has_mag == b->has_mag && model_same(&a->mag, &b->mag) &&
	       memcmp(a->mag_alignment, b->mag_alignment, sizeof(a->mag_alignment)) == 0 &&
	       a->field_reference_ut == b->field_reference_ut && a->has_dip_reference == b->has_dip_reference &&
	       a->dip_reference_deg == b->dip_reference_deg && a->has_accel == b->has_accel &&
	       model_same(&a->accel, &b->accel);
}

void daemon_calibration_load(struct daemon_calibration *c, const char *path)
{
	struct calibration cal;
	struct calib_file_meta meta;
	struct error_info err;
	int rc;

	calibration_identity(&cal);
	rc = atomic_file_clean_stale(path);
	if (rc > 0)
		log_info("removed %d temporary file(s) a save interrupted by a crash left beside %s", rc, path);
	rc = calib_file_read_path(path, &cal, &meta, &err);
	if (rc < 0 && rc != -ENOENT) {
		refuse_file(c, &err);
		return;
	}
	if (rc == 0 && c->info.loaded && !c->engine->calibration_refused &&
	    calibration_same(&cal, &c->engine->calibration)) {
		/* the calibration in force (a reload of an unchanged file): what the engine learnt on
		 * it holds (a step hold's episode, the hard-iron tracker's unsaved change); started
		 * afresh, the one would publish a disturbed field's headings and the other forget */
		info_from_meta(&c->info, &cal, &meta, site_inclination_deg(c->engine));
		log_info("calibration %s: unchanged (%s, residual %.2f %%)", path, meta.method, c->info.residual_pct);
		hard_iron_policy_apply(c);
		/* [tracking] turned off restarts the tracker: its counters as logged restart too */
		if (c->engine->hard_iron.detections < c->hard_iron.detections_seen ||
		    c->engine->hard_iron.accepted < c->hard_iron.accepted_seen ||
		    c->engine->hard_iron.dismissed < c->hard_iron.dismissed_seen)
			c->hard_iron.detections_seen = c->hard_iron.accepted_seen = c->hard_iron.dismissed_seen = 0;
		return;
	}
	memset(&c->info, 0, sizeof(c->info));
	memset(c->hard_iron.saved_change_ut, 0, sizeof(c->hard_iron.saved_change_ut));
	if (rc == -ENOENT) {
		log_warning("no calibration at %s: headings are uncalibrated; run `headingd calibrate`", path);
		calibration_identity(&cal);
	} else {
		info_from_meta(&c->info, &cal, &meta, site_inclination_deg(c->engine));
		log_info("calibration %s: %s, residual %.2f %%", path, meta.method, c->info.residual_pct);
	}
	heading_engine_set_calibration(c->engine, &cal);
	heading_engine_set_calibration_refused(c->engine, false);
	hard_iron_policy(c);
}

/* --- recalibration --- */

/* Ends the session; a fit still running is dropped (its thread is joined when it ends). */
static void recal_reset(struct daemon_calibration *c)
{
	struct daemon_recalibration *r = &c->recal;

	if (r->fitting)
		daemon_fit_worker_cancel(&c->worker, r->fit_id);
	if (r->session.samples)
		calib_session_free(&r->session);
	free(r->candidate_json);
	memset(r, 0, sizeof(*r));
}

/* Every CALIBRATE object names the action it answers ("progress" for the pushed updates),
 * so a client can tell its reply from the progress stream. */
static json_t *progress_object(const struct daemon_recalibration *r, const char *action, const char *state,
			       double now_s)
{
	char guidance[384];

	calib_session_guidance(&r->session, guidance, sizeof(guidance));
	return json_pack("{s:s,s:s,s:s,s:f,s:f,s:I,s:I,s:s,s:f,s:f}", "class", "CALIBRATE", "action", action,
			 "state", state, "coverage",
			 calib_session_coverage(&r->session), "goal", r->session.config.coverage_goal, "samples",
			 (json_int_t)r->session.count, "offered", (json_int_t)r->session.seen, "guidance", guidance,
			 "elapsed", now_s - r->started_s, "timeout", r->timeout_s);
}

static json_t *reply(const char *action, const char *state, const char *key, json_t *value)
{
	json_t *o = json_pack("{s:s,s:s,s:s}", "class", "CALIBRATE", "action", action, "state", state);

	if (o && key)
		json_object_set_new(o, key, value);
	else
		json_decref(value);
	return o;
}

static const char *recal_state(const struct daemon_recalibration *r, double now_s)
{
	if (r->fitting)
		return "fitting";
	if (r->fitted)
		return "fitted";
	if (calib_session_goal_reached(&r->session))
		return "ready";
	if (r->timeout_s > 0.0 && now_s - r->started_s >= r->timeout_s)
		return "timeout";
	return "collecting";
}

void daemon_calibration_offer(struct daemon_calibration *c, const struct sample *s, struct socket_server *server,
			      double now_s)
{
	struct daemon_recalibration *r = &c->recal;
	const char *state;
	json_t *msg;

	if (!r->active || r->fitted)
		return;
	if (!r->fitting && strcmp(recal_state(r, now_s), "collecting") == 0)
		calib_session_offer(&r->session, s);
	if (now_s - r->last_progress_s < PROGRESS_INTERVAL_S)
		return;
	r->last_progress_s = now_s;
	calib_session_refresh(&r->session);
	state = recal_state(r, now_s);
	msg = progress_object(r, "progress", state, now_s);
	if (socket_server_send(server, r->client_id, msg) == -ENOENT) {
		log_info("calibration: the client went away; cancelled");
		recal_reset(c);
	}
	json_decref(msg);
}

static json_t *action_start(struct daemon_calibration *c, const struct socket_command *cmd,
			    const struct socket_peer *peer, double now_s)
{
	struct daemon_recalibration *r = &c->recal;
	struct calib_session_config cfg;
	const char *method = json_string_value(json_object_get(cmd->args, "method"));
	json_t *timeout = json_object_get(cmd->args, "timeout");
	enum calib_method parsed;

	if (!method || !strcmp(method, ""))
		method = "auto";
	if (calib_method_parse(method, &parsed) < 0)
		return socket_protocol_build_error("calibrate", "unknown method: use auto, ellipsoid, diagonal, "
							       "sphere, planar or minmax");
	if (r->active)
		log_info("calibration: restarted by client %llu", (unsigned long long)peer->client_id);
	recal_reset(c);
	calib_session_config_defaults(&cfg);
	cfg.planar = parsed == CALIB_METHOD_PLANAR;
	if (c->engine->reference.has_location)
		cfg.field_radius_ut = c->engine->reference.total_field_ut;
	if (calib_session_init(&r->session, &cfg) < 0)
		return socket_protocol_build_error("calibrate", "out of memory for the calibration samples");
	r->active = true;
	r->client_id = peer->client_id;
	r->accel = json_is_true(json_object_get(cmd->args, "accel"));
	snprintf(r->method, sizeof(r->method), "%s", method);
	r->started_s = now_s;
	r->timeout_s = json_is_number(timeout) ? json_number_value(timeout) : 0.0;
	log_info("calibration: started by uid %u (method %s%s)", (unsigned)peer->uid, method,
		 r->accel ? ", with accelerometer" : "");
	return progress_object(r, "start", "collecting", now_s);
}

/* Up to max raw magnetometer samples, evenly strided, for the client's SVG report. */
static json_t *samples_json(const struct calib_session *session, size_t max)
{
	json_t *arr = json_array();
	size_t step = session->count > max ? (session->count + max - 1) / max : 1;

	for (size_t i = 0; arr && i < session->count; i += step) {
		const double *m = session->samples[i].mag_ut;

		json_array_append_new(arr, json_pack("[f,f,f]", m[0], m[1], m[2]));
	}
	return arr;
}

/* The fit's reply from its outcome; an accepted fit becomes the candidate to apply. */
static json_t *fit_reply(struct daemon_calibration *c, const struct daemon_fit_outcome *done)
{
	struct daemon_recalibration *r = &c->recal;
	const struct calib_pipeline_result *res = done->res;
	struct error_info err;
	json_t *out;
	char *text = NULL;
	size_t len = 0;
	FILE *mem;

	if (done->rc < 0)
		return socket_protocol_build_error("calibrate", done->err.text);
	mem = open_memstream(&text, &len);
	if (!mem || calib_file_write(mem, &res->calibration, &res->meta, &err) < 0) {
		if (mem)
			fclose(mem);
		free(text);
		return socket_protocol_build_error("calibrate", "cannot serialise the calibration");
	}
	fclose(mem);
	out = reply("fit", "fitted", "report", calib_pipeline_report_json(res, NULL));
	/* As text, not as an object: the socket prints numbers with 12 digits, which would
	 * break the file's checksum. */
	json_object_set_new(out, "file", json_string(text));
	if (r->fit_samples)
		json_object_set_new(out, "samples", samples_json(&r->session, 500));
	free(r->candidate_json);
	r->candidate_json = NULL;
	r->fitted = false;
	if (res->quality.accepted) {
		r->candidate_json = text;
		r->candidate = res->calibration;
		r->fitted = true;
	} else {
		free(text);
	}
	log_info("calibration: %s fit on %zu samples in %.2f s: %s (%s)", calib_method_name(res->fit.method),
		 r->session.count, done->elapsed_s, res->quality.accepted ? "accepted" : "rejected",
		 res->quality.reasons);
	return out;
}

/* Starts the fit on the worker over a copy of the session's samples; the reply comes from
 * daemon_calibration_fit_finished. */
static json_t *action_fit(struct daemon_calibration *c, const struct config_calibration *cfg,
			  const char *sensor_part, const struct socket_command *cmd, double now_s)
{
	struct daemon_recalibration *r = &c->recal;
	struct calib_pipeline_options opt;
	struct error_info err;

	if (r->fitting)
		return socket_protocol_build_error("calibrate", "a fit is already running: wait for its reply, or "
							       "cancel");
	calib_pipeline_options_defaults(&opt);
	calib_method_parse(r->method, &opt.method);
	opt.accel = r->accel;
	opt.max_residual_pct = cfg->max_residual_pct;
	opt.sensor_part = sensor_part;
	if (c->engine->reference.has_location) {
		opt.expected_field_ut = c->engine->reference.total_field_ut;
		opt.inclination_deg = c->engine->reference.inclination_deg;
	}
	if (daemon_fit_worker_start(&c->worker, r->session.samples, r->session.count, &opt, &r->fit_id, &err) < 0)
		return socket_protocol_build_error("calibrate", err.text);
	r->fitting = true;
	r->fitted = false;
	r->fit_samples = json_is_true(json_object_get(cmd->args, "samples"));
	return progress_object(r, "progress", "fitting", now_s);
}

void daemon_calibration_fit_finished(struct daemon_calibration *c, struct socket_server *server)
{
	struct daemon_recalibration *r = &c->recal;
	struct daemon_fit_outcome done;
	json_t *msg;

	while (daemon_fit_worker_collect(&c->worker, &done) == 1) {
		/* not cancelled, so it is the session's fit: only one runs per session */
		if (!r->active || !r->fitting || done.id != r->fit_id) {
			free(done.res);
			continue;
		}
		r->fitting = false;
		msg = fit_reply(c, &done);
		free(done.res);
		if (socket_server_send(server, r->client_id, msg) == -ENOENT) {
			log_info("calibration: the client went away; cancelled");
			recal_reset(c);
		}
		json_decref(msg);
	}
}

static json_t *action_apply(struct daemon_calibration *c, const char *path)
{
	struct daemon_recalibration *r = &c->recal;
	struct error_info err;

	if (r->fitting)
		return socket_protocol_build_error("calibrate", "the fit is still running: apply after its reply");
	if (!r->fitted || !r->candidate_json)
		return socket_protocol_build_error("calibrate", "nothing to apply: run the fit first, and only an "
							       "accepted fit can be applied");
	if (atomic_file_replace(path, r->candidate_json, strlen(r->candidate_json), 0644, true, &err) < 0)
		return socket_protocol_build_error("calibrate", err.text);
	log_info("calibration: saved to %s (previous kept as %s.bak) and applied", path, path);
	recal_reset(c);
	daemon_calibration_load(c, path);
	return reply("apply", "applied", "path", json_string(path));
}

/* The backup must be a calibration this daemon would load, before it is swapped in. */
static int backup_validate(const char *data, size_t len, const char *name, void *user, struct error_info *err)
{
	struct calibration cal;

	(void)user;
	return calib_file_parse(data, len, name, &cal, NULL, err);
}

static json_t *action_rollback(struct daemon_calibration *c, const char *path)
{
	struct error_info err;

	if (atomic_file_restore_backup(path, backup_validate, NULL, &err) < 0) {
		log_warning("calibration: rollback refused: %s", err.text);
		return socket_protocol_build_error("calibrate", err.text);
	}
	log_info("calibration: rolled back to the previous file");
	daemon_calibration_load(c, path);
	if (!c->info.loaded)
		return socket_protocol_build_error("calibrate", c->info.problem[0]
									? c->info.problem
									: "the restored calibration could not be loaded");
	return reply("rollback", "rolled-back", "path", json_string(path));
}

/* --- hard-iron tracking --- */

void daemon_calibration_set_tracking(struct daemon_calibration *c, const struct config_tracking *cfg)
{
	c->hard_iron.mode = cfg->hard_iron;
	c->hard_iron.save_interval_s = cfg->hard_iron_save_interval_s;
}

/* How a save says itself in the file's method_reason, after the fit's own reason. */
#define HARD_IRON_NOTE "; hard iron tracked while driving"

/* The file at path with the tracker's correction folded into its offset: the engine takes
 * body = M * A * W * (raw - b) - delta (M the mount's rotation), which is
 * M * A * W * (raw - b') with b' = b + (A W)^-1 M^T delta. */
static int hard_iron_save(struct daemon_calibration *c, const char *path, double now_s)
{
	const struct hard_iron_tracker *t = &c->engine->hard_iron;
	struct calibration cal;
	struct calib_file_meta meta;
	struct error_info err;
	double mount[3][3], aw[3][3], aw_inv[3][3], sensor_ut[3], raw_ut[3], saved_ut[3];
	char *text = NULL, *older, reason[160];
	size_t len = 0;
	FILE *out;
	int rc;

	if (calib_file_read_path(path, &cal, &meta, &err) < 0) {
		log_warning("hard iron: the correction was not saved: %s", err.text);
		return -1;
	}
	if (memcmp(&cal.mag, &c->engine->calibration.mag, sizeof(cal.mag)) != 0) {
		log_warning("hard iron: the correction was not saved: %s is not the calibration in force (changed "
			    "on disk?); reload the daemon or recalibrate", path);
		return -1;
	}
	for (int j = 0; j < 3; j++) {
		double e[3] = { j == 0, j == 1, j == 2 }, col[3];

		mount_apply(&c->engine->config.mount, e, col);
		for (int i = 0; i < 3; i++)
			mount[i][j] = col[i];
	}
	mat3_mul_vec_transposed(mount, t->applied_ut, sensor_ut);
	mat3_mul(cal.mag_alignment, cal.mag.matrix, aw);
	if (mat3_invert(aw, aw_inv) != 0) {
		log_warning("hard iron: the correction was not saved: the calibration's matrix is singular");
		return -1;
	}
	mat3_mul_vec(aw_inv, sensor_ut, raw_ut);
	vec3_add(cal.mag.offset, raw_ut, cal.mag.offset);
	snprintf(reason, sizeof(reason), HARD_IRON_NOTE ": offset changed by %.2f, %.2f, %.2f uT",
		 raw_ut[0], raw_ut[1], raw_ut[2]);
	/* Full of earlier saves' notes: they give way to this one, the newest change (the offset
	 * itself holds all of theirs), rather than it being left out unsaid. */
	if (strlen(meta.method_reason) + strlen(reason) >= sizeof(meta.method_reason) &&
	    (older = strstr(meta.method_reason, HARD_IRON_NOTE)) != NULL)
		*older = '\0';
	if (strlen(meta.method_reason) + strlen(reason) < sizeof(meta.method_reason))
		strcat(meta.method_reason, reason);
	meta.created[0] = '\0';
	out = open_memstream(&text, &len);
	if (!out) {
		log_warning("hard iron: the correction was not saved: out of memory");
		return -1;
	}
	rc = calib_file_write(out, &cal, &meta, &err);
	if (fclose(out) != 0 && rc == 0) {
		rc = -1;
		snprintf(err.text, sizeof(err.text), "out of memory");
	}
	if (rc == 0)
		rc = atomic_file_replace(path, text, len, 0644, true, &err);
	free(text);
	if (rc < 0) {
		log_warning("hard iron: the correction was not saved: %s", err.text);
		return -1;
	}
	c->hard_iron.saved_s = now_s;
	c->hard_iron.saves++;
	log_info("hard iron: saved the offset change (%.2f, %.2f, %.2f uT in the sensor frame) to %s as a new "
		 "calibration (previous kept as %s.bak: `headingd calibrate --rollback` undoes it)",
		 raw_ut[0], raw_ut[1], raw_ut[2], path, path);
	/* the load starts the tracker afresh from the new generation: what it held goes to the
	 * changes saved since the fit */
	vec3_add(c->hard_iron.saved_change_ut, t->applied_ut, saved_ut);
	daemon_calibration_load(c, path);
	if (t->accepted == 0 && vec3_norm(t->applied_ut) == 0.0)   /* loaded, not refused */
		memcpy(c->hard_iron.saved_change_ut, saved_ut, sizeof(saved_ut));
	return 0;
}

void daemon_calibration_hard_iron_tick(struct daemon_calibration *c, const char *path, double now_s)
{
	const struct hard_iron_tracker *t = &c->engine->hard_iron;
	struct daemon_hard_iron *h = &c->hard_iron;
	double lag[3];

	if (t->state == HARD_IRON_OFF)
		return;
	if (t->detections != h->detections_seen) {
		h->detections_seen = t->detections;
		h->undecided_logged = false;
		log_warning("hard iron: the field stopped fitting the calibration (the offset moved?): headings held "
			    "until %.0f deg of headings decide it, at most %.0f s",
			    t->config.min_coverage_deg, t->config.hold_max_s);
	}
	if (t->dismissed != h->dismissed_seen) {
		h->dismissed_seen = t->dismissed;
		log_info("hard iron: the shift was not confirmed (%.0f deg of headings): the calibration stands",
			 t->coverage_deg);
	}
	if (t->accepted != h->accepted_seen) {
		h->accepted_seen = t->accepted;
		log_info("hard iron: applying an offset change of %.2f, %.2f, %.2f uT (+- %.2f, %.2f, %.2f; %.0f deg "
			 "of headings), gradually",
			 t->target_ut[0], t->target_ut[1], t->target_ut[2], t->sigma_ut[0], t->sigma_ut[1],
			 t->sigma_ut[2], t->coverage_deg);
	}
	if (t->state == HARD_IRON_SUSPECT && !h->undecided_logged && !hard_iron_tracker_holding(t, t->last_t_s)) {
		h->undecided_logged = true;
		log_warning("hard iron: cannot decide (%.0f deg of headings seen): headings published again, status "
			    "says \"suspect\"; drive a turn, or recalibrate", t->coverage_deg);
	}
	vec3_sub(t->target_ut, t->applied_ut, lag);
	if (t->state != HARD_IRON_APPLIED || t->fast_slew || vec3_norm(lag) > 1e-3 || c->recal.active ||
	    !c->info.loaded || !(h->save_interval_s > 0.0) || vec3_norm(t->applied_ut) < 2.0 * t->config.min_change_ut)
		return;
	if (isfinite(h->saved_s) && now_s - h->saved_s < h->save_interval_s)
		return;
	if (hard_iron_save(c, path, now_s) < 0)
		h->saved_s = now_s;   /* try again an interval later, not at every sample */
}

json_t *daemon_calibration_hard_iron_status(const struct daemon_calibration *c)
{
	const struct hard_iron_tracker *t = &c->engine->hard_iron;
	double since_fit_ut[3];

	vec3_add(c->hard_iron.saved_change_ut, t->applied_ut, since_fit_ut);
	return json_pack("{s:s,s:[f,f,f],s:[f,f,f],s:[f,f,f],s:f,s:I,s:I,s:I,s:I}", "state",
			 hard_iron_state_name(t->state), "offset_change_ut", since_fit_ut[0], since_fit_ut[1],
			 since_fit_ut[2], "unsaved_change_ut", t->applied_ut[0], t->applied_ut[1], t->applied_ut[2],
			 "sigma_ut",
			 t->has_estimate ? t->sigma_ut[0] : 0.0, t->has_estimate ? t->sigma_ut[1] : 0.0,
			 t->has_estimate ? t->sigma_ut[2] : 0.0, "coverage_deg", t->coverage_deg, "detections",
			 (json_int_t)t->detections, "accepted", (json_int_t)t->accepted, "dismissed",
			 (json_int_t)t->dismissed, "saves", (json_int_t)c->hard_iron.saves);
}

json_t *daemon_calibration_command(struct daemon_calibration *c, const struct config_calibration *cfg,
				   const char *sensor_part, const struct socket_command *cmd,
				   const struct socket_peer *peer, double now_s)
{
	const char *action = cmd->action ? cmd->action : "";
	struct daemon_recalibration *r = &c->recal;

	if (!strcmp(action, "start"))
		return action_start(c, cmd, peer, now_s);
	if (!strcmp(action, "rollback")) {
		recal_reset(c);
		return action_rollback(c, cfg->file);
	}
	if (!r->active)
		return socket_protocol_build_error("calibrate", "no calibration in progress: start one first");
	if (r->client_id != peer->client_id)
		return socket_protocol_build_error("calibrate", "another client is calibrating");
	if (!strcmp(action, "progress")) {
		calib_session_refresh(&r->session);
		return progress_object(r, "progress", recal_state(r, now_s), now_s);
	}
	if (!strcmp(action, "cancel")) {
		recal_reset(c);
		log_info("calibration: cancelled; the previous calibration stays in force");
		return reply("cancel", "cancelled", NULL, NULL);
	}
	if (!strcmp(action, "fit"))
		return action_fit(c, cfg, sensor_part, cmd, now_s);
	if (!strcmp(action, "apply"))
		return action_apply(c, cfg->file);
	return socket_protocol_build_error("calibrate", "unknown action: start, progress, fit, apply, cancel, rollback");
}

void daemon_calibration_client_gone(struct daemon_calibration *c, uint64_t client_id)
{
	if (c->recal.active && c->recal.client_id == client_id) {
		log_info("calibration: the client went away; cancelled");
		recal_reset(c);
	}
}

void daemon_calibration_free(struct daemon_calibration *c)
{
	recal_reset(c);
	daemon_fit_worker_close(&c->worker);
}
