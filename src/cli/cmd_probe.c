/* cmd_probe: `headingd probe`: the first thing to run after wiring the board. Detects the
 * LSM303 on a bus, configures it like the daemon does, waits for one reading of each
 * sensor and prints it in SI units and raw counts (text, or one JSON object). */
#include <errno.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/sensor/bus.h"
#include "headingd/sensor/bus_linux.h"
#include "headingd/cli/commands.h"
#include "headingd/base/error_info.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"
#include "headingd/base/clock.h"

/* Longer than any configured ODR period (slowest offered default is 10 Hz) plus a re-init. */
#define PROBE_TIMEOUT_S 2.0
#define PROBE_POLL_NS (2 * 1000 * 1000)

struct probe_options {
	const char *bus;
	const char *sim_part;
	struct lsm303_settings settings;
	bool json;
};

static void probe_usage(FILE *out)
{
	fprintf(out,
		"usage: headingd probe --bus /dev/i2c-N|sim [--part auto|lsm303dlhc|lsm303agr] [--json]\n"
		"                      [--sim-part lsm303dlhc|lsm303agr|foreign]\n"
		"                      [--accel-odr HZ] [--accel-range G] [--mag-odr HZ]\n"
		"                      [--mag-range GAUSS] [--mag-offset-cancellation]\n"
		"Detect the LSM303 on the bus, configure it and print one sample (SI units and raw\n"
		"counts). --bus sim uses the built-in simulator (--sim-part picks the simulated part).\n");
}

static int parse_number(const char *opt, const char *text, double *out)
{
	char *end = NULL;
	double v;

	errno = 0;
	v = strtod(text, &end);
	if (errno || end == text || *end || !(v > 0.0)) {
		fprintf(stderr, "headingd probe: %s wants a positive number, got '%s'\n", opt, text);
		return -EINVAL;
	}
	*out = v;
	return 0;
}

static int parse_options(int argc, char **argv, struct probe_options *o)
{
	enum { OPT_SIM_PART = 256, OPT_ACCEL_ODR, OPT_ACCEL_RANGE, OPT_MAG_ODR, OPT_MAG_RANGE, OPT_OFF_CANC };
	static const struct option longopts[] = {
		{ "bus", required_argument, NULL, 'b' },
		{ "part", required_argument, NULL, 'p' },
		{ "json", no_argument, NULL, 'j' },
		{ "sim-part", required_argument, NULL, OPT_SIM_PART },
		{ "accel-odr", required_argument, NULL, OPT_ACCEL_ODR },
		{ "accel-range", required_argument, NULL, OPT_ACCEL_RANGE },
		{ "mag-odr", required_argument, NULL, OPT_MAG_ODR },
		{ "mag-range", required_argument, NULL, OPT_MAG_RANGE },
		{ "mag-offset-cancellation", no_argument, NULL, OPT_OFF_CANC },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	int c;

	memset(o, 0, sizeof(*o));
	lsm303_settings_defaults(&o->settings);
	optind = 1;
	while ((c = getopt_long(argc, argv, "b:p:jh", longopts, NULL)) != -1) {
		switch (c) {
		case 'b':
			o->bus = optarg;
			break;
		case 'p':
			if (lsm303_part_parse(optarg, &o->settings.part) < 0) {
				fprintf(stderr, "headingd probe: --part '%s' is not one of auto, lsm303dlhc, "
					"lsm303agr\n", optarg);
				return 2;
			}
			break;
		case 'j':
			o->json = true;
			break;
		case OPT_SIM_PART:
			o->sim_part = optarg;
			break;
		case OPT_ACCEL_ODR:
			if (parse_number("--accel-odr", optarg, &o->settings.accel_odr_hz) < 0)
				return 2;
			break;
		case OPT_ACCEL_RANGE:
			if (parse_number("--accel-range", optarg, &o->settings.accel_range_g) < 0)
				return 2;
			break;
		case OPT_MAG_ODR:
			if (parse_number("--mag-odr", optarg, &o->settings.mag_odr_hz) < 0)
				return 2;
			break;
		case OPT_MAG_RANGE:
			if (parse_number("--mag-range", optarg, &o->settings.mag_range_gauss) < 0)
				return 2;
			break;
		case OPT_OFF_CANC:
			o->settings.mag_offset_cancellation = true;
			break;
		case 'h':
			probe_usage(stdout);
			return -1;
		default:
			probe_usage(stderr);
			return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "headingd probe: unexpected argument '%s'\n", argv[optind]);
		probe_usage(stderr);
		return 2;
	}
	if (!o->bus) {
		fprintf(stderr, "headingd probe: --bus is required (e.g. --bus /dev/i2c-1, or --bus sim)\n");
		probe_usage(stderr);
		return 2;
	}
	if (o->sim_part && strcmp(o->bus, "sim")) {
		fprintf(stderr, "headingd probe: --sim-part only applies to --bus sim\n");
		return 2;
	}
	return 0;
}

/* Poll until both sensors have delivered a reading (or time runs out). One re-init is
 * attempted after a bus error, as the daemon would. */
static int probe_sample(struct lsm303 *dev, struct sample *s, struct error_info *err)
{
	double deadline = clock_monotonic_s() + PROBE_TIMEOUT_S;
	const struct timespec pause = { 0, PROBE_POLL_NS };
	bool reinit_tried = false;
	int rc;

	for (;;) {
		rc = lsm303_sample_read(dev, s, err);
		if (rc == 0 && dev->have[LSM303_SENSOR_ACCEL] && dev->have[LSM303_SENSOR_MAG])
			return 0;
		if (rc < 0 && rc != -EAGAIN) {
			if (reinit_tried)
				return rc;
			reinit_tried = true;
			if (lsm303_reinit(dev, err) < 0)
				return err->code;
		}
		if (clock_monotonic_s() > deadline)
			return error_info_set(err, -ETIMEDOUT,
					      "the %s is configured but delivered no %s%s%s within %.0f s: "
					      "its data-ready status never came; power-cycle the board",
					      dev->part->display_name,
					      dev->have[LSM303_SENSOR_ACCEL] ? "" : "accelerometer",
					      !dev->have[LSM303_SENSOR_ACCEL] && !dev->have[LSM303_SENSOR_MAG]
						      ? " or " : "",
					      dev->have[LSM303_SENSOR_MAG] ? "" : "magnetometer data",
					      PROBE_TIMEOUT_S);
		nanosleep(&pause, NULL);
	}
}

static json_t *json_vec3(const double v[3])
{
	return json_pack("[f,f,f]", v[0], v[1], v[2]);
}

static json_t *json_raw3(const int16_t v[3])
{
	return json_pack("[i,i,i]", (int)v[0], (int)v[1], (int)v[2]);
}

static void print_json(const struct probe_options *o, const struct lsm303 *dev, const struct sample *s)
{
	const struct lsm303_part *p = dev->part;
	json_t *root, *accel, *mag;
	char *text;

	accel = json_pack("{s:i,s:f,s:f,s:o,s:o,s:f,s:b,s:b}",
			  "address", p->sensor[LSM303_SENSOR_ACCEL].addr,
			  "odr_hz", dev->chosen.accel_odr_hz,
			  "range_g", dev->chosen.accel_range_g,
			  "mps2", json_vec3(s->accel_mps2),
			  "raw", json_raw3(s->accel_raw),
			  "norm_mps2", vec3_norm(s->accel_mps2),
			  "valid", s->has_accel,
			  "saturated", (s->saturated & SAMPLE_SAT_ACCEL_ANY) != 0);
	mag = json_pack("{s:i,s:f,s:f,s:b,s:o,s:o,s:f,s:b,s:b}",
			"address", p->sensor[LSM303_SENSOR_MAG].addr,
			"odr_hz", dev->chosen.mag_odr_hz,
			"range_gauss", dev->chosen.mag_range_gauss,
			"offset_cancellation", dev->chosen.mag_offset_cancellation,
			"ut", json_vec3(s->mag_ut),
			"raw", json_raw3(s->mag_raw),
			"norm_ut", vec3_norm(s->mag_ut),
			"valid", s->has_mag,
			"saturated", (s->saturated & SAMPLE_SAT_MAG_ANY) != 0);
	root = json_pack("{s:s,s:s,s:s,s:o,s:o}",
			 "bus", o->bus,
			 "part", p->name,
			 "configured_part", lsm303_part_name(o->settings.part),
			 "accel", accel,
			 "mag", mag);
	if (s->has_temperature) {
		json_object_set_new(root, "temperature_c", json_real(s->temperature_c));
		json_object_set_new(root, "temperature_absolute", json_boolean(p->temp.absolute));
	} else {
		json_object_set_new(root, "temperature_c", json_null());
	}
	text = json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(7));
	if (text)
		printf("%s\n", text);
	free(text);
	json_decref(root);
}

static void print_text(const struct probe_options *o, const struct lsm303 *dev, const struct sample *s)
{
	const struct lsm303_part *p = dev->part;

	printf("part:           %s (%s)\n", p->display_name,
	       o->settings.part == LSM303_PART_AUTO ? "detected" : "configured and detected");
	printf("bus:            %s\n", o->bus);
	printf("accelerometer:  0x%02x, %g Hz, +-%g g, high resolution (12 bit)\n",
	       p->sensor[LSM303_SENSOR_ACCEL].addr, dev->chosen.accel_odr_hz, dev->chosen.accel_range_g);
	printf("magnetometer:   0x%02x, %g Hz, +-%g gauss%s\n", p->sensor[LSM303_SENSOR_MAG].addr,
	       dev->chosen.mag_odr_hz, dev->chosen.mag_range_gauss,
	       p->id == LSM303_PART_AGR
		       ? (dev->chosen.mag_offset_cancellation ? ", offset cancellation on"
							      : ", offset cancellation off")
		       : "");
	printf("accel:          %9.4f %9.4f %9.4f m/s^2  |a| %.4f   raw %6d %6d %6d%s\n",
	       s->accel_mps2[0], s->accel_mps2[1], s->accel_mps2[2], vec3_norm(s->accel_mps2),
	       s->accel_raw[0], s->accel_raw[1], s->accel_raw[2],
	       (s->saturated & SAMPLE_SAT_ACCEL_ANY) ? "   SATURATED (not a valid reading)" : "");
	printf("mag:            %9.3f %9.3f %9.3f uT     |m| %.3f   raw %6d %6d %6d%s\n",
	       s->mag_ut[0], s->mag_ut[1], s->mag_ut[2], vec3_norm(s->mag_ut),
	       s->mag_raw[0], s->mag_raw[1], s->mag_raw[2],
	       (s->saturated & SAMPLE_SAT_MAG_ANY)
		       ? "   SATURATED (not a valid reading: a magnet or steel too close, or raise the range)"
		       : "");
	if (s->has_temperature && p->temp.absolute)
		printf("temperature:    %.2f C (nominal offset: expect a few degrees of error)\n",
		       s->temperature_c);
	else if (s->has_temperature)
		printf("temperature:    %+.2f C relative (the part's zero point is not specified: only "
		       "changes count)\n", s->temperature_c);
}

int cmd_probe_main(int argc, char **argv)
{
	struct probe_options o;
	struct error_info err;
	struct sim_lsm303 *sim = NULL;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	int rc;

	rc = parse_options(argc, argv, &o);
	if (rc)
		return rc < 0 ? 0 : rc;

	error_info_clear(&err);
	if (!strcmp(o.bus, "sim")) {
		struct sim_params params;

		sim_params_defaults(&params);
		if (o.sim_part && sim_part_parse(o.sim_part, &params.part) < 0) {
			fprintf(stderr, "headingd probe: --sim-part '%s' is not a simulated part "
				"(lsm303dlhc, lsm303agr, foreign)\n", o.sim_part);
			return 2;
		}
		sim = sim_lsm303_create(&params, SIM_CLOCK_MONOTONIC);
		if (!sim) {
			fprintf(stderr, "headingd probe: cannot create the simulator (out of memory)\n");
			return 1;
		}
		sim_lsm303_bus(sim, &bus);
	} else if (bus_linux_open(&bus, o.bus, &err) < 0) {
		fprintf(stderr, "headingd probe: %s\n", err.text);
		return 1;
	}

	rc = lsm303_open(&dev, &bus, &o.settings, &err);
	if (rc == 0)
		rc = probe_sample(&dev, &s, &err);
	if (rc == 0) {
		if (o.json)
			print_json(&o, &dev, &s);
		else
			print_text(&o, &dev, &s);
	} else {
		fprintf(stderr, "headingd probe: %s\n", err.text);
	}
	bus_close(&bus);
	if (sim)
		sim_lsm303_destroy(sim);
	return rc == 0 ? 0 : 1;
}
