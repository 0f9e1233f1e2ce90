/* config_settings: struct headingd_config's documented defaults and the two setting types
 * the configuration names in words (the sensor part, a GPIO line). */
#include "headingd/config/config_settings.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "headingd/sensor/stuck_detector.h"

#define ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

void config_defaults(struct headingd_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	snprintf(cfg->source, sizeof(cfg->source), "(defaults)");

	snprintf(cfg->sensor.bus, sizeof(cfg->sensor.bus), "/dev/i2c-1");
	cfg->sensor.part = CONFIG_SENSOR_PART_AUTO;
	cfg->sensor.rate_hz = 50.0;
	cfg->sensor.accel_odr_hz = 100.0;
	cfg->sensor.accel_range_g = 2;
	cfg->sensor.mag_odr_hz = 0.0;
	/* 1.9 G rather than the chip's 1.3 G reset value: Earth's field (<= 0.65 G) plus a
	 * robot's hard iron (easily 0.5 G) would clip at 1.3 G. */
	cfg->sensor.mag_range_gauss = 1.9;
	cfg->sensor.mag_offset_cancellation = false;
	cfg->sensor.verify_interval_s = 5.0;
	cfg->sensor.stuck_readings = STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL;

	sim_params_defaults(&cfg->sim);

	snprintf(cfg->location.model, sizeof(cfg->location.model), "wmm2025");

	heading_engine_config_defaults(&cfg->engine);

	snprintf(cfg->calibration.file, sizeof(cfg->calibration.file), "/var/lib/headingd/calibration.json");
	cfg->calibration.max_residual_pct = 3.0;

	cfg->tracking.hard_iron = CONFIG_HARD_IRON_AUTO;
	cfg->tracking.hard_iron_save_interval_s = 600.0;

	snprintf(cfg->lcm.url, sizeof(cfg->lcm.url), "udpm://239.255.76.67:7667?ttl=0");
	snprintf(cfg->lcm.channel, sizeof(cfg->lcm.channel), "HEADING");
	/* Raw samples are for logging: off unless asked for (each costs a second message). */
	cfg->lcm.raw_channel[0] = '\0';
	/* Odometry is the robot's to send: nothing is subscribed unless a channel is named. */
	cfg->motion.channel[0] = '\0';
	cfg->motion.url[0] = '\0';

	snprintf(cfg->socket.path, sizeof(cfg->socket.path), "/run/headingd/headingd.sock");
	cfg->socket.mode = 0660;
	cfg->socket.max_clients = 16;
	cfg->socket.max_line_bytes = 4096;
	cfg->socket.idle_timeout_s = 60.0;
	cfg->socket.max_clients_per_uid = 8;
	cfg->socket.reserved_clients = 2;

	cfg->log_level = LOG_LEVEL_INFO;
}

static const char *const hard_iron_names[] = { "auto", "on", "off" };

const char *config_hard_iron_name(enum config_hard_iron mode)
{
	return (unsigned)mode < sizeof(hard_iron_names) / sizeof(hard_iron_names[0]) ? hard_iron_names[mode] : "?";
}

int config_hard_iron_parse(const char *text, enum config_hard_iron *out)
{
	for (unsigned i = 0; i < sizeof(hard_iron_names) / sizeof(hard_iron_names[0]); i++)
		if (strcasecmp(text, hard_iron_names[i]) == 0) {
			*out = (enum config_hard_iron)i;
			return 0;
		}
	return -EINVAL;
}

bool config_hard_iron_enabled(enum config_hard_iron mode, const char *method)
{
	if (!method)
		return false;
	if (mode == CONFIG_HARD_IRON_ON)
		return true;
	return mode == CONFIG_HARD_IRON_AUTO && strcmp(method, "planar") == 0;
}

void config_hard_iron_apply(enum config_hard_iron mode, const char *method, struct heading_engine_config *engine)
{
	engine->hard_iron.enabled = config_hard_iron_enabled(mode, method);
}

static const char *const sensor_part_names[] = { "auto", "lsm303dlhc", "lsm303agr" };

const char *config_sensor_part_name(enum config_sensor_part part)
{
	return (unsigned)part < ARRAY_LEN(sensor_part_names) ? sensor_part_names[part] : "?";
}

int config_sensor_part_parse(const char *text, enum config_sensor_part *out)
{
	for (size_t i = 0; i < ARRAY_LEN(sensor_part_names); i++)
		if (!strcasecmp(text, sensor_part_names[i])) {
			*out = (enum config_sensor_part)i;
			return 0;
		}
	return -EINVAL;
}

int config_gpio_line_parse(const char *text, struct config_gpio_line *out, struct error_info *err)
{
	struct config_gpio_line line = { .configured = true };
	int rc = gpio_line_spec_parse(text, &line.spec, err);

	if (rc < 0)
		return rc;
	*out = line;
	return 0;
}
