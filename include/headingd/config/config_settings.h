/* config_settings: what the configuration file sets, as one struct headingd_config, and
 * its documented defaults. The loader (config.h) fills it; the key table (config_keys.h)
 * says where each key lands in it. Kept apart from both so that the table need not know the
 * loader, nor the loader be needed to name a setting.
 *
 * Sections: [sensor] [sim] [location] [mount] [filter] [gates] [calibration] [lcm] [socket]
 * [disruptors] [log]; config/headingd.conf documents every key. [disruptors] holds one
 * `name = line-spec` per disruptor (names are free; specs as for drdy_line, below).
 * [location] is all-or-nothing: latitude_deg and longitude_deg together (height_m optional,
 * 0 m), absent section = no location. */
#ifndef HEADINGD_CONFIG_SETTINGS_H
#define HEADINGD_CONFIG_SETTINGS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/sensor/gpio_lines.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/base/log.h"
#include "headingd/sim/sim_world.h"

#define CONFIG_PATH_MAX 256
#define CONFIG_NAME_MAX 64
#define CONFIG_URL_MAX 256
#define CONFIG_DISRUPTORS_MAX 8

enum config_sensor_part {
	CONFIG_SENSOR_PART_AUTO,
	CONFIG_SENSOR_PART_LSM303DLHC,
	CONFIG_SENSOR_PART_LSM303AGR,
};

/* A GPIO line, by name ("GPIO27") or by chip and offset ("gpiochip0:17"), with an optional
 * polarity suffix (":active-high", the default, or ":active-low"): gpio_lines' own spec, so
 * the config accepts exactly what the GPIO module can open. */
struct config_gpio_line {
	bool configured;
	struct gpio_line_spec spec;
};

struct config_disruptor {
	char name[CONFIG_NAME_MAX];   /* the key: how the disruptor is named in logs and status */
	struct config_gpio_line line;
};

struct config_sensor {
	char bus[CONFIG_PATH_MAX];    /* "/dev/i2c-1", or "sim" */
	bool sim;                     /* bus == "sim": use the [sim] simulator */
	enum config_sensor_part part;
	double rate_hz;               /* poll rate of the timerfd */
	double accel_odr_hz;          /* 1, 10, 25, 50, 100, 200, 400, 1344 */
	int accel_range_g;            /* 2, 4, 8, 16 */
	double mag_odr_hz;            /* 0 = the part's default (DLHC 75, AGR 100; lsm303.h) */
	double mag_range_gauss;       /* DLHC gain: 1.3, 1.9, 2.5, 4.0, 4.7, 5.6, 8.1 (AGR: fixed 50) */
	bool mag_offset_cancellation; /* AGR only */
	struct config_gpio_line drdy; /* data-ready line; not configured = poll on the timer */
	double verify_interval_s;     /* read back control registers this often; 0 = never */
	int stuck_readings;           /* identical new mag readings in a row that mean frozen outputs; 0 = off */
};

struct config_location {
	bool has_location;
	double latitude_deg, longitude_deg, height_m;
	char model[CONFIG_NAME_MAX];       /* "wmm2025" */
	char model_dir[CONFIG_PATH_MAX];   /* "" = geomag's search order */
};

struct config_calibration {
	char file[CONFIG_PATH_MAX];
	double max_residual_pct;      /* a fit with a larger residual RMS is rejected */
	/* `require` lands in engine.require_calibration */
};

/* [tracking] hard_iron (engine/hard_iron_tracker.h): auto = on after a planar calibration
 * (a ground robot that only yaws: what bench_hard_iron measured), off after any other. */
enum config_hard_iron {
	CONFIG_HARD_IRON_AUTO,
	CONFIG_HARD_IRON_ON,
	CONFIG_HARD_IRON_OFF,
};

struct config_tracking {
	enum config_hard_iron hard_iron;
	double hard_iron_save_interval_s;  /* an accepted change is saved at most this often; 0 = never */
	/* min_coverage_deg and hold_max_s land in engine.hard_iron */
};

struct config_lcm {
	char url[CONFIG_URL_MAX];
	int url_line;                        /* where the file set url (0 = default): its checker,
	                                      * publish's lcm_url_check, is not the config's to
	                                      * call (see daemon_lcm_urls.h) */
	char channel[CONFIG_NAME_MAX];
	char raw_channel[CONFIG_NAME_MAX];   /* "" = raw samples not published */
};

struct config_motion {
	char channel[CONFIG_NAME_MAX];       /* "" = no odometry taken */
	char url[CONFIG_URL_MAX];            /* "" = [lcm] url */
	int url_line;                        /* as config_lcm's */
	/* max_age_s lands in engine.motion_max_age_s */
};

struct config_socket {
	char path[108];               /* sun_path size */
	char group[CONFIG_NAME_MAX];  /* "" = the daemon's primary group */
	unsigned mode;                /* permission bits, e.g. 0660 */
	char admin_group[CONFIG_NAME_MAX]; /* "" = only root and the daemon's user may change state */
	int max_clients;
	int max_line_bytes;
	double idle_timeout_s;        /* close connections neither watching nor asking; 0 = never */
	int max_clients_per_uid;      /* per user (root, the daemon's user, admin_group excepted); 0 = no limit */
	int reserved_clients;         /* of max_clients, kept for root, the daemon's user and admin_group */
};

struct headingd_config {
	char source[CONFIG_PATH_MAX]; /* where it was loaded from ("(defaults)" otherwise) */
	struct config_sensor sensor;
	struct sim_params sim;
	bool sim_earth_field_set;     /* [sim] earth_field_ut given: do not replace it with WMM */
	struct config_location location;
	struct heading_engine_config engine;   /* [mount], [filter], [gates], [calibration] require */
	struct config_calibration calibration;
	struct config_tracking tracking;
	struct config_lcm lcm;
	struct config_motion motion;
	struct config_socket socket;
	size_t disruptor_count;
	struct config_disruptor disruptors[CONFIG_DISRUPTORS_MAX];
	enum log_level log_level;
};

/* Everything at its documented default; no location; sensor bus /dev/i2c-1. */
void config_defaults(struct headingd_config *cfg);

/* Parse a GPIO line spec ("GPIO27", "gpiochip0:17", "...:active-low") with
 * gpio_line_spec_parse. 0 or -EINVAL with err saying what is valid. */
int config_gpio_line_parse(const char *text, struct config_gpio_line *out, struct error_info *err);

/* "auto", "on", "off" ("?" for anything else); parse: any case, 0 or -EINVAL. */
const char *config_hard_iron_name(enum config_hard_iron mode);
int config_hard_iron_parse(const char *text, enum config_hard_iron *out);
/* Whether [tracking] hard_iron = mode tracks after a calibration fitted with method (its
 * calib_file_meta method; NULL: no calibration loaded, and nothing to track a change of). */
bool config_hard_iron_enabled(enum config_hard_iron mode, const char *method);
/* The policy the daemon and `headingd replay` share: engine->hard_iron.enabled set by
 * config_hard_iron_enabled(mode, method), the rest of engine untouched. */
void config_hard_iron_apply(enum config_hard_iron mode, const char *method, struct heading_engine_config *engine);

/* "auto", "lsm303dlhc", "lsm303agr" ("?" for anything else). */
const char *config_sensor_part_name(enum config_sensor_part part);
/* The part named by text (any case); -EINVAL when it names none. */
int config_sensor_part_parse(const char *text, enum config_sensor_part *out);

#endif
