/* test_config: the INI loader against the key table, hand-written configs with known
 * contents and errors, and the shipped config/headingd.conf and config/sim.conf. */
#include <errno.h>
#include <stdint.h>
#include <regex.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "headingd/config/config.h"

/* A valid value different from the default for every key of the table. Keeping this list
 * complete is itself checked: a key added to the table without a test value fails. */
static const struct {
	const char *section, *name, *value;
} test_values[] = {
	{ "sensor", "bus", "/dev/i2c-3" },
	{ "sensor", "part", "lsm303agr" },
	{ "sensor", "rate_hz", "100" },
	{ "sensor", "accel_odr_hz", "400" },
	{ "sensor", "accel_range_g", "4" },
	{ "sensor", "mag_odr_hz", "100" },
	{ "sensor", "mag_range_gauss", "4.0" },
	{ "sensor", "mag_offset_cancellation", "yes" },
	{ "sensor", "drdy_line", "gpiochip0:4:active-low" },
	{ "sensor", "verify_interval_s", "0" },
	{ "sensor", "stuck_readings", "0" },
	{ "sim", "part", "lsm303agr" },
	{ "sim", "motion", "tumble" },
	{ "sim", "seed", "18446744073709551615" },
	{ "sim", "heading_deg", "123.5" },
	{ "sim", "pitch_deg", "-12" },
	{ "sim", "roll_deg", "7" },
	{ "sim", "spin_rate_dps", "-45" },
	{ "sim", "tumble_rate_dps", "45" },
	{ "sim", "drive_tilt_deg", "10" },
	{ "sim", "drive_time_scale", "2.5" },
	{ "sim", "hard_iron_ut", "10, -20.5, 30" },
	{ "sim", "hard_iron_step_ut", "3, -4, 0" },
	{ "sim", "hard_iron_step_at_s", "40" },
	{ "sim", "soft_iron", "1.1 0.1 0  0.1 0.9 0  0 0 1" },
	{ "sim", "misalignment_deg", "0.5,0,-0.5" },
	{ "sim", "noise_ut", "0" },
	{ "sim", "accel_noise_mps2", "0.5" },
	{ "sim", "linear_accel_mps2", "1" },
	{ "sim", "vibration_mps2", "2" },
	{ "sim", "disruptor_ut", "0, 30, 0" },
	{ "sim", "disruptor_period_s", "10" },
	{ "sim", "disruptor_duty", "0.25" },
	{ "sim", "temperature_c", "40" },
	{ "sim", "agr_zero_offset_ut", "6, -6, 3" },
	{ "sim", "agr_uncomp_tempco_ut_per_c", "0.1" },
	{ "sim", "fault", "nack" },
	{ "sim", "fault_start_s", "5" },
	{ "sim", "fault_duration_s", "2" },
	{ "sim", "fault_period_s", "10" },
	{ "sim", "fault_after_transfers", "7" },
	{ "sim", "earth_field_ut", "18, -2, 50" },
	{ "location", "latitude_deg", "42.7654" },
	{ "location", "longitude_deg", "-71.4676" },
	{ "location", "height_m", "100" },
	{ "location", "model", "wmm2020" },
	{ "location", "model_dir", "/opt/magnetic" },
	{ "mount", "axis_remap", "-y, x, z" },
	{ "mount", "boresight_rpy_deg", "0, 0, 90" },
	{ "mount", "boresight_quaternion", "0.7071067811865476, 0, 0, 0.7071067811865476" },
	{ "filter", "accel_lowpass_hz", "2" },
	{ "filter", "heading_smoothing_s", "0.5" },
	{ "gates", "field_enabled", "false" },
	{ "gates", "field_tolerance_pct", "10" },
	{ "gates", "dip_enabled", "off" },
	{ "gates", "dip_tolerance_deg", "3" },
	{ "gates", "gravity_enabled", "0" },
	{ "gates", "gravity_tolerance_mps2", "1" },
	{ "gates", "rate_enabled", "No" },
	{ "gates", "max_turn_rate_dps", "90" },
	{ "gates", "rate_allowance_deg", "2" },
	{ "gates", "holdoff_s", "1" },
	{ "gates", "holdoff_floor_s", "0.2" },
	{ "gates", "holdoff_ratio", "3" },
	{ "gates", "noise_sigmas", "4" },
	{ "gates", "noise_max_factor", "3" },
	{ "gates", "local_enabled", "false" },
	{ "gates", "local_field_tolerance_pct", "3" },
	{ "gates", "local_dip_tolerance_deg", "1.5" },
	{ "gates", "local_time_constant_s", "60" },
	{ "gates", "shift_sigmas", "6" },
	{ "gates", "jump_hold_s", "2" },
	{ "gates", "step_hold_s", "3" },
	{ "gates", "warmup_heading_tolerance_deg", "8" },
	{ "gates", "tilt_enabled", "true" },
	{ "gates", "tilt_heading_tolerance_deg", "1.5" },
	{ "gates", "tilt_time_constant_s", "3" },
	{ "calibration", "file", "/tmp/cal.json" },
	{ "calibration", "max_residual_pct", "1.5" },
	{ "calibration", "require", "true" },
	{ "tracking", "hard_iron", "off" },
	{ "tracking", "hard_iron_min_coverage_deg", "240" },
	{ "tracking", "hard_iron_hold_max_s", "20" },
	{ "tracking", "hard_iron_save_interval_s", "0" },
	{ "lcm", "url", "memq://" },
	{ "lcm", "channel", "HDG" },
	{ "lcm", "raw_channel", "HEADING_RAW" },
	{ "motion", "channel", "MOTION" },
	{ "motion", "url", "udpm://239.255.76.67:7668?ttl=0" },
	{ "motion", "max_age_s", "0.5" },
	{ "motion", "accel_window_s", "0.2" },
	{ "motion", "yaw_gate", "false" },
	{ "motion", "yaw_rate_error_dps", "2.5" },
	{ "motion", "yaw_scale_error_pct", "8" },
	{ "motion", "yaw_hold_s", "5" },
	{ "socket", "path", "/tmp/h.sock" },
	{ "socket", "group", "robot" },
	{ "socket", "mode", "0640" },
	{ "socket", "admin_group", "wheel" },
	{ "socket", "max_clients", "4" },
	{ "socket", "max_line_bytes", "1024" },
	{ "socket", "idle_timeout_s", "30" },
	{ "socket", "max_clients_per_uid", "3" },
	{ "socket", "reserved_clients", "1" },
	{ "disruptors", "learn", "off" },
	{ "log", "level", "debug" },
};
#define TEST_VALUE_COUNT (sizeof(test_values) / sizeof(test_values[0]))

static int load(const char *text, struct headingd_config *cfg, struct error_info *err)
{
	return config_load_string(text, "x.conf", cfg, err);
}

static void expect_error(const char *text, const char *fragment)
{
	struct headingd_config cfg;
	struct error_info err;
	int rc = load(text, &cfg, &err);
	CHECK_MSG(rc == -EINVAL, "rc %d for:\n%s", rc, text);
	CHECK_MSG(strstr(err.text, fragment) != NULL, "message '%s' lacks '%s'", err.text, fragment);
}

static void test_defaults(void)
{
	struct headingd_config cfg;
	struct heading_engine_config engine;
	struct sim_params sim;

	config_defaults(&cfg);
	heading_engine_config_defaults(&engine);
	sim_params_defaults(&sim);
	CHECK(!strcmp(cfg.sensor.bus, "/dev/i2c-1"));
	CHECK(!cfg.sensor.sim);
	CHECK_INT_EQ(cfg.sensor.part, CONFIG_SENSOR_PART_AUTO);
	CHECK_NEAR(cfg.sensor.rate_hz, 50, 0);
	CHECK(!cfg.sensor.drdy.configured);
	CHECK(!cfg.location.has_location);
	CHECK(!strcmp(cfg.location.model, "wmm2025"));
	CHECK(!strcmp(cfg.lcm.url, "udpm://239.255.76.67:7667?ttl=0"));
	CHECK(!strcmp(cfg.lcm.channel, "HEADING"));
	CHECK(!strcmp(cfg.lcm.raw_channel, ""));
	CHECK(!strcmp(cfg.socket.path, "/run/headingd/headingd.sock"));
	CHECK_INT_EQ(cfg.socket.mode, 0660);
	CHECK_INT_EQ(cfg.socket.max_clients, 16);
	CHECK_INT_EQ(cfg.socket.max_line_bytes, 4096);
	CHECK_NEAR(cfg.socket.idle_timeout_s, 60, 0);
	CHECK_INT_EQ(cfg.socket.max_clients_per_uid, 8);
	CHECK_INT_EQ(cfg.socket.reserved_clients, 2);
	CHECK(!strcmp(cfg.calibration.file, "/var/lib/headingd/calibration.json"));
	CHECK_INT_EQ(cfg.tracking.hard_iron, CONFIG_HARD_IRON_AUTO);
	CHECK_NEAR(cfg.tracking.hard_iron_save_interval_s, 600.0, 0.0);
	/* auto: on after a planar calibration only */
	CHECK(config_hard_iron_enabled(CONFIG_HARD_IRON_AUTO, "planar"));
	CHECK(!config_hard_iron_enabled(CONFIG_HARD_IRON_AUTO, "ellipsoid"));
	CHECK(config_hard_iron_enabled(CONFIG_HARD_IRON_ON, "ellipsoid"));
	CHECK(!config_hard_iron_enabled(CONFIG_HARD_IRON_OFF, "planar"));
	/* no calibration: nothing to track a change of, whatever the mode */
	CHECK(!config_hard_iron_enabled(CONFIG_HARD_IRON_ON, NULL));
	CHECK(!config_hard_iron_enabled(CONFIG_HARD_IRON_AUTO, NULL));
	{
		struct heading_engine_config e = engine;

		config_hard_iron_apply(CONFIG_HARD_IRON_AUTO, "planar", &e);
		CHECK(e.hard_iron.enabled);
		config_hard_iron_apply(CONFIG_HARD_IRON_AUTO, "ellipsoid", &e);
		CHECK(!e.hard_iron.enabled);
	}
	CHECK_INT_EQ(cfg.disruptor_count, 0);
	CHECK_INT_EQ(cfg.log_level, LOG_LEVEL_INFO);
	/* engine and simulator defaults come from their modules */
	CHECK(memcmp(&cfg.engine, &engine, sizeof(engine)) == 0);
	CHECK(memcmp(&cfg.sim, &sim, sizeof(sim)) == 0);

	/* An empty file is the defaults. */
	struct headingd_config empty;
	struct error_info err;
	CHECK_INT_EQ(config_load_string("", "(defaults)", &empty, &err), 0);
	CHECK(memcmp(&empty, &cfg, sizeof(cfg)) == 0);
}

/* Every key parses a valid value, and that value changes the config (it lands somewhere). */
static void test_every_key(void)
{
	struct headingd_config defaults;
	config_defaults(&defaults);

	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);
		const char *value = NULL;
		for (size_t j = 0; j < TEST_VALUE_COUNT; j++)
			if (!strcmp(test_values[j].section, k->section) && !strcmp(test_values[j].name, k->name))
				value = test_values[j].value;
		CHECK_MSG(value != NULL, "no test value for [%s] %s", k->section, k->name);
		if (!value)
			continue;
		char text[512];
		/* location keys need their partner */
		snprintf(text, sizeof(text), "[%s]\n%s = %s\n%s", k->section, k->name, value,
			 !strcmp(k->section, "location") && strcmp(k->name, "latitude_deg")
				 ? (strcmp(k->name, "longitude_deg") ? "latitude_deg = 1\nlongitude_deg = 2\n"
								      : "latitude_deg = 1\n")
				 : !strcmp(k->section, "location") ? "longitude_deg = 2\n" : "");
		struct headingd_config cfg;
		struct error_info err;
		int rc = config_load_string(text, "(defaults)", &cfg, &err);
		CHECK_MSG(rc == 0, "[%s] %s = %s: %s", k->section, k->name, value, err.text);
		CHECK_MSG(memcmp(&cfg, &defaults, sizeof(cfg)) != 0, "[%s] %s = %s changed nothing", k->section,
			  k->name, value);
	}
	/* and no test value names a key the table lacks */
	for (size_t j = 0; j < TEST_VALUE_COUNT; j++)
		CHECK_MSG(config_key_find(test_values[j].section, test_values[j].name) != NULL, "[%s] %s not in table",
			  test_values[j].section, test_values[j].name);
}

static void test_values_land(void)
{
	const char *text = "# comment\n"
			   "; another\n"
			   "[sensor]\n"
			   "bus = sim\n"
			   "part = lsm303dlhc\n"
			   "rate_hz = 25.5\n"
			   "accel_range_g = 16\n"
			   "mag_odr_hz = 220\n"
			   "drdy_line = GPIO4\n"
			   "[sim]\n"
			   "motion = spin\n"
			   "seed = 42\n"
			   "soft_iron = 1, 2, 3, 4, 5, 0, 0, 0, 1\n"
			   "hard_iron_ut = 10 -20 30\n"
			   "fault = stuck\n"
			   "earth_field_ut = 1, 2, 3\n"
			   "[location]\n"
			   "latitude_deg = 42.5\n"
			   "longitude_deg = -71.25\n"
			   "[mount]\n"
			   "axis_remap = -y, x, z\n"
			   "boresight_rpy_deg = 0, 0, 90\n"
			   "[gates]\n"
			   "holdoff_s = 2 ; inline comment\n"
			   "[socket]\n"
			   "mode = 0640\n"
			   "[disruptors]\n"
			   "motor_left = gpiochip0:17:active-high\n"
			   "motor-right = GPIO27:active-low\n"
			   "[log]\n"
			   "level = warning\n";
	struct headingd_config cfg;
	struct error_info err;
	int rc = load(text, &cfg, &err);
	CHECK_MSG(rc == 0, "%s", err.text);
	CHECK(cfg.sensor.sim);
	CHECK(!strcmp(cfg.source, "x.conf"));
	CHECK_INT_EQ(cfg.sensor.part, CONFIG_SENSOR_PART_LSM303DLHC);
	CHECK_NEAR(cfg.sensor.rate_hz, 25.5, 0);
	CHECK_INT_EQ(cfg.sensor.accel_range_g, 16);
	CHECK_NEAR(cfg.sensor.mag_odr_hz, 220, 0);
	CHECK(cfg.sensor.drdy.configured && !strcmp(cfg.sensor.drdy.spec.name, "GPIO4") &&
	      cfg.sensor.drdy.spec.chip[0] == '\0' && !cfg.sensor.drdy.spec.active_low);
	CHECK_INT_EQ(cfg.sim.motion, SIM_MOTION_SPIN);
	CHECK_INT_EQ(cfg.sim.seed, 42);
	CHECK_NEAR(cfg.sim.soft_iron[0][1], 2, 0);
	CHECK_NEAR(cfg.sim.soft_iron[1][0], 4, 0);
	CHECK_NEAR(cfg.sim.soft_iron[1][1], 5, 0);
	CHECK_NEAR(cfg.sim.hard_iron_ut[1], -20, 0);
	CHECK_INT_EQ(cfg.sim.fault, SIM_FAULT_STUCK);
	CHECK(cfg.sim_earth_field_set);
	CHECK_NEAR(cfg.sim.earth_field_ned_ut[2], 3, 0);
	CHECK(cfg.location.has_location);
	CHECK_NEAR(cfg.location.latitude_deg, 42.5, 0);
	CHECK_NEAR(cfg.location.longitude_deg, -71.25, 0);
	CHECK_NEAR(cfg.location.height_m, 0, 0);
	/* remap "-y, x, z": body x = -sensor y, body y = sensor x */
	CHECK_INT_EQ(cfg.engine.mount.axis_source[0], 1);
	CHECK_INT_EQ(cfg.engine.mount.axis_sign[0], -1);
	CHECK_INT_EQ(cfg.engine.mount.axis_source[1], 0);
	CHECK_INT_EQ(cfg.engine.mount.axis_sign[1], 1);
	/* boresight yaw +90: a sensor turned clockwise, its x axis points to the body's right
	 * (-y in FLU): B * (1, 0, 0) = (0, -1, 0). */
	CHECK_NEAR(cfg.engine.mount.boresight[0][0], 0, 1e-12);
	CHECK_NEAR(cfg.engine.mount.boresight[1][0], -1, 1e-12);
	CHECK_NEAR(cfg.engine.mount.boresight[2][2], 1, 1e-12);
	CHECK_NEAR(cfg.engine.gates.holdoff_s, 2, 0);
	CHECK_INT_EQ(cfg.socket.mode, 0640);
	CHECK_INT_EQ(cfg.disruptor_count, 2);
	if (cfg.disruptor_count == 2) {
		CHECK(!strcmp(cfg.disruptors[0].name, "motor_left"));
		CHECK(!strcmp(cfg.disruptors[0].line.spec.chip, "gpiochip0"));
		CHECK_INT_EQ(cfg.disruptors[0].line.spec.offset, 17);
		CHECK(!cfg.disruptors[0].line.spec.active_low);
		CHECK(!strcmp(cfg.disruptors[1].name, "motor-right"));
		CHECK(!strcmp(cfg.disruptors[1].line.spec.name, "GPIO27"));
		CHECK(cfg.disruptors[1].line.spec.chip[0] == '\0');
		CHECK(cfg.disruptors[1].line.spec.active_low);
	}
	CHECK_INT_EQ(cfg.log_level, LOG_LEVEL_WARNING);

	/* Loading is a pure function of the text: the same text gives the same struct. */
	struct headingd_config again;
	CHECK_INT_EQ(load(text, &again, &err), 0);
	CHECK(memcmp(&cfg, &again, sizeof(cfg)) == 0);
}

static void test_errors(void)
{
	expect_error("[sensor]\nbus = sim\nrate = 50\n",
		     "x.conf:3: unknown key 'rate' in [sensor]; valid keys: bus, part, rate_hz");
	expect_error("[sensor]\n[sensors]\nbus = sim\n", "x.conf:2: unknown section [sensors]; valid sections:");
	expect_error("[bogus]\n", "x.conf:1: unknown section [bogus]");
	expect_error("[sensor]\nrate_hz = 1000\n",
		     "x.conf:2: [sensor] rate_hz = 1000: 1000 is out of range; valid: a number from 1 to 400");
	expect_error("[sensor]\nrate_hz = 0.5\n", "out of range");
	expect_error("[sensor]\nrate_hz = fast\n", "x.conf:2: [sensor] rate_hz = fast: 'fast' is not a number");
	expect_error("[sensor]\nrate_hz = nan\n", "is not a number");
	expect_error("[sensor]\nrate_hz =\n", "the value is empty");
	expect_error("\n[gates]\nfield_enabled = maybe\n",
		     "x.conf:3: [gates] field_enabled = maybe: 'maybe' is not a boolean; valid: true or false");
	expect_error("[sim]\nsoft_iron = 1, 0, 0, 0, 1, 0, 0, 0\n",
		     "x.conf:2: [sim] soft_iron = 1, 0, 0, 0, 1, 0, 0, 0: 8 numbers given, 9 needed; valid: 9 numbers");
	expect_error("[sim]\nsoft_iron = 1, 0, 0, 0, 1, 0, 0, 0, 1, 0\n", "10 numbers given, 9 needed");
	expect_error("[sim]\nhard_iron_ut = 1, x, 3\n", "'x' is not a number");
	expect_error("[sim]\nhard_iron_ut = 1, 2000, 3\n", "number 2 (2000) is out of range");
	expect_error("[sim]\nmotion = wobble\n",
		     "x.conf:2: [sim] motion = wobble: 'wobble' is not a motion; valid: static, spin, tumble or drive");
	expect_error("[sim]\nfault = fire\n", "'fire' is not a fault");
	expect_error("[sim]\nseed = -1\n", "is not an integer from 0");
	expect_error("[sensor]\nrate_hz = 10\nrate_hz = 20\n", "x.conf:3: [sensor] rate_hz given twice (first at line 2)");
	expect_error("[sensor]\nrate_hz = 10\n  part = auto\n", "indented line continues the previous key");
	expect_error("[sensor]\naccel_odr_hz = 30\n",
		     "x.conf:2: [sensor] accel_odr_hz = 30: 30 is out of range; valid: one of 1, 10, 25, 50, 100, 200, 400, 1344");
	expect_error("[sensor]\naccel_range_g = 3\n", "valid: one of 2, 4, 8, 16");
	expect_error("[sensor]\naccel_range_g = 2.5\n", "'2.5' is not an integer");
	expect_error("[sensor]\npart = lsm303agr\nmag_odr_hz = 75\n",
		     "x.conf:3: [sensor] mag_odr_hz = 75: the lsm303agr has no such rate; valid: 10, 20, 50, 100");
	expect_error("[sensor]\npart = lsm9ds1\n", "'lsm9ds1' is not a known part; valid: auto, lsm303dlhc or lsm303agr");
	expect_error("[sensor]\nbus = i2c-1\n", "x.conf:2: [sensor] bus = i2c-1: not a device path");
	expect_error("[sensor]\nbus =\n", "x.conf:2: [sensor] bus = : the value is empty");
	expect_error("[sensor]\ndrdy_line = gpiochip0:x\n", "x.conf:2: [sensor] drdy_line = gpiochip0:x: GPIO line 'gpiochip0:x': offset 'x' is not a line number");
	expect_error("[socket]\nmode = 0968\n", "x.conf:2: [socket] mode = 0968: '0968' is not an octal number");
	expect_error("[socket]\nmode = 01777\n", "out of range; valid: an octal mode from 0000 to 0777");
	expect_error("[socket]\nmax_clients = 0\n", "valid: an integer from 1 to 1024");
	expect_error("[socket]\npath = relative.sock\n", "must be an absolute path");
	expect_error("[socket]\nmax_clients = 2\nreserved_clients = 2\n",
		     "x.conf:3: [socket] reserved_clients = 2 leaves none of max_clients = 2 for the socket group");
	{
		struct headingd_config small;
		struct error_info small_err;

		/* the default reserve shrinks with max_clients: an old config still loads */
		CHECK_INT_EQ(load("[socket]\nmax_clients = 1\n", &small, &small_err), 0);
		CHECK_INT_EQ(small.socket.reserved_clients, 0);
		CHECK_INT_EQ(load("[socket]\nmax_clients = 2\n", &small, &small_err), 0);
		CHECK_INT_EQ(small.socket.reserved_clients, 1);
	}
	expect_error("[socket]\nidle_timeout_s = -1\n", "x.conf:2: [socket] idle_timeout_s = -1");
	expect_error("[socket]\nmax_clients_per_uid = -1\n", "x.conf:2: [socket] max_clients_per_uid = -1");
	expect_error("[log]\nlevel = loud\n", "'loud' is not a log level; valid: error, warning, info or debug");
	expect_error("[mount]\naxis_remap = x, x, z\n", "not three distinct signed axes");
	expect_error("[mount]\naxis_remap = -x, y, z\n", "no mirror");
	expect_error("[mount]\nboresight_rpy_deg = 1, 2\n", "2 numbers given, 3 needed");
	expect_error("[mount]\nboresight_quaternion = 2, 0, 0, 0\n", "the quaternion has norm 2, not 1");
	expect_error("[mount]\nboresight_rpy_deg = 0, 0, 1\nboresight_quaternion = 1, 0, 0, 0\n",
		     "x.conf:3: [mount] boresight_rpy_deg (line 2) and boresight_quaternion (line 3) both given");
	expect_error("[location]\nlatitude_deg = 42\n",
		     "x.conf:1: [location] needs both latitude_deg and longitude_deg (missing: longitude_deg)");
	expect_error("[location]\nheight_m = 10\n", "(missing: latitude_deg and longitude_deg)");
	expect_error("[location]\nlatitude_deg = 91\nlongitude_deg = 0\n", "valid: a number from -90 to 90");
	expect_error("rate_hz = 50\n", "x.conf:1: 'rate_hz' is outside any section");
	expect_error("[sensor]\nthis is not a key\n", "x.conf:2: not 'key = value', '[section]' or a comment");
	expect_error("[disruptors]\nmotor = \n", "x.conf:2: [disruptors] motor = : empty GPIO line");
	expect_error("[disruptors]\nlearn = GPIO1\n", "x.conf:2: [disruptors] learn = GPIO1: 'GPIO1' is not a boolean");
	expect_error("[disruptors]\nmotor = GPIO1\nmotor = GPIO2\n", "x.conf:3: [disruptors] motor given twice (first at line 2)");
	expect_error("[disruptors]\nmotor = gpiochip0:1:2:active-low\n", "unknown option '2'");
	expect_error("[disruptors]\na=GPIO1\nb=GPIO2\nc=GPIO3\nd=GPIO4\ne=GPIO5\nf=GPIO6\ng=GPIO7\nh=GPIO8\ni=GPIO9\n",
		     "x.conf:10: [disruptors] more than 8 disruptors");

	/* A line longer than inih's buffer is refused rather than split into two lines. */
	char long_text[600];
	snprintf(long_text, sizeof(long_text), "[lcm]\nurl = udpm://%0400d\n", 0);
	expect_error(long_text, "x.conf:2: line longer than");
	/* Strings longer than their buffer. */
	char long_name[256];
	snprintf(long_name, sizeof(long_name), "[lcm]\nchannel = %0100d\n", 0);
	expect_error(long_name, "longer than 63 characters");
}

static void test_gpio_parse(void)
{
	struct config_gpio_line line;
	struct error_info err;

	CHECK_INT_EQ(config_gpio_line_parse("gpiochip1:5", &line, &err), 0);
	CHECK(line.configured && !strcmp(line.spec.chip, "gpiochip1") && line.spec.offset == 5 && !line.spec.active_low);
	CHECK_INT_EQ(config_gpio_line_parse("DRDY:active-low", &line, &err), 0);
	CHECK(!strcmp(line.spec.name, "DRDY") && line.spec.chip[0] == '\0' && line.spec.active_low);
	CHECK_INT_EQ(config_gpio_line_parse("", &line, &err), -EINVAL);
	CHECK_INT_EQ(config_gpio_line_parse(":3", &line, &err), -EINVAL);
	CHECK_INT_EQ(config_gpio_line_parse("chip:-1", &line, &err), -EINVAL);
	CHECK_INT_EQ(config_gpio_line_parse("a b", &line, &err), -EINVAL);
	CHECK(strlen(err.text) > 0);
}

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "r");
	if (!f)
		return NULL;
	char *buf = calloc(1, 1 << 20);
	size_t n = fread(buf, 1, (1 << 20) - 1, f);
	buf[n] = '\0';
	fclose(f);
	return buf;
}

/* The shipped headingd.conf: loads as the defaults; its "#key = value" lines, uncommented,
 * also give exactly the defaults (so the documented defaults are the real ones); and it
 * mentions every key outside [sim]. */
static void test_shipped_headingd_conf(void)
{
	const char *path = HEADINGD_SOURCE_DIR "/config/headingd.conf";
	struct headingd_config cfg, defaults;
	struct error_info err;

	config_defaults(&defaults);
	int rc = config_load_file(path, &cfg, &err);
	CHECK_MSG(rc == 0, "%s", err.text);
	memset(cfg.source, 0, sizeof(cfg.source));
	snprintf(cfg.source, sizeof(cfg.source), "(defaults)");
	CHECK(memcmp(&cfg, &defaults, sizeof(cfg)) == 0);

	char *text = slurp(path);
	CHECK(text != NULL);
	if (!text)
		return;
	char *uncommented = calloc(1, strlen(text) + 1);
	regex_t re;
	CHECK_INT_EQ(regcomp(&re, "^#([a-z0-9_]+ =.*)$", REG_EXTENDED), 0);
	size_t used = 0, keys_uncommented = 0;
	for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
		regmatch_t m[2];
		if (regexec(&re, line, 2, m, 0) == 0) {
			used += (size_t)sprintf(uncommented + used, "%.*s\n", (int)(m[1].rm_eo - m[1].rm_so),
						line + m[1].rm_so);
			keys_uncommented++;
		} else if (line[0] == '[') {
			used += (size_t)sprintf(uncommented + used, "%s\n", line);
		}
	}
	regfree(&re);
	struct headingd_config all;
	rc = config_load_string(uncommented, "(defaults)", &all, &err);
	CHECK_MSG(rc == 0, "uncommented headingd.conf: %s", err.text);
	/* boresight_rpy_deg = 0,0,0 may produce -0.0 entries: compare the matrix by value */
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			CHECK_NEAR(all.engine.mount.boresight[i][j], defaults.engine.mount.boresight[i][j], 0);
			all.engine.mount.boresight[i][j] = defaults.engine.mount.boresight[i][j];
		}
	/* where the urls were given is not a setting */
	CHECK(all.lcm.url_line > 0);
	all.lcm.url_line = all.motion.url_line = 0;
	CHECK_MSG(memcmp(&all, &defaults, sizeof(all)) == 0, "documented defaults differ from config_defaults()");
	/* all keys but [sim], [location] (no default location) and the quaternion alternative */
	size_t expected = 0;
	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);
		expected += strcmp(k->section, "sim") && strcmp(k->section, "location") &&
			    strcmp(k->name, "boresight_quaternion");
	}
	CHECK_INT_EQ(keys_uncommented, expected);

	/* every key outside [sim] is documented (as "#key =" or "#   key =") */
	char *doc = slurp(path);
	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);
		if (!strcmp(k->section, "sim"))
			continue;
		char needle[96];
		snprintf(needle, sizeof(needle), "%s =", k->name);
		CHECK_MSG(doc && strstr(doc, needle), "headingd.conf does not document [%s] %s", k->section, k->name);
	}
	free(doc);
	free(uncommented);
	free(text);
}

static void test_shipped_sim_conf(void)
{
	const char *path = HEADINGD_SOURCE_DIR "/config/sim.conf";
	struct headingd_config cfg;
	struct error_info err;

	int rc = config_load_file(path, &cfg, &err);
	CHECK_MSG(rc == 0, "%s", err.text);
	CHECK(cfg.sensor.sim);
	CHECK(!strcmp(cfg.sensor.bus, "sim"));
	CHECK_INT_EQ(cfg.sim.motion, SIM_MOTION_DRIVE);
	CHECK(!cfg.sim_earth_field_set);
	char *text = slurp(path);
	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);
		if (strcmp(k->section, "sim"))
			continue;
		char needle[96];
		snprintf(needle, sizeof(needle), "\n%s = ", k->name);
		char commented[96];
		snprintf(commented, sizeof(commented), "\n#%s = ", k->name);
		CHECK_MSG(text && (strstr(text, needle) || strstr(text, commented)), "sim.conf lacks [sim] %s", k->name);
	}
	free(text);
}

/* Deterministic mutations of a valid config: accepted, or refused with "x.conf:" first;
 * never a crash or a leak (ASan build). */
static void test_mutations(void)
{
	const char *base = "[sensor]\nbus = sim\nrate_hz = 50\n[sim]\nsoft_iron = 1,0,0,0,1,0,0,0,1\n"
			   "[location]\nlatitude_deg = 1\nlongitude_deg = 2\n[disruptors]\nm = gpiochip0:3\n";
	size_t len = strlen(base);
	static const char alphabet[] = "[]=;#,\n -.0123456789 abcxyz:";
	uint64_t x = 0x2545F4914F6CDD1Dull;
	char buf[512];
	int accepted = 0, refused = 0;

	for (int iter = 0; iter < 3000; iter++) {
		memcpy(buf, base, len);
		size_t n = len;
		for (int e = 0; e < 1 + iter % 3; e++) {
			x ^= x << 13;
			x ^= x >> 7;
			x ^= x << 17;
			size_t pos = (size_t)(x % n);
			char c = alphabet[(x >> 20) % (sizeof(alphabet) - 1)];
			if ((x >> 40) % 3 == 0 && n + 2 < sizeof(buf)) {
				memmove(buf + pos + 1, buf + pos, n - pos);
				buf[pos] = c;
				n++;
			} else if ((x >> 40) % 3 == 1 && n > 1) {
				memmove(buf + pos, buf + pos + 1, n - pos - 1);
				n--;
			} else {
				buf[pos] = c;
			}
		}
		buf[n] = '\0';
		struct headingd_config cfg;
		struct error_info err;
		int rc = load(buf, &cfg, &err);
		if (rc == 0) {
			accepted++;
		} else {
			refused++;
			CHECK_MSG(rc == -EINVAL && !strncmp(err.text, "x.conf:", 7), "rc %d, '%s'", rc, err.text);
		}
	}
	CHECK(accepted > 100 && refused > 100);
}

/* Issue 13 "also": hex floats and empty list fields are refused; every string key takes a
 * value as long as its buffer allows on one line, and the line limit is the one named. */
static void test_hostile_values(void)
{
	struct headingd_config cfg;
	struct error_info err;

	expect_error("[sensor]\nrate_hz = 0x1p5\n", "x.conf:2: [sensor] rate_hz = 0x1p5: '0x1p5' is not a number");
	expect_error("[sim]\nhard_iron_ut = 0x10, 0, 0\n", "'0x10' is not a number (decimal digits only)");
	expect_error("[sim]\nhard_iron_ut = 1, 2, infinity\n", "'infinity' is not a number");
	expect_error("[sim]\nsoft_iron = 1,,,,0,0,0,1,0,0,0,1\n", "x.conf:2: [sim] soft_iron = 1,,,,0,0,0,1,0,0,0,1: field 2 of the list is empty");
	expect_error("[sim]\nhard_iron_ut = ,1, 2, 3\n", "field 1 of the list is empty");
	expect_error("[sim]\nhard_iron_ut = 1, 2, 3,\n", "field 4 of the list is empty");
	expect_error("[sim]\nhard_iron_ut = 1, 2 ,, 3\n", "field 3 of the list is empty");
	CHECK_INT_EQ(load("[sim]\nhard_iron_ut = 1, 2 , 3\nsoft_iron = 1 0 0 0 1 0 0 0 1\n", &cfg, &err), 0);
	CHECK_NEAR(cfg.sim.hard_iron_ut[2], 3.0, 0.0);
	CHECK_INT_EQ(load("[sensor]\nrate_hz = 2.5e1\n", &cfg, &err), 0);
	CHECK_NEAR(cfg.sensor.rate_hz, 25.0, 0.0);

	char text[CONFIG_LINE_MAX + 64], value[CONFIG_PATH_MAX + 2];
	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);

		if (k->type != CONFIG_TYPE_STRING || k->size < CONFIG_PATH_MAX)
			continue;
		/* a value of exactly size - 1 characters fits; one more is refused for its length */
		memset(value, 'a', k->size - 1);
		value[0] = '/';
		value[k->size - 1] = '\0';
		snprintf(text, sizeof(text), "[%s]\n%s = %s\n", k->section, k->name, value);
		int rc = load(text, &cfg, &err);
		CHECK_MSG(rc == 0 || !strstr(err.text, "line longer"), "[%s] %s of %zu characters: %s", k->section,
			  k->name, k->size - 1, err.text);
		value[k->size - 1] = 'a';
		value[k->size] = '\0';
		snprintf(text, sizeof(text), "[%s]\n%s = %s\n", k->section, k->name, value);
		CHECK_INT_EQ(load(text, &cfg, &err), -EINVAL);
		CHECK_MSG(strstr(err.text, "characters; valid:") != NULL, "%s", err.text);
	}
	memset(text, 'a', sizeof(text));
	memcpy(text, "[sensor]\n#", 10);
	text[CONFIG_LINE_MAX + 9] = '\n';
	text[CONFIG_LINE_MAX + 10] = '\0';
	CHECK_INT_EQ(load(text, &cfg, &err), 0); /* a comment of exactly CONFIG_LINE_MAX characters */
	text[CONFIG_LINE_MAX + 9] = 'a';
	text[CONFIG_LINE_MAX + 10] = '\n';
	text[CONFIG_LINE_MAX + 11] = '\0';
	CHECK_INT_EQ(load(text, &cfg, &err), -EINVAL);
	char want[64];
	snprintf(want, sizeof(want), "x.conf:2: line longer than %d characters", CONFIG_LINE_MAX);
	CHECK_MSG(strstr(err.text, want) != NULL, "%s", err.text);

	/* the line each LCM url came from, for the daemon's check (daemon_lcm_urls.h) */
	CHECK_INT_EQ(load("[lcm]\nchannel = H\nurl = memq://\n[motion]\nurl = memq://\n", &cfg, &err), 0);
	CHECK_INT_EQ(cfg.lcm.url_line, 3);
	CHECK_INT_EQ(cfg.motion.url_line, 5);
}

static void test_file_errors(void)
{
	struct headingd_config cfg;
	struct error_info err;
	CHECK_INT_EQ(config_load_file("/nonexistent/headingd.conf", &cfg, &err), -ENOENT);
	CHECK(strstr(err.text, "/nonexistent/headingd.conf") != NULL);

	char path[] = "/tmp/test_config_XXXXXX";
	int fd = mkstemp(path);
	CHECK(fd >= 0);
	FILE *f = fdopen(fd, "w");
	fputs("[sensor]\r\nbus = sim\r\n\r\n[gates]\r\nholdoff_s = 99\r\n", f);
	fclose(f);
	CHECK_INT_EQ(config_load_file(path, &cfg, &err), -EINVAL);
	char want[128];
	snprintf(want, sizeof(want), "%s:5: [gates] holdoff_s = 99", path);
	CHECK_MSG(strstr(err.text, want) != NULL, "'%s' lacks '%s'", err.text, want);
	unlink(path);

	/* A directory or a FIFO as the config: said what it is, and the FIFO never blocks. */
	char dir[] = "/tmp/test_config_dir_XXXXXX", fifo[64];
	CHECK(mkdtemp(dir) != NULL);
	CHECK_INT_EQ(config_load_file(dir, &cfg, &err), -EISDIR);
	CHECK_MSG(strstr(err.text, "is a directory, not a file") != NULL, "%s", err.text);
	snprintf(fifo, sizeof(fifo), "%s/fifo.conf", dir);
	CHECK_INT_EQ(mkfifo(fifo, 0600), 0);
	CHECK_INT_EQ(config_load_file(fifo, &cfg, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "is a FIFO, not a regular file") != NULL, "%s", err.text);
	unlink(fifo);
	rmdir(dir);
}

int main(void)
{
	test_defaults();
	test_every_key();
	test_values_land();
	test_errors();
	test_gpio_parse();
	test_shipped_headingd_conf();
	test_shipped_sim_conf();
	test_mutations();
	test_file_errors();
	test_hostile_values();
	return check_exit();
}
