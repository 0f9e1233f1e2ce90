/* lsm303: detection, configuration, sampling and recovery, generic over lsm303_part
 * tables (see include/headingd/sensor/lsm303.h). Nothing here knows which part it drives: every
 * register fact comes from the table. */
#include "headingd/sensor/lsm303.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/clock.h"

/* Status + three 16-bit words. */
#define LSM303_BURST_MAX 7

static const unsigned sat_bits[LSM303_SENSOR_COUNT][3] = {
	[LSM303_SENSOR_ACCEL] = { SAMPLE_SAT_ACCEL_X, SAMPLE_SAT_ACCEL_Y, SAMPLE_SAT_ACCEL_Z },
	[LSM303_SENSOR_MAG] = { SAMPLE_SAT_MAG_X, SAMPLE_SAT_MAG_Y, SAMPLE_SAT_MAG_Z },
};

static const unsigned sat_any[LSM303_SENSOR_COUNT] = {
	[LSM303_SENSOR_ACCEL] = SAMPLE_SAT_ACCEL_ANY,
	[LSM303_SENSOR_MAG] = SAMPLE_SAT_MAG_ANY,
};

void lsm303_settings_defaults(struct lsm303_settings *s)
{
	memset(s, 0, sizeof(*s));
	s->part = LSM303_PART_AUTO;
	s->accel_odr_hz = 100.0;
	s->accel_range_g = 2.0;
	s->mag_odr_hz = 75.0;
	s->mag_range_gauss = 1.9;
	s->mag_offset_cancellation = false;
}

/* Multi-byte reads carry the part's auto-increment flag; single reads never do. */
static int regs_read(struct bus *bus, const struct lsm303_sensor_desc *d, uint8_t reg, uint8_t *buf,
		     size_t len)
{
	uint8_t sub = len > 1 ? (uint8_t)(reg | d->autoinc) : reg;

	return bus_read(bus, d->addr, sub, buf, len);
}

static int bus_failed(struct bus *bus, uint8_t addr, int rc, struct error_info *err, const char *doing)
{
	char hint[ERROR_INFO_TEXT_MAX];

	return error_info_set(err, rc, "%s failed: %s", doing,
			      bus_error_hint(bus, addr, rc, hint, sizeof(hint)));
}

/* Append "; what to do" to the message and set its code (error_info has prefix only). */
static int error_info_suffix(struct error_info *err, int code, const char *advice)
{
	size_t used;

	if (!err)
		return code;
	err->code = code;
	used = strlen(err->text);
	if (used < sizeof(err->text))
		snprintf(err->text + used, sizeof(err->text) - used, ": %s", advice);
	return code;
}

/* "0x48 0x34 0x33 ('H43')" for identity messages. */
static void bytes_format(const uint8_t *v, size_t n, char *buf, size_t len)
{
	size_t used = 0;
	bool printable = true;

	buf[0] = '\0';
	for (size_t i = 0; i < n && used < len; i++) {
		used += (size_t)snprintf(buf + used, len - used, "%s0x%02x", i ? " " : "", v[i]);
		if (v[i] < 0x20 || v[i] > 0x7e)
			printable = false;
	}
	if (n > 1 && printable && used < len) {
		used += (size_t)snprintf(buf + used, len - used, " ('");
		for (size_t i = 0; i < n && used < len; i++)
			used += (size_t)snprintf(buf + used, len - used, "%c", v[i]);
		if (used < len)
			snprintf(buf + used, len - used, "')");
	}
}

int lsm303_detect(struct bus *bus, enum lsm303_part_id *found, struct error_info *err)
{
	size_t count;
	const struct lsm303_part *const *parts = lsm303_part_all(&count);
	char seen_mag[320] = "";
	char doing[256];
	uint8_t accel_id[LSM303_ID_MAX] = { 0 };
	bool accel_matched = false;
	int mag_rc = 0;
	size_t mag_reads_ok = 0;

	for (size_t i = 0; i < count; i++) {
		const struct lsm303_sensor_desc *a = &parts[i]->sensor[LSM303_SENSOR_ACCEL];
		const struct lsm303_sensor_desc *m = &parts[i]->sensor[LSM303_SENSOR_MAG];
		uint8_t id[LSM303_ID_MAX] = { 0 };
		char want[64], got[64];
		size_t used;
		int rc;

		rc = regs_read(bus, a, a->id_reg, id, a->id_len);
		if (rc < 0) {
			snprintf(doing, sizeof(doing),
				 "looking for an LSM303 accelerometer: reading %s (0x%02x) at 0x%02x on %s",
				 a->id_name, a->id_reg, a->addr, bus->name);
			return bus_failed(bus, a->addr, rc, err, doing);
		}
		if (memcmp(id, a->id_value, a->id_len)) {
			memcpy(accel_id, id, sizeof(id));
			continue;
		}
		accel_matched = true;

		rc = regs_read(bus, m, m->id_reg, id, m->id_len);
		if (rc < 0) {
			mag_rc = rc;
			continue;
		}
		mag_reads_ok++;
		if (!memcmp(id, m->id_value, m->id_len)) {
			*found = parts[i]->id;
			error_info_clear(err);
			return 0;
		}
		bytes_format(m->id_value, m->id_len, want, sizeof(want));
		bytes_format(id, m->id_len, got, sizeof(got));
		used = strlen(seen_mag);
		if (used < sizeof(seen_mag))
			snprintf(seen_mag + used, sizeof(seen_mag) - used,
				 "%s%s = %s where an %s answers %s", used ? "; " : "", m->id_name, got,
				 parts[i]->display_name, want);
	}

	if (!accel_matched) {
		const struct lsm303_sensor_desc *a = &parts[0]->sensor[LSM303_SENSOR_ACCEL];
		char want[64], got[64];

		bytes_format(a->id_value, a->id_len, want, sizeof(want));
		bytes_format(accel_id, a->id_len, got, sizeof(got));
		return error_info_set(err, -ENODEV,
				      "the device at 0x%02x on %s answered %s (0x%02x) = %s, but an "
				      "LSM303DLHC/LSM303AGR accelerometer answers %s: this is a different "
				      "chip%s; headingd supports only the LSM303DLHC and LSM303AGR boards, "
				      "check which board is wired to this bus",
				      a->addr, bus->name, a->id_name, a->id_reg, got, want,
				      (accel_id[0] == 0x00 || accel_id[0] == 0xff)
					      ? " (or a bus fault: 0x00/0xff often means SDA is stuck)"
					      : "");
	}
	if (mag_reads_ok == 0) {
		const struct lsm303_sensor_desc *m = &parts[0]->sensor[LSM303_SENSOR_MAG];

		snprintf(doing, sizeof(doing),
			 "an LSM303-type accelerometer answers at 0x19, but reading the magnetometer "
			 "at 0x%02x on %s (a LIS3DH-class accelerometer alone looks the same)",
			 m->addr, bus->name);
		return bus_failed(bus, m->addr, mag_rc, err, doing);
	}
	return error_info_set(err, -ENODEV,
			      "an LSM303-type accelerometer answers at 0x19, but the device at 0x%02x "
			      "on %s is not a supported magnetometer: %s; check the board type "
			      "(headingd supports the LSM303DLHC and LSM303AGR)",
			      parts[0]->sensor[LSM303_SENSOR_MAG].addr, bus->name, seen_mag);
}

static bool option_wanted(const struct lsm303 *dev, enum lsm303_sensor s)
{
	return s == LSM303_SENSOR_MAG && dev->settings.mag_offset_cancellation;
}

static uint8_t ctrl_value(const struct lsm303 *dev, enum lsm303_sensor s, size_t i)
{
	const struct lsm303_sensor_desc *d = &dev->part->sensor[s];

	return lsm303_part_ctrl_value(&d->ctrl[i], d->rates[dev->rate_index[s]].code,
				      d->scales[dev->scale_index[s]].code, option_wanted(dev, s));
}

/* Read back and compare: 0, -ESTALE with the first mismatch described, or a bus error. */
static int ctrl_compare(struct lsm303 *dev, struct error_info *err)
{
	char doing[256];
	int mismatches = 0;
	int result = 0;

	for (int s = 0; s < LSM303_SENSOR_COUNT; s++) {
		const struct lsm303_sensor_desc *d = &dev->part->sensor[s];

		for (size_t i = 0; i < d->ctrl_count; i++) {
			uint8_t v;
			int rc = regs_read(dev->bus, d, d->ctrl[i].reg, &v, 1);

			if (rc < 0) {
				dev->counters.errors++;
				snprintf(doing, sizeof(doing), "reading back %s (0x%02x) of the %s %s",
					 d->ctrl[i].name, d->ctrl[i].reg, dev->part->display_name, d->name);
				return bus_failed(dev->bus, d->addr, rc, err, doing);
			}
			if (v == dev->ctrl_written[s][i])
				continue;
			if (mismatches++ == 0)
				result = error_info_set(err, -ESTALE,
							"%s %s register %s (0x%02x) reads 0x%02x, expected 0x%02x",
							dev->part->display_name, d->name, d->ctrl[i].name,
							d->ctrl[i].reg, v, dev->ctrl_written[s][i]);
		}
	}
	if (mismatches > 1)
		error_info_prefix(err, "%d control registers changed", mismatches);
	else if (!mismatches)
		error_info_clear(err);
	return result;
}

static int configure(struct lsm303 *dev, struct error_info *err)
{
	char doing[256];
	int rc;

	dev->configured = false;
	for (int s = 0; s < LSM303_SENSOR_COUNT; s++) {
		const struct lsm303_sensor_desc *d = &dev->part->sensor[s];

		for (size_t i = 0; i < d->ctrl_count; i++) {
			uint8_t v = ctrl_value(dev, (enum lsm303_sensor)s, i);

			rc = bus_write(dev->bus, d->addr, d->ctrl[i].reg, v);
			if (rc < 0) {
				dev->counters.errors++;
				snprintf(doing, sizeof(doing), "writing %s (0x%02x) = 0x%02x to the %s %s",
					 d->ctrl[i].name, d->ctrl[i].reg, v, dev->part->display_name, d->name);
				return bus_failed(dev->bus, d->addr, rc, err, doing);
			}
			dev->ctrl_written[s][i] = v;
		}
	}
	rc = ctrl_compare(dev, err);
	if (rc == -ESTALE) {
		error_info_prefix(err, "configuration did not stick");
		return error_info_suffix(err, -EIO,
					 "the part does not hold its settings; power-cycle the board and "
					 "check the supply");
	}
	if (rc < 0)
		return rc;
	memset(&dev->last, 0, sizeof(dev->last));
	memset(dev->have, 0, sizeof(dev->have));
	dev->last_saturated = 0;
	dev->fresh = 0;
	dev->configured = true;
	return 0;
}

int lsm303_open(struct lsm303 *dev, struct bus *bus, const struct lsm303_settings *settings,
		struct error_info *err)
{
	struct lsm303_settings defaults;
	enum lsm303_part_id found;
	const struct lsm303_part *p;
	int rc;

	lsm303_settings_defaults(&defaults);
	memset(dev, 0, sizeof(*dev));
	dev->bus = bus;
	if (settings)
		dev->settings = *settings;
	else
		lsm303_settings_defaults(&dev->settings);

	rc = lsm303_detect(bus, &found, err);
	if (rc < 0)
		return rc;
	p = lsm303_part_get(found);
	if (dev->settings.part != LSM303_PART_AUTO && dev->settings.part != found) {
		const struct lsm303_part *want = lsm303_part_get(dev->settings.part);

		return error_info_set(err, -EINVAL,
				      "the configuration says part = %s, but the board on %s is an %s "
				      "(detected by its magnetometer %s): set part = %s (or part = auto)",
				      want ? want->name : lsm303_part_name(dev->settings.part), bus->name,
				      p->display_name, p->sensor[LSM303_SENSOR_MAG].id_name, p->name);
	}
	dev->part = p;
	for (int s = 0; s < LSM303_SENSOR_COUNT; s++) {
		const struct lsm303_sensor_desc *d = &p->sensor[s];
		double hz = s == LSM303_SENSOR_ACCEL ? dev->settings.accel_odr_hz : dev->settings.mag_odr_hz;
		double fs = s == LSM303_SENSOR_ACCEL ? dev->settings.accel_range_g
						     : dev->settings.mag_range_gauss;

		/* Unset (0) means the default, not "slowest possible". */
		if (!(hz > 0.0))
			hz = s == LSM303_SENSOR_ACCEL ? defaults.accel_odr_hz : defaults.mag_odr_hz;
		if (!(fs > 0.0))
			fs = s == LSM303_SENSOR_ACCEL ? defaults.accel_range_g : defaults.mag_range_gauss;

		dev->rate_index[s] = lsm303_part_rate_pick(d, hz);
		dev->scale_index[s] = lsm303_part_scale_pick(d, fs);
	}
	dev->chosen.accel_odr_hz = p->sensor[LSM303_SENSOR_ACCEL].rates[dev->rate_index[0]].hz;
	dev->chosen.accel_range_g = p->sensor[LSM303_SENSOR_ACCEL].scales[dev->scale_index[0]].full_scale;
	dev->chosen.mag_odr_hz = p->sensor[LSM303_SENSOR_MAG].rates[dev->rate_index[1]].hz;
	dev->chosen.mag_range_gauss = p->sensor[LSM303_SENSOR_MAG].scales[dev->scale_index[1]].full_scale;
	for (size_t i = 0; i < p->sensor[LSM303_SENSOR_MAG].ctrl_count; i++)
		if (p->sensor[LSM303_SENSOR_MAG].ctrl[i].option_mask && dev->settings.mag_offset_cancellation)
			dev->chosen.mag_offset_cancellation = true;

	rc = configure(dev, err);
	if (rc < 0)
		return error_info_prefix(err, "configuring the %s on %s", p->display_name, bus->name);
	error_info_clear(err);
	return 0;
}

int lsm303_reinit(struct lsm303 *dev, struct error_info *err)
{
	enum lsm303_part_id found;
	int rc;

	dev->configured = false;
	if (!dev->part)
		return error_info_set(err, -EINVAL, "lsm303_reinit before a successful lsm303_open");
	rc = lsm303_detect(dev->bus, &found, err);
	if (rc < 0) {
		dev->counters.errors++;
		return error_info_prefix(err, "re-initialising the %s", dev->part->display_name);
	}
	if (found != dev->part->id)
		return error_info_set(err, -ENODEV,
				      "re-initialising: the board on %s is now an %s, not the %s it was "
				      "opened as: restart headingd",
				      dev->bus->name, lsm303_part_get(found)->display_name,
				      dev->part->display_name);
	rc = configure(dev, err);
	if (rc < 0)
		return error_info_prefix(err, "re-initialising the %s", dev->part->display_name);
	dev->counters.reinits++;
	error_info_clear(err);
	return 0;
}

int lsm303_verify(struct lsm303 *dev, struct error_info *err)
{
	int rc;

	dev->counters.verifies++;
	if (!dev->configured)
		return error_info_set(err, -ESTALE, "the %s is not configured (a re-initialisation "
				      "failed or is pending): re-initialise it",
				      dev->part ? dev->part->display_name : "LSM303");
	rc = ctrl_compare(dev, err);
	if (rc == -ESTALE) {
		dev->counters.verify_mismatches++;
		error_info_suffix(err, -ESTALE,
				  "the part lost its configuration (brown-out or reset?); "
				  "re-initialise it and check the supply if this repeats");
	}
	return rc;
}

static int16_t word_decode(const uint8_t *b, bool big_endian, uint8_t shift)
{
	uint16_t u = big_endian ? (uint16_t)(b[0] << 8 | b[1]) : (uint16_t)(b[1] << 8 | b[0]);
	/* Arithmetic shift of the two's complement word (gcc and clang define >> on
	 * negative values as arithmetic). */
	return (int16_t)((int16_t)u >> shift);
}

/* A sensor whose status register sits directly before its outputs is read in one burst,
 * status first; the others read the status, then the outputs when it says ready. */
static bool sensor_burst(const struct lsm303_sensor_desc *d)
{
	return d->status_reg + 1 == d->out_reg;
}

/* The first read of a sensor (the burst, or the status alone) as a request of a batch. */
static struct bus_read_req sensor_first_req(const struct lsm303_sensor_desc *d, uint8_t *buf)
{
	size_t len = sensor_burst(d) ? LSM303_BURST_MAX : 1;

	return (struct bus_read_req){
		.addr = d->addr, .reg = len > 1 ? (uint8_t)(d->status_reg | d->autoinc) : d->status_reg,
		.buf = buf, .len = len,
	};
}

static int sensor_read_failed(struct lsm303 *dev, const struct lsm303_sensor_desc *d, int rc,
			      struct error_info *err)
{
	char doing[256];

	snprintf(doing, sizeof(doing), "reading the %s %s at 0x%02x on %s",
		 dev->part->display_name, d->name, d->addr, dev->bus->name);
	return bus_failed(dev->bus, d->addr, rc, err, doing);
}

/* buf holds the sensor's first read (sensor_first_req). 1 = new data decoded into
 * dev->last, 0 = not ready, < 0 = bus error. */
static int sensor_read(struct lsm303 *dev, enum lsm303_sensor s, uint8_t buf[LSM303_BURST_MAX],
		       struct error_info *err)
{
	const struct lsm303_sensor_desc *d = &dev->part->sensor[s];
	const struct lsm303_scale *scale = &d->scales[dev->scale_index[s]];
	int16_t *raw_out = s == LSM303_SENSOR_ACCEL ? dev->last.accel_raw : dev->last.mag_raw;
	double *si_out = s == LSM303_SENSOR_ACCEL ? dev->last.accel_mps2 : dev->last.mag_ut;
	unsigned sat = 0;
	int rc = 0;

	if (!sensor_burst(d) && (buf[0] & d->status_ready))
		rc = regs_read(dev->bus, d, d->out_reg, buf + 1, LSM303_BURST_MAX - 1);
	if (rc < 0)
		return sensor_read_failed(dev, d, rc, err);
	if (!(buf[0] & d->status_ready))
		return 0;
	if (buf[0] & d->status_overrun)
		dev->counters.overruns++;

	for (int i = 0; i < 3; i++) {
		int16_t raw = word_decode(buf + 1 + 2 * i, d->out_big_endian, d->out_shift);
		int axis = d->out_axis[i];

		raw_out[axis] = raw;
		si_out[axis] = raw * scale->si_per_lsb[axis];
		if ((d->has_overflow_code && raw == d->overflow_code) || raw <= d->raw_min ||
		    raw >= d->raw_max)
			sat |= sat_bits[s][axis];
	}
	dev->last_saturated = (dev->last_saturated & ~sat_any[s]) | sat;
	dev->have[s] = true;
	dev->fresh |= 1u << s;
	return 1;
}

static int temperature_read(struct lsm303 *dev, struct error_info *err)
{
	const struct lsm303_temp_desc *t = &dev->part->temp;
	const struct lsm303_sensor_desc *d = &dev->part->sensor[t->sensor];
	uint8_t b[2];
	char doing[256];
	int rc;

	if (t->burst) {
		rc = regs_read(dev->bus, d, t->reg, b, 2);
	} else {
		rc = regs_read(dev->bus, d, t->reg, b, 1);
		if (rc == 0)
			rc = regs_read(dev->bus, d, (uint8_t)(t->reg + 1), b + 1, 1);
	}
	if (rc < 0) {
		snprintf(doing, sizeof(doing), "reading the temperature of the %s %s on %s",
			 dev->part->display_name, d->name, dev->bus->name);
		return bus_failed(dev->bus, d->addr, rc, err, doing);
	}
	dev->last.temperature_c = t->offset_c + word_decode(b, t->big_endian, t->shift) * t->c_per_lsb;
	dev->last.has_temperature = true;
	return 0;
}

int lsm303_sample_read(struct lsm303 *dev, struct sample *out, struct error_info *err)
{
	struct bus_read_req reqs[LSM303_SENSOR_COUNT];
	uint8_t bufs[LSM303_SENSOR_COUNT][LSM303_BURST_MAX];
	size_t failed = 0;
	int rc;

	dev->counters.reads++;
	dev->fresh = 0;
	if (!dev->configured || !dev->part)
		return error_info_set(err, -EIO, "the %s is not configured (a re-initialisation "
				      "failed or is pending): re-initialise it",
				      dev->part ? dev->part->display_name : "LSM303");
	/* Both sensors' first reads in one bus transaction (on Linux one I2C_RDWR, where the
	 * adapter can), in the order they were read one by one. */
	for (int s = 0; s < LSM303_SENSOR_COUNT; s++)
		reqs[s] = sensor_first_req(&dev->part->sensor[s], bufs[s]);
	rc = bus_read_batch(dev->bus, reqs, LSM303_SENSOR_COUNT, &failed);
	if (rc < 0) {
		dev->counters.errors++;
		return sensor_read_failed(dev, &dev->part->sensor[failed < LSM303_SENSOR_COUNT ? failed : 0], rc, err);
	}
	for (int s = 0; s < LSM303_SENSOR_COUNT; s++) {
		rc = sensor_read(dev, (enum lsm303_sensor)s, bufs[s], err);
		if (rc < 0) {
			dev->counters.errors++;
			dev->fresh = 0;
			return rc;
		}
	}
	if (dev->part->temp.present && (dev->fresh & (1u << dev->part->temp.sensor))) {
		rc = temperature_read(dev, err);
		if (rc < 0) {
			dev->counters.errors++;
			dev->fresh = 0;
			return rc;
		}
	}
	if (!dev->fresh) {
		dev->counters.not_ready++;
		return error_info_set(err, -EAGAIN, "no new data from the %s yet",
				      dev->part->display_name);
	}

	dev->last.t_s = clock_monotonic_s();
	dev->last.saturated = dev->last_saturated;
	dev->last.has_accel = dev->have[LSM303_SENSOR_ACCEL] &&
			      !(dev->last_saturated & SAMPLE_SAT_ACCEL_ANY);
	dev->last.has_mag = dev->have[LSM303_SENSOR_MAG] && !(dev->last_saturated & SAMPLE_SAT_MAG_ANY);
	if (dev->last_saturated)
		dev->counters.saturated++;
	dev->counters.samples++;
	*out = dev->last;
	error_info_clear(err);
	return 0;
}
