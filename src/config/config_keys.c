/* config_keys: the table of every configuration key (section, name, type, range, where it
 * lands) and the parsers for the few values that are not plain numbers, booleans or strings.
 * It knows nothing of the loader (config.c), which is generic over this table;
 * config/headingd.conf and config/sim.conf document the same keys, and tests/unit/test_config.c
 * checks that they agree. */
#include "headingd/config/config_keys.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "headingd/engine/mount.h"

#define ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))
#define OFF(member) offsetof(struct headingd_config, member)
#define SIZEOF(member) sizeof(((struct headingd_config *)0)->member)

/* --- custom parsers --- */

/* Skip blanks and at most one comma between numbers: false when a field is empty
 * ("1,,0", a leading or trailing comma), which is a typo, not a list. */
static bool skip_separator(const char **p, bool first)
{
	bool comma = false;

	for (;; (*p)++) {
		if (**p == ' ' || **p == '\t')
			continue;
		if (**p != ',')
			break;
		if (comma || first)
			return false;
		comma = true;
	}
	return !(comma && **p == '\0');
}

/* Exactly count finite decimal numbers separated by commas and/or blanks. strtod also reads
 * hex floats (0x1p5), "inf" and "nan": only decimal digits, sign, point and exponent are
 * taken. 0 or -EINVAL with a reason in why. */
static int parse_numbers(const char *text, double *out, size_t count, char *why, size_t why_len)
{
	const char *p = text;
	size_t found = 0;

	for (;;) {
		if (!skip_separator(&p, found == 0)) {
			snprintf(why, why_len, "field %zu of the list is empty", found + 1);
			return -EINVAL;
		}
		if (*p == '\0')
			break;
		size_t token = strcspn(p, ", \t");
		if (strspn(p, "0123456789+-.eE") < token) {
			snprintf(why, why_len, "'%.*s' is not a number (decimal digits only)", (int)token, p);
			return -EINVAL;
		}
		char *end;
		double v = strtod(p, &end);
		if (end == p || (*end != '\0' && *end != ',' && *end != ' ' && *end != '\t')) {
			const char *stop = p + strcspn(p, ", \t");
			snprintf(why, why_len, "'%.*s' is not a number", (int)(stop - p), p);
			return -EINVAL;
		}
		if (!isfinite(v)) {
			snprintf(why, why_len, "'%.*s' is not a finite number", (int)(end - p), p);
			return -EINVAL;
		}
		if (found < count)
			out[found] = v;
		found++;
		p = end;
	}
	if (found != count) {
		snprintf(why, why_len, "%zu number%s given, %zu needed", found, found == 1 ? "" : "s", count);
		return -EINVAL;
	}
	return 0;
}

static int parse_sensor_part(const struct config_key *key, const char *value, void *dst, char *why,
			     size_t why_len)
{
	(void)key;
	if (config_sensor_part_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a known part", value);
	return -EINVAL;
}

static int parse_hard_iron(const struct config_key *key, const char *value, void *dst, char *why,
			   size_t why_len)
{
	(void)key;
	if (config_hard_iron_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a hard-iron tracking mode", value);
	return -EINVAL;
}

static int parse_sim_part(const struct config_key *key, const char *value, void *dst, char *why, size_t why_len)
{
	(void)key;
	if (sim_part_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a simulated part", value);
	return -EINVAL;
}

static int parse_sim_motion(const struct config_key *key, const char *value, void *dst, char *why,
			    size_t why_len)
{
	(void)key;
	if (sim_motion_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a motion", value);
	return -EINVAL;
}

static int parse_sim_fault(const struct config_key *key, const char *value, void *dst, char *why,
			   size_t why_len)
{
	(void)key;
	if (sim_fault_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a fault", value);
	return -EINVAL;
}

static int parse_log_level(const struct config_key *key, const char *value, void *dst, char *why,
			   size_t why_len)
{
	(void)key;
	if (log_level_parse(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not a log level", value);
	return -EINVAL;
}

static int parse_axis_remap(const struct config_key *key, const char *value, void *dst, char *why,
			    size_t why_len)
{
	(void)key;
	if (mount_config_parse_remap(value, dst) == 0)
		return 0;
	snprintf(why, why_len, "'%s' is not three distinct signed axes forming a rotation (no mirror)", value);
	return -EINVAL;
}

static int parse_boresight_rpy(const struct config_key *key, const char *value, void *dst, char *why,
			       size_t why_len)
{
	double rpy[3];
	(void)key;
	if (parse_numbers(value, rpy, 3, why, why_len) < 0)
		return -EINVAL;
	for (int i = 0; i < 3; i++)
		if (rpy[i] < -180.0 || rpy[i] > 180.0) {
			snprintf(why, why_len, "%g is out of range", rpy[i]);
			return -EINVAL;
		}
	mount_config_set_boresight_euler_deg(dst, rpy[0], rpy[1], rpy[2]);
	return 0;
}

static int parse_boresight_quaternion(const struct config_key *key, const char *value, void *dst, char *why,
				      size_t why_len)
{
	double q[4];
	(void)key;
	if (parse_numbers(value, q, 4, why, why_len) < 0)
		return -EINVAL;
	double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
	/* A quaternion far from unit length is a typo, not a rotation: refuse it rather than
	 * silently normalise a wrong value. */
	if (fabs(norm - 1.0) > 0.01) {
		snprintf(why, why_len, "the quaternion has norm %.4g, not 1", norm);
		return -EINVAL;
	}
	if (mount_config_set_boresight_quaternion(dst, q) < 0) {
		snprintf(why, why_len, "not a rotation quaternion");
		return -EINVAL;
	}
	return 0;
}

static int parse_gpio_line(const struct config_key *key, const char *value, void *dst, char *why,
			   size_t why_len)
{
	struct config_gpio_line *line = dst;
	struct error_info err;

	(void)key;
	if (value[0] == '\0') {
		memset(line, 0, sizeof(*line));
		return 0;
	}
	if (config_gpio_line_parse(value, line, &err) == 0)
		return 0;
	snprintf(why, why_len, "%s", err.text);
	return -EINVAL;
}

/* --- the table --- */

#define K_BOOL(sec, nm, member) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_BOOL, .offset = OFF(member) }
#define K_INT(sec, nm, member, lo, hi) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_INT, .offset = OFF(member), .min = lo, .max = hi }
#define K_INT_CHOICE(sec, nm, member, list) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_INT, .offset = OFF(member), \
	  .choices = list, .choice_count = ARRAY_LEN(list) }
#define K_DOUBLE(sec, nm, member, lo, hi) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_DOUBLE, .offset = OFF(member), .min = lo, .max = hi }
#define K_DOUBLE_CHOICE(sec, nm, member, list) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_DOUBLE, .offset = OFF(member), \
	  .choices = list, .choice_count = ARRAY_LEN(list) }
#define K_DOUBLES(sec, nm, member, lo, hi) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_DOUBLES, .offset = OFF(member), \
	  .size = SIZEOF(member) / sizeof(double), .min = lo, .max = hi }
#define K_STRING(sec, nm, member, must, what) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_STRING, .offset = OFF(member), \
	  .size = SIZEOF(member), .nonempty = must, .valid = what }
#define K_CUSTOM(sec, nm, member, fn, what) \
	{ .section = sec, .name = nm, .type = CONFIG_TYPE_CUSTOM, .offset = OFF(member), .parse = fn, .valid = what }

/* LSM303DLHC/AGR CTRL_REG1_A ODR field: 1..400 Hz and 1.344 kHz in normal mode
 * (DLHC datasheet Table 20, AGR datasheet Table 32). */
static const double accel_odr_choices[] = { 1, 10, 25, 50, 100, 200, 400, 1344 };
/* CTRL_REG4_A FS field: +-2, 4, 8, 16 g (DLHC Table 27, AGR Table 39). */
static const double accel_range_choices[] = { 2, 4, 8, 16 };
/* DLHC CRA_REG_M DO field (Table 72): 0.75..220 Hz; AGR CFG_REG_A_M ODR (Table 90): 10, 20,
 * 50, 100 Hz; 0 = the driver's default for the detected part (lsm303.h). */
static const double mag_odr_choices[] = { 0, 0.75, 1.5, 3, 7.5, 10, 15, 20, 30, 50, 75, 100, 220 };
/* DLHC CRB_REG_M GN field (Table 75): +-1.3..8.1 gauss. */
static const double mag_range_choices[] = { 1.3, 1.9, 2.5, 4.0, 4.7, 5.6, 8.1 };

static const struct config_key keys[] = {
	/* [sensor] */
	K_STRING("sensor", "bus", sensor.bus, true, "an i2c-dev path such as /dev/i2c-1, or sim"),
	K_CUSTOM("sensor", "part", sensor.part, parse_sensor_part, "auto, lsm303dlhc or lsm303agr"),
	K_DOUBLE("sensor", "rate_hz", sensor.rate_hz, 1, 400),
	K_DOUBLE_CHOICE("sensor", "accel_odr_hz", sensor.accel_odr_hz, accel_odr_choices),
	K_INT_CHOICE("sensor", "accel_range_g", sensor.accel_range_g, accel_range_choices),
	K_DOUBLE_CHOICE("sensor", "mag_odr_hz", sensor.mag_odr_hz, mag_odr_choices),
	K_DOUBLE_CHOICE("sensor", "mag_range_gauss", sensor.mag_range_gauss, mag_range_choices),
	K_BOOL("sensor", "mag_offset_cancellation", sensor.mag_offset_cancellation),
	K_CUSTOM("sensor", "drdy_line", sensor.drdy, parse_gpio_line,
		 "empty, a line name (GPIO4) or chip:offset (gpiochip0:4), optionally :active-low"),
	K_DOUBLE("sensor", "verify_interval_s", sensor.verify_interval_s, 0, 3600),
	K_INT("sensor", "stuck_readings", sensor.stuck_readings, 0, 1000),

	/* [sim] */
	K_CUSTOM("sim", "part", sim.part, parse_sim_part,
		 "lsm303dlhc, lsm303agr, or foreign (an unknown device at 0x19, for tests)"),
	K_CUSTOM("sim", "motion", sim.motion, parse_sim_motion, "static, spin, tumble or drive"),
	{ .section = "sim", .name = "seed", .type = CONFIG_TYPE_UINT64, .offset = OFF(sim.seed) },
	K_DOUBLE("sim", "heading_deg", sim.heading_deg, -360, 360),
	K_DOUBLE("sim", "pitch_deg", sim.pitch_deg, -90, 90),
	K_DOUBLE("sim", "roll_deg", sim.roll_deg, -180, 180),
	K_DOUBLE("sim", "spin_rate_dps", sim.spin_rate_dps, -720, 720),
	K_DOUBLE("sim", "tumble_rate_dps", sim.tumble_rate_dps, 0, 720),
	K_DOUBLE("sim", "drive_tilt_deg", sim.drive_tilt_deg, 0, 45),
	K_DOUBLE("sim", "drive_time_scale", sim.drive_time_scale, 0.1, 10),
	K_DOUBLES("sim", "hard_iron_ut", sim.hard_iron_ut, -1000, 1000),
	K_DOUBLES("sim", "hard_iron_step_ut", sim.hard_iron_step_ut, -1000, 1000),
	K_DOUBLE("sim", "hard_iron_step_at_s", sim.hard_iron_step_at_s, 0, 1e6),
	K_DOUBLES("sim", "soft_iron", sim.soft_iron, -5, 5),
	K_DOUBLES("sim", "misalignment_deg", sim.misalignment_deg, -10, 10),
	K_DOUBLE("sim", "noise_ut", sim.mag_noise_ut, 0, 100),
	K_DOUBLE("sim", "accel_noise_mps2", sim.accel_noise_mps2, 0, 10),
	K_DOUBLE("sim", "linear_accel_mps2", sim.linear_accel_mps2, 0, 50),
	K_DOUBLE("sim", "vibration_mps2", sim.vibration_mps2, 0, 50),
	K_DOUBLES("sim", "disruptor_ut", sim.disruptor_ut, -1000, 1000),
	K_DOUBLE("sim", "disruptor_period_s", sim.disruptor_period_s, 0, 86400),
	K_DOUBLE("sim", "disruptor_duty", sim.disruptor_duty, 0, 1),
	K_DOUBLE("sim", "temperature_c", sim.temperature_c, -40, 85),
	K_DOUBLES("sim", "agr_zero_offset_ut", sim.agr_zero_offset_ut, -100, 100),
	K_DOUBLE("sim", "agr_uncomp_tempco_ut_per_c", sim.agr_uncomp_tempco_ut_per_c, -10, 10),
	K_CUSTOM("sim", "fault", sim.fault, parse_sim_fault, "none, nack, absent, stuck, eio or reset"),
	K_DOUBLE("sim", "fault_start_s", sim.fault_start_s, 0, 1e6),
	K_DOUBLE("sim", "fault_duration_s", sim.fault_duration_s, 0, 1e6),
	K_DOUBLE("sim", "fault_period_s", sim.fault_period_s, 0, 1e6),
	K_INT("sim", "fault_after_transfers", sim.fault_after_transfers, 0, 1000000),
	K_DOUBLES("sim", "earth_field_ut", sim.earth_field_ned_ut, -100, 100),

	/* [location] */
	K_DOUBLE("location", "latitude_deg", location.latitude_deg, -90, 90),
	K_DOUBLE("location", "longitude_deg", location.longitude_deg, -180, 180),
	/* WMM validity: 1 km below to 850 km above the ellipsoid. */
	K_DOUBLE("location", "height_m", location.height_m, -1000, 850000),
	K_STRING("location", "model", location.model, true, "a GeographicLib magnetic model name (wmm2025)"),
	K_STRING("location", "model_dir", location.model_dir, false, "a directory holding <model>.wmm"),

	/* [mount] */
	K_CUSTOM("mount", "axis_remap", engine.mount, parse_axis_remap,
		 "three signed axes naming the sensor axis for body x, y, z, e.g. \"x, y, z\" or \"-y, x, z\""),
	K_CUSTOM("mount", "boresight_rpy_deg", engine.mount, parse_boresight_rpy,
		 "three numbers roll, pitch, yaw in degrees, each from -180 to 180"),
	K_CUSTOM("mount", "boresight_quaternion", engine.mount, parse_boresight_quaternion,
		 "four numbers w, x, y, z of a unit quaternion"),

	/* [filter] */
	K_DOUBLE("filter", "accel_lowpass_hz", engine.accel_lowpass_hz, 0, 100),
	K_DOUBLE("filter", "heading_smoothing_s", engine.heading_smoothing_s, 0, 60),

	/* [gates] */
	K_BOOL("gates", "field_enabled", engine.gates.field_enabled),
	K_DOUBLE("gates", "field_tolerance_pct", engine.gates.field_tolerance_pct, 0.1, 100),
	K_BOOL("gates", "dip_enabled", engine.gates.dip_enabled),
	K_DOUBLE("gates", "dip_tolerance_deg", engine.gates.dip_tolerance_deg, 0.1, 90),
	K_BOOL("gates", "gravity_enabled", engine.gates.gravity_enabled),
	K_DOUBLE("gates", "gravity_tolerance_mps2", engine.gates.gravity_tolerance_mps2, 0.01, 20),
	K_BOOL("gates", "rate_enabled", engine.gates.rate_enabled),
	K_DOUBLE("gates", "max_turn_rate_dps", engine.gates.max_turn_rate_dps, 1, 3600),
	K_DOUBLE("gates", "rate_allowance_deg", engine.gates.rate_allowance_deg, 0, 90),
	K_DOUBLE("gates", "jump_hold_s", engine.gates.jump_hold_s, 0, 60),
	K_DOUBLE("gates", "step_hold_s", engine.gates.step_hold_s, 0, 600),
	K_DOUBLE("gates", "holdoff_s", engine.gates.holdoff_s, 0, 60),
	K_DOUBLE("gates", "holdoff_floor_s", engine.gates.holdoff_floor_s, 0, 60),
	K_DOUBLE("gates", "holdoff_ratio", engine.gates.holdoff_ratio, 0, 100),
	K_DOUBLE("gates", "noise_sigmas", engine.gates.noise_sigmas, 0, 20),
	K_DOUBLE("gates", "noise_max_factor", engine.gates.noise_max_factor, 0, 100),
	K_BOOL("gates", "local_enabled", engine.gates.local_enabled),
	K_DOUBLE("gates", "local_field_tolerance_pct", engine.gates.local_field_tolerance_pct, 0.1, 100),
	K_DOUBLE("gates", "local_dip_tolerance_deg", engine.gates.local_dip_tolerance_deg, 0.1, 90),
	K_DOUBLE("gates", "local_time_constant_s", engine.gates.local_time_constant_s, 1, 3600),
	K_DOUBLE("gates", "shift_sigmas", engine.gates.shift_sigmas, 0, 20),
	K_DOUBLE("gates", "warmup_heading_tolerance_deg", engine.gates.warmup_heading_tolerance_deg, 0, 90),
	K_BOOL("gates", "tilt_enabled", engine.gates.tilt_enabled),
	K_DOUBLE("gates", "tilt_heading_tolerance_deg", engine.gates.tilt_heading_tolerance_deg, 0.1, 90),
	K_DOUBLE("gates", "tilt_time_constant_s", engine.gates.tilt_time_constant_s, 0.1, 600),

	/* [calibration] */
	K_STRING("calibration", "file", calibration.file, true, "a path"),
	K_DOUBLE("calibration", "max_residual_pct", calibration.max_residual_pct, 0.1, 50),
	K_BOOL("calibration", "require", engine.require_calibration),

	/* [tracking] */
	K_CUSTOM("tracking", "hard_iron", tracking.hard_iron, parse_hard_iron, "auto, on or off"),
	K_DOUBLE("tracking", "hard_iron_min_coverage_deg", engine.hard_iron.min_coverage_deg, 90, 360),
	K_DOUBLE("tracking", "hard_iron_hold_max_s", engine.hard_iron.hold_max_s, 0, 600),
	K_DOUBLE("tracking", "hard_iron_save_interval_s", tracking.hard_iron_save_interval_s, 0, 86400),

	/* [lcm] */
	K_STRING("lcm", "url", lcm.url, true, "an LCM provider URL such as udpm://239.255.76.67:7667?ttl=0"),
	K_STRING("lcm", "channel", lcm.channel, true, "a channel name"),
	K_STRING("lcm", "raw_channel", lcm.raw_channel, false, "a channel name, or empty for none"),

	/* [motion] */
	K_STRING("motion", "channel", motion.channel, false, "a channel name, or empty for none"),
	K_STRING("motion", "url", motion.url, false, "an LCM provider URL, or empty for [lcm] url"),
	K_DOUBLE("motion", "max_age_s", engine.motion_max_age_s, 0.01, 5),
	K_DOUBLE("motion", "accel_window_s", engine.motion_accel_window_s, 0, 1),
	K_BOOL("motion", "yaw_gate", engine.yaw_gate.enabled),
	K_DOUBLE("motion", "yaw_rate_error_dps", engine.yaw_gate.yaw_rate_error_dps, 0, 90),
	K_DOUBLE("motion", "yaw_scale_error_pct", engine.yaw_gate.yaw_scale_error_pct, 0, 100),
	K_DOUBLE("motion", "yaw_hold_s", engine.yaw_gate.hold_s, 0.1, 60),

	/* [socket] */
	K_STRING("socket", "path", socket.path, true, "an absolute path"),
	K_STRING("socket", "group", socket.group, false, "a group name, or empty"),
	{ .section = "socket", .name = "mode", .type = CONFIG_TYPE_OCTAL, .offset = OFF(socket.mode),
	  .min = 0, .max = 0777 },
	K_STRING("socket", "admin_group", socket.admin_group, false, "a group name, or empty"),
	K_INT("socket", "max_clients", socket.max_clients, 1, 1024),
	K_INT("socket", "max_line_bytes", socket.max_line_bytes, 256, 65536),
	K_DOUBLE("socket", "idle_timeout_s", socket.idle_timeout_s, 0, 86400),
	K_INT("socket", "max_clients_per_uid", socket.max_clients_per_uid, 0, 1024),
	K_INT("socket", "reserved_clients", socket.reserved_clients, 0, 1023),

	/* [disruptors]: besides its free `name = line` keys (config.c) */
	K_BOOL("disruptors", "learn", engine.disruptors.learn),

	/* [log] */
	K_CUSTOM("log", "level", log_level, parse_log_level, "error, warning, info or debug"),
};

/* [disruptors] has one fixed key (learn); its other names are lines, which config.c handles. */
static const char *const section_names[] = {
	"sensor", "sim", "location", "mount", "filter", "gates", "calibration", "tracking", "lcm", "motion",
	"socket",
	"disruptors", "log", NULL,
};

_Static_assert(sizeof(((struct headingd_config *)0)->sim.soft_iron) == 9 * sizeof(double),
	       "soft_iron is 9 doubles, row-major");

size_t config_key_count(void)
{
	return ARRAY_LEN(keys);
}

const struct config_key *config_key_at(size_t index)
{
	return index < ARRAY_LEN(keys) ? &keys[index] : NULL;
}

const struct config_key *config_key_find(const char *section, const char *name)
{
	for (size_t i = 0; i < ARRAY_LEN(keys); i++)
		if (!strcmp(keys[i].section, section) && !strcmp(keys[i].name, name))
			return &keys[i];
	return NULL;
}

const char *const *config_section_names(void)
{
	return section_names;
}

void config_key_describe(const struct config_key *key, char *buf, size_t len)
{
	size_t used = 0;

	switch (key->type) {
	case CONFIG_TYPE_BOOL:
		snprintf(buf, len, "true or false (also yes/no, on/off, 1/0)");
		return;
	case CONFIG_TYPE_UINT64:
		snprintf(buf, len, "an integer from 0 to 18446744073709551615");
		return;
	case CONFIG_TYPE_OCTAL:
		snprintf(buf, len, "an octal mode from %04o to %04o", (unsigned)key->min, (unsigned)key->max);
		return;
	case CONFIG_TYPE_DOUBLES:
		snprintf(buf, len, "%zu numbers separated by commas, each from %g to %g", key->size, key->min,
			 key->max);
		return;
	case CONFIG_TYPE_STRING:
	case CONFIG_TYPE_CUSTOM:
		snprintf(buf, len, "%s", key->valid ? key->valid : "text");
		return;
	case CONFIG_TYPE_INT:
	case CONFIG_TYPE_DOUBLE:
		break;
	}
	if (key->choices) {
		used = (size_t)snprintf(buf, len, "one of");
		for (size_t i = 0; i < key->choice_count && used < len; i++)
			used += (size_t)snprintf(buf + used, len - used, "%s %g", i ? "," : "", key->choices[i]);
		return;
	}
	snprintf(buf, len, "%s from %g to %g", key->type == CONFIG_TYPE_INT ? "an integer" : "a number", key->min,
		 key->max);
}

/* --- parsing a value by its row --- */

static bool parse_bool(const char *v, bool *out)
{
	static const char *const yes[] = { "true", "yes", "on", "1" };
	static const char *const no[] = { "false", "no", "off", "0" };
	for (size_t i = 0; i < 4; i++) {
		if (!strcasecmp(v, yes[i])) {
			*out = true;
			return true;
		}
		if (!strcasecmp(v, no[i])) {
			*out = false;
			return true;
		}
	}
	return false;
}

static bool in_choices(const struct config_key *key, double v)
{
	for (size_t i = 0; i < key->choice_count; i++)
		if (fabs(v - key->choices[i]) <= 1e-9 * fmax(1.0, fabs(v)))
			return true;
	return false;
}

static bool number_ok(const struct config_key *key, double v)
{
	return key->choices ? in_choices(key, v) : (v >= key->min && v <= key->max);
}

/* Parse value for key into dst (its place in struct headingd_config). */
static int parse_value(const struct config_key *key, const char *value, void *dst, char *why, size_t why_len)
{
	char *end;

	if (value[0] == '\0' && key->type != CONFIG_TYPE_STRING && key->type != CONFIG_TYPE_CUSTOM) {
		snprintf(why, why_len, "the value is empty");
		return -EINVAL;
	}
	switch (key->type) {
	case CONFIG_TYPE_BOOL:
		if (!parse_bool(value, dst)) {
			snprintf(why, why_len, "'%s' is not a boolean", value);
			return -EINVAL;
		}
		return 0;
	case CONFIG_TYPE_INT: {
		errno = 0;
		long v = strtol(value, &end, 10);
		if (*end != '\0' || errno == ERANGE) {
			snprintf(why, why_len, "'%s' is not an integer", value);
			return -EINVAL;
		}
		if (!number_ok(key, (double)v)) {
			snprintf(why, why_len, "%ld is out of range", v);
			return -EINVAL;
		}
		*(int *)dst = (int)v;
		return 0;
	}
	case CONFIG_TYPE_OCTAL: {
		if (strspn(value, "01234567") != strlen(value)) {
			snprintf(why, why_len, "'%s' is not an octal number", value);
			return -EINVAL;
		}
		unsigned long v = strtoul(value, &end, 8);
		if ((double)v < key->min || (double)v > key->max || strlen(value) > 6) {
			snprintf(why, why_len, "%s is out of range", value);
			return -EINVAL;
		}
		*(unsigned *)dst = (unsigned)v;
		return 0;
	}
	case CONFIG_TYPE_UINT64: {
		errno = 0;
		unsigned long long v = strtoull(value, &end, 10);
		if (*end != '\0' || errno == ERANGE || strchr(value, '-')) {
			snprintf(why, why_len, "'%s' is not an integer from 0 to 2^64-1", value);
			return -EINVAL;
		}
		*(uint64_t *)dst = (uint64_t)v;
		return 0;
	}
	case CONFIG_TYPE_DOUBLE: {
		double v;
		if (parse_numbers(value, &v, 1, why, why_len) < 0) {
			snprintf(why, why_len, "'%s' is not a number", value);
			return -EINVAL;
		}
		if (!number_ok(key, v)) {
			snprintf(why, why_len, "%g is out of range", v);
			return -EINVAL;
		}
		*(double *)dst = v;
		return 0;
	}
	case CONFIG_TYPE_DOUBLES: {
		double v[16];
		if (key->size > 16 || parse_numbers(value, v, key->size, why, why_len) < 0)
			return -EINVAL;
		for (size_t i = 0; i < key->size; i++)
			if (!number_ok(key, v[i])) {
				snprintf(why, why_len, "number %zu (%g) is out of range", i + 1, v[i]);
				return -EINVAL;
			}
		memcpy(dst, v, key->size * sizeof(double));
		return 0;
	}
	case CONFIG_TYPE_STRING: {
		size_t n = strlen(value);
		if (key->nonempty && n == 0) {
			snprintf(why, why_len, "the value is empty");
			return -EINVAL;
		}
		if (n >= key->size) {
			snprintf(why, why_len, "longer than %zu characters", key->size - 1);
			return -EINVAL;
		}
		memcpy(dst, value, n + 1);
		return 0;
	}
	case CONFIG_TYPE_CUSTOM:
		return key->parse(key, value, dst, why, why_len);
	}
	snprintf(why, why_len, "unsupported key type");
	return -EINVAL;
}

int config_key_parse(const struct config_key *key, const char *value, struct headingd_config *cfg, char *why,
		     size_t why_len)
{
	return parse_value(key, value, (char *)cfg + key->offset, why, why_len);
}
