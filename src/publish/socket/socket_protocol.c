/* socket_protocol: command parsing and message building (see include/headingd/publish/socket/socket_protocol.h).
 * Pure: jansson objects in and out, no I/O. */
#include "headingd/publish/socket/socket_protocol.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#ifndef HEADINGD_VERSION
#define HEADINGD_VERSION "unknown"
#endif

/* Significant digits for the reals of the jansson-built messages (STATUS, RAW, replies):
 * 1e-6 deg resolution on headings and 10 us on a day-long monotonic time, without the
 * 17-digit noise of a full round trip. */
#define SOCKET_REAL_DIGITS 12

static const char *const calibrate_actions[] = {
	"start", "progress", "cancel", "fit", "apply", "rollback",
};

bool socket_protocol_calibrate_action_known(const char *action)
{
	size_t i;

	if (!action)
		return false;
	for (i = 0; i < sizeof(calibrate_actions) / sizeof(calibrate_actions[0]); i++)
		if (strcmp(action, calibrate_actions[i]) == 0)
			return true;
	return false;
}

struct command_spec {
	const char *name;
	enum socket_command_kind kind;
	bool requires_auth;
	const char *const *fields;  /* allowed keys besides "cmd"; NULL = any (daemon validates) */
};

static const char *const watch_fields[] = { "enable", "raw", NULL };
static const char *const no_fields[] = { NULL };
static const char *const disruptor_fields[] = { "action", "name", NULL };

static const struct command_spec command_specs[] = {
	{ "watch", SOCKET_CMD_WATCH, false, watch_fields },
	{ "poll", SOCKET_CMD_POLL, false, no_fields },
	{ "status", SOCKET_CMD_STATUS, false, no_fields },
	{ "version", SOCKET_CMD_VERSION, false, no_fields },
	{ "reload", SOCKET_CMD_RELOAD, true, no_fields },
	{ "calibrate", SOCKET_CMD_CALIBRATE, true, NULL },
	{ "disruptor", SOCKET_CMD_DISRUPTOR, true, disruptor_fields },
};

static bool field_allowed(const char *const *fields, const char *key)
{
	size_t i;

	if (strcmp(key, "cmd") == 0)
		return true;
	for (i = 0; fields[i]; i++)
		if (strcmp(fields[i], key) == 0)
			return true;
	return false;
}

static bool is_blank(char c)
{
	return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

static int optional_bool(json_t *obj, const char *key, bool default_value, bool *out,
			 struct error_info *err)
{
	json_t *v = json_object_get(obj, key);

	if (!v) {
		*out = default_value;
		return 0;
	}
	if (!json_is_boolean(v))
		return error_info_set(err, -EINVAL, "\"%s\" must be true or false", key);
	*out = json_is_true(v);
	return 0;
}

/* The calibrate fields the daemon reads, of the wrong type, would otherwise be taken for
 * their defaults (method 7 for auto, timeout "x" for never, accel "yes" for false): refuse
 * them, naming the field. Other fields are the daemon's to ignore. */
static int check_calibrate_fields(json_t *root, struct error_info *err)
{
	static const char *const bool_fields[] = { "accel", "samples" };
	json_t *method = json_object_get(root, "method");
	json_t *timeout = json_object_get(root, "timeout");
	size_t i;

	if (method && !json_is_string(method))
		return error_info_set(err, -EINVAL, "calibrate: \"method\" must be a string: auto, ellipsoid, "
				      "diagonal, sphere, planar or minmax");
	if (timeout && (!json_is_number(timeout) || !(json_number_value(timeout) >= 0.0)))
		return error_info_set(err, -EINVAL, "calibrate: \"timeout\" must be a number of seconds >= 0 "
				      "(0 = none)");
	for (i = 0; i < sizeof(bool_fields) / sizeof(bool_fields[0]); i++) {
		json_t *v = json_object_get(root, bool_fields[i]);

		if (v && !json_is_boolean(v))
			return error_info_set(err, -EINVAL, "calibrate: \"%s\" must be true or false",
					      bool_fields[i]);
	}
	return 0;
}

int socket_protocol_parse_command(const char *line, size_t len, struct socket_command *out,
				  struct error_info *err)
{
	const struct command_spec *spec = NULL;
	json_error_t jerr;
	json_t *root, *cmd;
	const char *key;
	json_t *value;
	size_t i;
	int rc;

	memset(out, 0, sizeof(*out));
	error_info_clear(err);
	while (len > 0 && is_blank(line[0])) {
		line++;
		len--;
	}
	while (len > 0 && is_blank(line[len - 1]))
		len--;
	if (len == 0) {
		out->kind = SOCKET_CMD_NONE;
		return 0;
	}
	if (line[0] != '{')
		return error_info_set(err, -EINVAL,
				      "not a command: send one JSON object per line, e.g. {\"cmd\":\"watch\"}");
	root = json_loadb(line, len, JSON_REJECT_DUPLICATES, &jerr);
	if (!root)
		return error_info_set(err, -EINVAL, "not valid JSON (column %d: %s): send one JSON object per line",
				      jerr.column, jerr.text);
	if (!json_is_object(root)) {
		json_decref(root);
		return error_info_set(err, -EINVAL, "not a JSON object: send e.g. {\"cmd\":\"poll\"}");
	}
	cmd = json_object_get(root, "cmd");
	if (!json_is_string(cmd)) {
		json_decref(root);
		return error_info_set(err, -EINVAL,
				      "missing \"cmd\" string: use watch, poll, status, version, reload, calibrate or disruptor");
	}
	for (i = 0; i < sizeof(command_specs) / sizeof(command_specs[0]); i++)
		if (strcmp(json_string_value(cmd), command_specs[i].name) == 0)
			spec = &command_specs[i];
	if (!spec) {
		/* The unknown name is not echoed: it is arbitrary client input. */
		json_decref(root);
		return error_info_set(err, -EINVAL,
				      "unknown cmd: use watch, poll, status, version, reload, calibrate or disruptor");
	}
	out->name = spec->name;
	if (spec->fields) {
		json_object_foreach(root, key, value) {
			(void)value;
			if (!field_allowed(spec->fields, key)) {
				json_decref(root);
				return error_info_set(err, -EINVAL, "%s: unknown field (allowed: %s)", spec->name,
						      spec->kind == SOCKET_CMD_WATCH ? "enable, raw"
						      : spec->kind == SOCKET_CMD_DISRUPTOR ? "action, name"
											   : "none");
			}
		}
	}
	if (spec->kind == SOCKET_CMD_WATCH) {
		rc = optional_bool(root, "enable", true, &out->watch_enable, err);
		if (rc == 0)
			rc = optional_bool(root, "raw", false, &out->watch_raw, err);
		if (rc < 0) {
			json_decref(root);
			return error_info_prefix(err, "watch");
		}
	}
	out->requires_auth = spec->requires_auth;
	if (spec->kind == SOCKET_CMD_CALIBRATE) {
		json_t *action = json_object_get(root, "action");

		if (!json_is_string(action) || !socket_protocol_calibrate_action_known(json_string_value(action))) {
			json_decref(root);
			return error_info_set(err, -EINVAL, "calibrate: \"action\" must be one of start, progress, "
					      "cancel, fit, apply, rollback");
		}
		if (check_calibrate_fields(root, err) < 0) {
			json_decref(root);
			return -EINVAL;
		}
		out->action = json_string_value(action);
		/* Reading progress changes nothing; everything else does. */
		out->requires_auth = strcmp(out->action, "progress") != 0;
	}
	if (spec->kind == SOCKET_CMD_DISRUPTOR) {
		json_t *action = json_object_get(root, "action");

		if (!json_is_string(action) || strcmp(json_string_value(action), "forget") != 0 ||
		    !json_is_string(json_object_get(root, "name"))) {
			json_decref(root);
			return error_info_set(err, -EINVAL, "disruptor: give \"action\": \"forget\" and the line's "
					      "\"name\" (as in [disruptors])");
		}
		out->action = json_string_value(action);
	}
	out->kind = spec->kind;
	out->args = root;
	return 0;
}

void socket_command_release(struct socket_command *cmd)
{
	if (!cmd)
		return;
	json_decref(cmd->args);
	memset(cmd, 0, sizeof(*cmd));
}

/* --- builders --- */

/* Set key to a real, or null for NAN/inf (JSON has no NaN). Returns -1 on failure. */
static int set_real(json_t *obj, const char *key, double v)
{
	return json_object_set_new(obj, key, isfinite(v) ? json_real(v) : json_null());
}

static int set_string(json_t *obj, const char *key, const char *v)
{
	return json_object_set_new(obj, key, v ? json_string(v) : json_null());
}

static json_t *finish(json_t *obj, int failures)
{
	if (failures != 0) {
		json_decref(obj);
		return NULL;
	}
	return obj;
}

json_t *socket_protocol_build_version(void)
{
	json_t *obj = json_object();
	int f = 0;

	if (!obj)
		return NULL;
	f |= json_object_set_new(obj, "class", json_string("VERSION"));
	f |= json_object_set_new(obj, "release", json_string(HEADINGD_VERSION));
	f |= json_object_set_new(obj, "proto_major", json_integer(SOCKET_PROTO_MAJOR));
	f |= json_object_set_new(obj, "proto_minor", json_integer(SOCKET_PROTO_MINOR));
	return finish(obj, f);
}

/* The HEADING members between "utime" and "valid", in wire order (the LCM message's names). */
static const struct {
	const char *key;
	size_t offset;
} heading_reals[] = {
	{ "heading_mag", offsetof(struct heading_output, heading_mag_deg) },
	{ "heading_true", offsetof(struct heading_output, heading_true_deg) },
	{ "heading_grid", offsetof(struct heading_output, heading_grid_deg) },
	{ "declination", offsetof(struct heading_output, declination_deg) },
	{ "convergence", offsetof(struct heading_output, convergence_deg) },
	{ "pitch", offsetof(struct heading_output, pitch_deg) },
	{ "roll", offsetof(struct heading_output, roll_deg) },
	{ "field", offsetof(struct heading_output, field_ut) },
	{ "dip", offsetof(struct heading_output, dip_deg) },
};

_Static_assert(sizeof(heading_reals) / sizeof(heading_reals[0]) == SOCKET_HEADING_REAL_COUNT,
	       "SOCKET_HEADING_REAL_COUNT is the number of heading_reals");

const char *socket_protocol_heading_real_key(size_t i)
{
	return heading_reals[i].key;
}

double socket_protocol_heading_real(const struct heading_output *h, size_t i)
{
	double v;

	memcpy(&v, (const char *)h + heading_reals[i].offset, sizeof(v));
	return v;
}

/* The gate names of mask, in bit order. */
static int reject_array_fill(json_t *reject, unsigned mask)
{
	int f = json_array_clear(reject);

	for (unsigned bit = 0; bit < HEADING_REJECT_COUNT; bit++)
		if (mask & (1u << bit))
			f |= json_array_append_new(reject, json_string(heading_reject_name(bit)));
	return f;
}

json_t *socket_protocol_build_heading(const struct heading_output *h, int64_t utime_us)
{
	json_t *obj = json_object();
	json_t *reject;
	int f = 0;

	if (!obj)
		return NULL;
	reject = json_array();
	if (!reject) {
		json_decref(obj);
		return NULL;
	}
	f |= reject_array_fill(reject, h->reject);
	f |= json_object_set_new(obj, "class", json_string("HEADING"));
	f |= set_real(obj, "t", h->t_s);
	if (utime_us != 0)
		f |= json_object_set_new(obj, "utime", json_integer((json_int_t)utime_us));
	for (size_t i = 0; i < SOCKET_HEADING_REAL_COUNT; i++)
		f |= set_real(obj, heading_reals[i].key, socket_protocol_heading_real(h, i));
	f |= json_object_set_new(obj, "valid", json_boolean(h->valid));
	f |= json_object_set_new(obj, "reject", reject);
	f |= json_object_set_new(obj, "reject_mask", json_integer((json_int_t)h->reject));
	f |= set_real(obj, "age", h->age_s);
	f |= json_object_set_new(obj, "declination_flagged", json_boolean(h->declination_flagged));
	return finish(obj, f);
}

json_t *socket_protocol_build_raw(const struct sample *s, const struct raw_truth *truth)
{
	static const char *const accel_keys[3] = { "ax", "ay", "az" };
	static const char *const mag_keys[3] = { "mx", "my", "mz" };
	json_t *obj = json_object();
	int f = 0;
	int i;

	if (!obj)
		return NULL;
	f |= json_object_set_new(obj, "class", json_string("RAW"));
	f |= set_real(obj, "t", s->t_s);
	for (i = 0; i < 3; i++) {
		f |= set_real(obj, accel_keys[i], s->has_accel ? s->accel_mps2[i] : NAN);
		f |= set_real(obj, mag_keys[i], s->has_mag ? s->mag_ut[i] : NAN);
	}
	f |= json_object_set_new(obj, "saturated", json_integer((json_int_t)s->saturated));
	if (s->has_temperature)
		f |= set_real(obj, "temp", s->temperature_c);
	if (truth) {
		f |= set_real(obj, "true_heading_mag", truth->heading_mag_deg);
		f |= set_real(obj, "true_pitch", truth->pitch_deg);
		f |= set_real(obj, "true_roll", truth->roll_deg);
	}
	return finish(obj, f);
}

int socket_protocol_raw_add_lines(json_t *raw, const char *const *names, size_t count, unsigned lines)
{
	json_t *obj = json_object();
	int f = 0;

	if (!obj)
		return -1;
	for (size_t i = 0; i < count && i < 32; i++)
		f |= json_object_set_new(obj, names[i], json_integer((lines >> i) & 1u));
	f |= json_object_set_new(raw, "disruptors", obj);
	return f ? -1 : 0;
}

size_t socket_protocol_parse_raw_lines(const json_t *obj, const char **names, size_t max, unsigned *lines)
{
	json_t *d = json_object_get(obj, "disruptors"), *v;
	const char *key;
	size_t n = 0;

	*lines = 0;
	if (!json_is_object(d))
		return 0;
	json_object_foreach(d, key, v) {
		if (n == max || n == 32)
			break;
		names[n] = key;
		if (json_is_integer(v) && json_integer_value(v) == 1)
			*lines |= 1u << n;
		n++;
	}
	return n;
}

json_t *socket_protocol_build_watch(bool enable, bool raw)
{
	json_t *obj = json_object();
	int f = 0;

	if (!obj)
		return NULL;
	f |= json_object_set_new(obj, "class", json_string("WATCH"));
	f |= json_object_set_new(obj, "enable", json_boolean(enable));
	f |= json_object_set_new(obj, "raw", json_boolean(raw));
	return finish(obj, f);
}

json_t *socket_protocol_build_error(const char *cmd, const char *message)
{
	json_t *obj = json_object();
	int f = 0;

	if (!obj)
		return NULL;
	f |= json_object_set_new(obj, "class", json_string("ERROR"));
	if (cmd)
		f |= json_object_set_new(obj, "cmd", json_string(cmd));
	f |= json_object_set_new(obj, "message", json_string(message ? message : "error"));
	return finish(obj, f);
}

void socket_status_init(struct socket_status *st)
{
	memset(st, 0, sizeof(*st));
	st->rate_configured_hz = NAN;
	st->rate_measured_hz = NAN;
	st->calibration_residual_pct = NAN;
	st->calibration_expected_error_deg = NAN;
	st->uptime_s = NAN;
	st->last_heading_age_s = NAN;
}

static json_t *build_gates(const struct heading_engine_counters *c)
{
	json_t *gates = json_object();
	json_t *rejected;
	unsigned bit;
	int f = 0;

	if (!gates)
		return NULL;
	rejected = json_object();
	if (!rejected) {
		json_decref(gates);
		return NULL;
	}
	for (bit = 0; bit < HEADING_REJECT_COUNT; bit++)
		f |= json_object_set_new(rejected, heading_reject_name(bit), json_integer((json_int_t)c->rejected[bit]));
	f |= json_object_set_new(gates, "samples", json_integer((json_int_t)c->samples));
	f |= json_object_set_new(gates, "valid", json_integer((json_int_t)c->valid));
	f |= json_object_set_new(gates, "rejected", rejected);
	/* samples on which the noise ceiling bound (gates.h noise_max_factor) */
	f |= json_object_set_new(gates, "noise_ceiling", json_integer((json_int_t)c->noise_ceiling));
	return finish(gates, f);
}

json_t *socket_protocol_build_status(const struct socket_status *st)
{
	json_t *obj = json_object();
	json_t *cal, *gates;
	int f = 0;

	if (!obj)
		return NULL;
	cal = json_object();
	gates = build_gates(&st->counters);
	if (!cal || !gates) {
		json_decref(cal);
		json_decref(gates);
		json_decref(obj);
		return NULL;
	}
	f |= json_object_set_new(cal, "calibrated", json_boolean(st->calibrated));
	f |= set_string(cal, "path", st->calibration_path);
	f |= set_string(cal, "method", st->calibration_method);
	f |= set_string(cal, "time", st->calibration_time);
	f |= set_real(cal, "residual_pct", st->calibration_residual_pct);
	f |= set_real(cal, "expected_error_deg", st->calibration_expected_error_deg);
	f |= json_object_set_new(cal, "accel", json_boolean(st->calibration_has_accel));

	f |= json_object_set_new(obj, "class", json_string("STATUS"));
	f |= json_object_set_new(obj, "release", json_string(HEADINGD_VERSION));
	f |= set_string(obj, "part", st->part);
	f |= set_string(obj, "sensor_state", st->sensor_state);
	f |= set_string(obj, "bus", st->bus);
	f |= set_real(obj, "rate_configured_hz", st->rate_configured_hz);
	f |= set_real(obj, "rate_measured_hz", st->rate_measured_hz);
	f |= json_object_set_new(obj, "calibration", cal);
	f |= json_object_set_new(obj, "gates", gates);
	f |= set_real(obj, "uptime_s", st->uptime_s);
	f |= json_object_set_new(obj, "has_heading", json_boolean(st->has_heading));
	f |= set_real(obj, "last_heading_age_s", st->last_heading_age_s);
	f |= json_object_set_new(obj, "sensor_errors", json_integer((json_int_t)st->sensor_errors));
	f |= json_object_set_new(obj, "sensor_recoveries", json_integer((json_int_t)st->sensor_recoveries));
	f |= set_string(obj, "lcm_state", st->lcm_state);
	f |= json_object_set_new(obj, "lcm_errors", json_integer((json_int_t)st->lcm_errors));
	f |= set_string(obj, "last_error", st->last_error);
	f |= json_object_set_new(obj, "clients", json_integer(st->clients));
	f |= json_object_set_new(obj, "watchers", json_integer(st->watchers));
	f |= json_object_set_new(obj, "clients_dropped", json_integer((json_int_t)st->clients_dropped));
	f |= json_object_set_new(obj, "clients_refused", json_integer((json_int_t)st->clients_refused));
	f |= json_object_set_new(obj, "clients_idle_closed", json_integer((json_int_t)st->clients_idle_closed));
	f |= json_object_set_new(obj, "commands_denied", json_integer((json_int_t)st->commands_denied));
	if (json_is_object(st->extra)) {
		const char *key;
		json_t *value;

		/* json_object_foreach needs a non-const object; the values are only referenced. */
		json_object_foreach((json_t *)st->extra, key, value)
			if (strcmp(key, "class") != 0)
				f |= json_object_set(obj, key, value);
	}
	return finish(obj, f);
}

char *socket_protocol_serialize(const json_t *obj, size_t *len)
{
	char *text = json_dumps(obj, JSON_COMPACT | JSON_REAL_PRECISION(SOCKET_REAL_DIGITS));
	char *line;
	size_t n;

	if (!text)
		return NULL;
	n = strlen(text);
	line = realloc(text, n + 2);
	if (!line) {
		free(text);
		return NULL;
	}
	line[n] = '\n';
	line[n + 1] = '\0';
	*len = n + 1;
	return line;
}

/* --- client side --- */

const char *socket_protocol_message_class(const json_t *obj)
{
	return json_string_value(json_object_get(obj, "class"));
}

/* A number, or NAN for null/absent when allow_null; -EINVAL otherwise. */
static int get_real(const json_t *obj, const char *key, bool allow_null, double *out, struct error_info *err)
{
	json_t *v = json_object_get(obj, key);

	if (json_is_number(v)) {
		*out = json_number_value(v);
		return 0;
	}
	if (allow_null && (!v || json_is_null(v))) {
		*out = NAN;
		return 0;
	}
	return error_info_set(err, -EINVAL, "\"%s\" is missing or not a number", key);
}

int socket_protocol_parse_heading(const json_t *obj, struct heading_output *h, int64_t *utime_us,
				  struct error_info *err)
{
	json_t *valid, *mask, *utime, *flagged;
	int rc = 0;

	memset(h, 0, sizeof(*h));
	if (!socket_protocol_message_class(obj) || strcmp(socket_protocol_message_class(obj), "HEADING") != 0)
		return error_info_set(err, -EINVAL, "not a HEADING object");
	rc |= get_real(obj, "t", false, &h->t_s, err);
	/* null before the first good heading (heading_engine.h: NaN), as the daemon sends it */
	rc |= get_real(obj, "heading_mag", true, &h->heading_mag_deg, err);
	rc |= get_real(obj, "heading_true", true, &h->heading_true_deg, err);
	rc |= get_real(obj, "heading_grid", true, &h->heading_grid_deg, err);
	rc |= get_real(obj, "declination", true, &h->declination_deg, err);
	rc |= get_real(obj, "convergence", true, &h->convergence_deg, err);
	rc |= get_real(obj, "pitch", true, &h->pitch_deg, err);
	rc |= get_real(obj, "roll", true, &h->roll_deg, err);
	rc |= get_real(obj, "field", true, &h->field_ut, err);
	rc |= get_real(obj, "dip", true, &h->dip_deg, err);
	rc |= get_real(obj, "age", true, &h->age_s, err);
	if (rc != 0)
		return -EINVAL;
	valid = json_object_get(obj, "valid");
	mask = json_object_get(obj, "reject_mask");
	if (!json_is_boolean(valid) || !json_is_integer(mask) || json_integer_value(mask) < 0)
		return error_info_set(err, -EINVAL, "HEADING needs boolean \"valid\" and integer \"reject_mask\"");
	h->valid = json_is_true(valid);
	h->reject = (unsigned)json_integer_value(mask);
	flagged = json_object_get(obj, "declination_flagged");
	h->declination_flagged = json_is_true(flagged);
	utime = json_object_get(obj, "utime");
	if (utime_us)
		*utime_us = json_is_integer(utime) ? (int64_t)json_integer_value(utime) : 0;
	return 0;
}

int socket_protocol_parse_raw(const json_t *obj, struct sample *s, struct raw_truth *truth,
			      bool *has_truth, struct error_info *err)
{
	static const char *const accel_keys[3] = { "ax", "ay", "az" };
	static const char *const mag_keys[3] = { "mx", "my", "mz" };
	json_t *sat, *temp;
	int rc = 0;
	int i;

	memset(s, 0, sizeof(*s));
	if (!socket_protocol_message_class(obj) || strcmp(socket_protocol_message_class(obj), "RAW") != 0)
		return error_info_set(err, -EINVAL, "not a RAW object");
	rc |= get_real(obj, "t", false, &s->t_s, err);
	for (i = 0; i < 3; i++) {
		rc |= get_real(obj, accel_keys[i], true, &s->accel_mps2[i], err);
		rc |= get_real(obj, mag_keys[i], true, &s->mag_ut[i], err);
	}
	if (rc != 0)
		return -EINVAL;
	s->has_accel = isfinite(s->accel_mps2[0]) && isfinite(s->accel_mps2[1]) && isfinite(s->accel_mps2[2]);
	s->has_mag = isfinite(s->mag_ut[0]) && isfinite(s->mag_ut[1]) && isfinite(s->mag_ut[2]);
	sat = json_object_get(obj, "saturated");
	s->saturated = json_is_integer(sat) ? (unsigned)json_integer_value(sat) : 0;
	temp = json_object_get(obj, "temp");
	if (json_is_number(temp)) {
		s->has_temperature = true;
		s->temperature_c = json_number_value(temp);
	}
	*has_truth = json_object_get(obj, "true_heading_mag") != NULL;
	if (*has_truth && truth) {
		rc |= get_real(obj, "true_heading_mag", true, &truth->heading_mag_deg, err);
		rc |= get_real(obj, "true_pitch", true, &truth->pitch_deg, err);
		rc |= get_real(obj, "true_roll", true, &truth->roll_deg, err);
		if (rc != 0)
			return -EINVAL;
	}
	return 0;
}
