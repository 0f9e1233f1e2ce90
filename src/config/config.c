/* config: load the INI configuration into struct headingd_config (include/headingd/config/config.h).
 *
 * inih does the INI syntax; this file is generic over the key table in config_keys.c. The
 * Debian build of inih does not pass line numbers to the handler, so the text is fed to
 * ini_parse_stream through a reader that counts lines itself: the handler runs right after
 * the reader returned the key's line, so the count is the key's line. */
#include "headingd/config/config.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/atomic_file.h"

#define CONFIG_KEYS_MAX 128
#define LOCATION_KEYS 5

struct load_state {
	struct headingd_config *cfg;
	const char *name;
	const char *text;
	size_t pos;
	int lineno;
	bool line_indented;                 /* current line starts with a blank */
	int section_line;                   /* line of the latest [section] header */
	char section[CONFIG_NAME_MAX];
	int seen_line[CONFIG_KEYS_MAX];     /* per key: line it was given on, 0 = not given */
	int location_line;                  /* first [location] header, 0 = none */
	int disruptor_line[CONFIG_DISRUPTORS_MAX];
	bool failed;
	struct error_info *err;
};

static int fail(struct load_state *st, int line, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Record the first error only ("name:line: ..."): later ones are usually its consequences. */
static int fail(struct load_state *st, int line, const char *fmt, ...)
{
	char msg[ERROR_INFO_TEXT_MAX];
	va_list args;

	if (st->failed)
		return 0;
	va_start(args, fmt);
	vsnprintf(msg, sizeof(msg), fmt, args);
	va_end(args);
	if (line > 0)
		error_info_set(st->err, -EINVAL, "%s:%d: %s", st->name, line, msg);
	else
		error_info_set(st->err, -EINVAL, "%s: %s", st->name, msg);
	st->failed = true;
	return 0;
}

static bool section_known(const char *name)
{
	for (const char *const *s = config_section_names(); *s; s++)
		if (!strcmp(*s, name))
			return true;
	return false;
}

static void list_sections(char *buf, size_t len)
{
	size_t used = 0;
	buf[0] = '\0';
	for (const char *const *s = config_section_names(); *s && used < len; s++)
		used += (size_t)snprintf(buf + used, len - used, "%s[%s]", used ? " " : "", *s);
}

static void list_keys(const char *section, char *buf, size_t len)
{
	size_t used = 0;
	buf[0] = '\0';
	for (size_t i = 0; i < config_key_count() && used < len; i++) {
		const struct config_key *k = config_key_at(i);
		if (!strcmp(k->section, section))
			used += (size_t)snprintf(buf + used, len - used, "%s%s", used ? ", " : "", k->name);
	}
}

/* A [section] header: check it here so that an unknown section is an error even when empty. */
static void note_section_header(struct load_state *st, const char *line, size_t n)
{
	const char *close = memchr(line, ']', n);
	if (!close)
		return; /* inih reports the syntax error */
	size_t len = (size_t)(close - line - 1);
	char name[CONFIG_NAME_MAX];
	if (len >= sizeof(name))
		len = sizeof(name) - 1;
	memcpy(name, line + 1, len);
	name[len] = '\0';
	st->section_line = st->lineno;
	if (!section_known(name)) {
		char valid[256];
		list_sections(valid, sizeof(valid));
		fail(st, st->lineno, "unknown section [%s]; valid sections: %s", name, valid);
	} else if (!strcmp(name, "location") && st->location_line == 0) {
		st->location_line = st->lineno;
	}
}

/* fgets-style reader over the text that counts lines and refuses lines inih would split. */
static char *reader(char *str, int num, void *stream)
{
	struct load_state *st = stream;
	const char *s = st->text + st->pos;

	if (st->failed || *s == '\0')
		return NULL;
	const char *nl = strchr(s, '\n');
	size_t n = nl ? (size_t)(nl - s) + 1 : strlen(s);
	st->lineno++;
	st->pos += n;
	size_t content = n;
	while (content > 0 && (s[content - 1] == '\n' || s[content - 1] == '\r'))
		content--;
	if (content > CONFIG_LINE_MAX || n + 1 > (size_t)num) {
		fail(st, st->lineno, "line longer than %d characters; shorten it", CONFIG_LINE_MAX);
		return NULL;
	}
	memcpy(str, s, n);
	str[n] = '\0';

	st->line_indented = n > 0 && (s[0] == ' ' || s[0] == '\t');
	const char *p = s;
	while (p < s + n && (*p == ' ' || *p == '\t'))
		p++;
	if (p < s + n && *p == '[' && !st->line_indented)
		note_section_header(st, p, n - (size_t)(p - s));
	return str;
}

static bool disruptor_name_ok(const char *name)
{
	size_t n = strlen(name);
	if (n == 0 || n >= CONFIG_NAME_MAX)
		return false;
	return strspn(name, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") == n;
}

static int handle_disruptor(struct load_state *st, const char *name, const char *value)
{
	struct headingd_config *cfg = st->cfg;

	for (size_t i = 0; i < cfg->disruptor_count; i++)
		if (!strcmp(cfg->disruptors[i].name, name))
			return fail(st, st->lineno, "[disruptors] %s given twice (first at line %d)%s", name,
				    st->disruptor_line[i],
				    st->line_indented ? "; an indented line continues the previous key: "
							"put each value on one unindented line" : "");
	if (!disruptor_name_ok(name))
		return fail(st, st->lineno, "[disruptors] '%s' is not a valid disruptor name; use letters, "
			    "digits, '_' and '-' (at most %d characters)", name, CONFIG_NAME_MAX - 1);
	if (cfg->disruptor_count == CONFIG_DISRUPTORS_MAX)
		return fail(st, st->lineno, "[disruptors] more than %d disruptors; combine lines or remove some",
			    CONFIG_DISRUPTORS_MAX);
	struct config_disruptor *d = &cfg->disruptors[cfg->disruptor_count];
	struct error_info line_err;

	if (config_gpio_line_parse(value, &d->line, &line_err) < 0)
		return fail(st, st->lineno, "[disruptors] %s = %s: %s", name, value, line_err.text);
	snprintf(d->name, sizeof(d->name), "%s", name);
	st->disruptor_line[cfg->disruptor_count] = st->lineno;
	cfg->disruptor_count++;
	return 1;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
	struct load_state *st = user;

	if (st->failed)
		return 0;
	if (section[0] == '\0')
		return fail(st, st->lineno, "'%s' is outside any section; put it under its [section]", name);
	if (!section_known(section)) {
		char valid[256];
		list_sections(valid, sizeof(valid));
		return fail(st, st->lineno, "unknown section [%s]; valid sections: %s", section, valid);
	}
	if (!strcmp(section, "disruptors") && !config_key_find(section, name))
		return handle_disruptor(st, name, value);

	const struct config_key *key = config_key_find(section, name);
	if (!key) {
		char valid[400];
		list_keys(section, valid, sizeof(valid));
		return fail(st, st->lineno, "unknown key '%s' in [%s]; valid keys: %s", name, section, valid);
	}
	size_t index = (size_t)(key - config_key_at(0));
	if (st->seen_line[index])
		return fail(st, st->lineno, "[%s] %s given twice (first at line %d)%s", section, name,
			    st->seen_line[index],
			    st->line_indented ? "; an indented line continues the previous key: put each "
						"value on one unindented line" : "");
	char why[200] = "";
	if (config_key_parse(key, value, st->cfg, why, sizeof(why)) < 0) {
		char valid[300];
		config_key_describe(key, valid, sizeof(valid));
		return fail(st, st->lineno, "[%s] %s = %s: %s; valid: %s", section, name, value, why, valid);
	}
	st->seen_line[index] = st->lineno;
	return 1;
}

static int seen(const struct load_state *st, const char *section, const char *name)
{
	const struct config_key *key = config_key_find(section, name);
	return key ? st->seen_line[key - config_key_at(0)] : 0;
}

/* Magnetometer rates each part has (see config_keys.c for the datasheet tables). */
static bool mag_odr_fits_part(enum config_sensor_part part, double odr_hz)
{
	static const double dlhc[] = { 0.75, 1.5, 3, 7.5, 15, 30, 75, 220 };
	static const double agr[] = { 10, 20, 50, 100 };
	const double *list = part == CONFIG_SENSOR_PART_LSM303DLHC ? dlhc : agr;
	size_t n = part == CONFIG_SENSOR_PART_LSM303DLHC ? 8 : 4;
	for (size_t i = 0; i < n; i++)
		if (fabs(list[i] - odr_hz) < 1e-9)
			return true;
	return false;
}

/* Rules that involve more than one key. */
static void check_whole(struct load_state *st)
{
	struct headingd_config *cfg = st->cfg;

	cfg->sensor.sim = !strcmp(cfg->sensor.bus, "sim");
	if (!cfg->sensor.sim && cfg->sensor.bus[0] != '/')
		fail(st, seen(st, "sensor", "bus"), "[sensor] bus = %s: not a device path; valid: an i2c-dev "
		     "path such as /dev/i2c-1, or sim for the simulator", cfg->sensor.bus);
	if (cfg->sensor.part != CONFIG_SENSOR_PART_AUTO && cfg->sensor.mag_odr_hz != 0.0 &&
	    !mag_odr_fits_part(cfg->sensor.part, cfg->sensor.mag_odr_hz))
		fail(st, seen(st, "sensor", "mag_odr_hz"), "[sensor] mag_odr_hz = %g: the %s has no such rate; "
		     "valid: %s, or 0 for automatic", cfg->sensor.mag_odr_hz, config_sensor_part_name(cfg->sensor.part),
		     cfg->sensor.part == CONFIG_SENSOR_PART_LSM303DLHC ? "0.75, 1.5, 3, 7.5, 15, 30, 75, 220"
								     : "10, 20, 50, 100");
	if (cfg->socket.path[0] != '/')
		fail(st, seen(st, "socket", "path"), "[socket] path = %s: must be an absolute path",
		     cfg->socket.path);
	/* The default reserve shrinks with a small max_clients (an old config keeps loading); one
	 * given that leaves nothing for the socket group is a mistake. */
	if (cfg->socket.reserved_clients >= cfg->socket.max_clients && !seen(st, "socket", "reserved_clients"))
		cfg->socket.reserved_clients = cfg->socket.max_clients - 1;
	if (cfg->socket.reserved_clients >= cfg->socket.max_clients)
		fail(st, seen(st, "socket", "reserved_clients"), "[socket] reserved_clients = %d leaves none of "
		     "max_clients = %d for the socket group; keep it below max_clients", cfg->socket.reserved_clients,
		     cfg->socket.max_clients);

	int rpy = seen(st, "mount", "boresight_rpy_deg"), quat = seen(st, "mount", "boresight_quaternion");
	if (rpy && quat)
		fail(st, rpy > quat ? rpy : quat, "[mount] boresight_rpy_deg (line %d) and boresight_quaternion "
		     "(line %d) both given; keep one of them", rpy, quat);

	static const char *const location_keys[LOCATION_KEYS] = { "latitude_deg", "longitude_deg", "height_m",
								    "model", "model_dir" };
	int any = 0;
	for (int i = 0; i < LOCATION_KEYS; i++)
		if (seen(st, "location", location_keys[i]))
			any = seen(st, "location", location_keys[i]);
	int lat = seen(st, "location", "latitude_deg"), lon = seen(st, "location", "longitude_deg");
	if (any && (!lat || !lon))
		fail(st, st->location_line ? st->location_line : any,
		     "[location] needs both latitude_deg and longitude_deg (missing: %s); give both, or remove "
		     "the section to run without a location (magnetic heading only)",
		     !lat && !lon ? "latitude_deg and longitude_deg" : !lat ? "latitude_deg" : "longitude_deg");
	cfg->location.has_location = lat && lon;
	cfg->sim_earth_field_set = seen(st, "sim", "earth_field_ut") != 0;
	cfg->lcm.url_line = seen(st, "lcm", "url");
	cfg->motion.url_line = seen(st, "motion", "url");
}

int config_load_string(const char *text, const char *name, struct headingd_config *cfg,
		       struct error_info *err)
{
	static struct load_state zero_state;
	struct load_state *st = malloc(sizeof(*st));

	config_defaults(cfg);
	error_info_clear(err);
	if (!name)
		name = "<config>";
	snprintf(cfg->source, sizeof(cfg->source), "%s", name);
	if (!st)
		return error_info_set(err, -ENOMEM, "%s: out of memory", name);
	*st = zero_state;
	st->cfg = cfg;
	st->name = name;
	st->text = text ? text : "";
	st->err = err;
	if (config_key_count() > CONFIG_KEYS_MAX) {
		free(st);
		return error_info_set(err, -EINVAL, "config: key table larger than CONFIG_KEYS_MAX");
	}

	/* Debian's inih takes its line buffer size at run time: a heap buffer that holds
	 * CONFIG_LINE_MAX characters, newline and NUL (its compiled-in 200 would cut a path). */
	ini_use_stack = false;
	ini_allow_realloc = false;
	ini_max_line = ini_initial_alloc = CONFIG_LINE_MAX + 3;
	int rc = ini_parse_stream(reader, st, handler, st);
	if (!st->failed && rc > 0)
		fail(st, rc, "not 'key = value', '[section]' or a comment ('#' or ';' at the start of a line)");
	else if (!st->failed && rc < 0)
		fail(st, 0, "out of memory while parsing");
	if (!st->failed)
		check_whole(st);
	rc = st->failed ? -EINVAL : 0;
	free(st);
	return rc;
}

int config_load_file(const char *path, struct headingd_config *cfg, struct error_info *err)
{
	char *buf = NULL;
	size_t len = 0;
	/* never blocks: a FIFO, a directory or a device is refused for what it is */
	int rc = atomic_file_read(path, CONFIG_FILE_MAX_BYTES, &buf, &len, err);

	config_defaults(cfg);
	if (rc == -ENOENT || rc == -EACCES || rc == -ENOTDIR)
		return error_info_set(err, rc, "cannot read config %s: %s; check the path (the packaged one is "
				      "/etc/headingd/headingd.conf) and its permissions", path, strerror(-rc));
	if (rc < 0)
		return error_info_prefix(err, "config");
	if (strlen(buf) != len) {
		free(buf);
		return error_info_set(err, -EINVAL, "config %s contains a NUL byte: it is not a text file", path);
	}
	rc = config_load_string(buf, path, cfg, err);
	free(buf);
	return rc;
}
