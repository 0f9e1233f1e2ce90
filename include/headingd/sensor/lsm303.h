/* lsm303: the LSM303DLHC / LSM303AGR accelerometer + magnetometer driver, generic over the
 * per-part tables in lsm303_part.h, behind the bus interface (Linux i2c-dev or the
 * simulator).
 *
 * Life cycle: lsm303_open() detects the part (or checks the configured one), writes the
 * control registers and reads them back. lsm303_sample_read() is then polled; it reads
 * each sensor's data-ready status first and only then its outputs. After a bus error the
 * caller calls lsm303_reinit() (with whatever back-off it likes); the daemon also calls
 * lsm303_verify() every so often (e.g. once a second) and lsm303_reinit() when it reports
 * -ESTALE, which catches a part that browned out and lost its configuration while the
 * bus itself kept working. */
#ifndef HEADINGD_LSM303_H
#define HEADINGD_LSM303_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/sensor/bus.h"
#include "headingd/base/error_info.h"
#include "headingd/sensor/lsm303_part.h"
#include "headingd/base/sample.h"

struct lsm303_settings {
	enum lsm303_part_id part;     /* AUTO detects; a concrete part must match the board */
	double accel_odr_hz;          /* default 100 */
	double accel_range_g;         /* default 2 (2, 4, 8, 16) */
	double mag_odr_hz;            /* default 75: DLHC 75 Hz, AGR rounds up to 100 Hz */
	double mag_range_gauss;       /* DLHC only, default 1.9 (1.3 .. 8.1); AGR is fixed +-50 */
	bool mag_offset_cancellation; /* AGR only (CFG_REG_B_M OFF_CANC), default off */
};

/* Each rate/range is the slowest/smallest the part supports at or above the request
 * (the largest when the request is above all); these are what was chosen. */
struct lsm303_chosen {
	double accel_odr_hz;
	double accel_range_g;
	double mag_odr_hz;
	double mag_range_gauss;
	bool mag_offset_cancellation; /* false when the part has no such option */
};

struct lsm303_counters {
	unsigned long reads;            /* lsm303_sample_read calls */
	unsigned long samples;          /* calls that returned a new sample */
	unsigned long not_ready;        /* calls that returned -EAGAIN */
	unsigned long errors;           /* bus errors (any call) */
	unsigned long reinits;          /* successful lsm303_reinit */
	unsigned long verifies;         /* lsm303_verify calls */
	unsigned long verify_mismatches;/* control registers found changed */
	unsigned long saturated;        /* samples with a saturated axis */
	unsigned long overruns;         /* readings that followed an unread one (polled slower
					 * than the ODR: raise the poll rate or lower the ODR) */
};

/* Bits of lsm303.fresh: which sensors the last lsm303_sample_read got new data from. */
#define LSM303_FRESH_ACCEL (1u << LSM303_SENSOR_ACCEL)
#define LSM303_FRESH_MAG (1u << LSM303_SENSOR_MAG)

/* Caller-allocated device state; read the fields, change none. */
struct lsm303 {
	struct bus *bus;
	const struct lsm303_part *part;  /* detected part */
	struct lsm303_settings settings; /* as requested */
	struct lsm303_chosen chosen;
	size_t rate_index[LSM303_SENSOR_COUNT];
	size_t scale_index[LSM303_SENSOR_COUNT];
	uint8_t ctrl_written[LSM303_SENSOR_COUNT][LSM303_CTRL_MAX];
	bool configured;                 /* control registers written and read back */
	struct sample last;              /* latest reading of each sensor (see sample_read) */
	bool have[LSM303_SENSOR_COUNT];  /* a reading of that sensor exists since (re)init */
	unsigned last_saturated;         /* saturation bits of the held readings */
	unsigned fresh;                  /* LSM303_FRESH_* of the last sample_read */
	struct lsm303_counters counters;
};

/* Defaults: part auto, accel 100 Hz +-2 g, mag 75 Hz, +-1.9 gauss, offset cancellation off.
 * A rate or range left at 0 (or negative) in the settings given to lsm303_open means this default. */
void lsm303_settings_defaults(struct lsm303_settings *s);

/* Identify the part on the bus without configuring it: *found is DLHC or AGR.
 * Errors: bus errors (with the bus hint), -ENODEV when something else answers (the
 * message says what was read and what was expected). */
int lsm303_detect(struct bus *bus, enum lsm303_part_id *found, struct error_info *err);

/* Detect, check against settings->part, configure and read back. dev keeps the bus
 * pointer (the caller keeps the bus open while dev is used). Errors: as lsm303_detect,
 * -EINVAL when the configured part is not the one on the board (naming both), -EIO when
 * control registers do not read back as written. */
int lsm303_open(struct lsm303 *dev, struct bus *bus, const struct lsm303_settings *settings,
		struct error_info *err);

/* Re-identify the same part and rewrite and read back its configuration (after a bus
 * error or a -ESTALE from lsm303_verify). Held readings are dropped. */
int lsm303_reinit(struct lsm303 *dev, struct error_info *err);

/* Read back every control register: 0 when all match what was written, -ESTALE (message
 * naming the register, expected and found values) when the part lost its configuration,
 * or a bus error. */
int lsm303_verify(struct lsm303 *dev, struct error_info *err);

/* Poll once. Returns 0 when at least one sensor had new data, -EAGAIN when neither had
 * (nothing changed), another negative errno on a bus error (then lsm303_reinit).
 *
 * *out holds the newest reading of each sensor, in SI units in the sensor frame
 * (accel m/s^2, mag uT), with raw right-justified counts reordered to x, y, z;
 * dev->fresh says which sensors were updated by this call (the other is held).
 * has_accel / has_mag are true only for a held or new reading that is usable: a sensor
 * with a saturated axis (output at a rail, or DLHC mag -4096) has its SAMPLE_SAT_* bits
 * set in out->saturated and its has_* flag FALSE, so it is never passed on as a reading
 * (its vector still shows the clipped values, for display only). Temperature comes with
 * the sensor that holds it (DLHC: mag, relative only; AGR: accel, nominal absolute; see
 * lsm303_part.h). t_s is CLOCK_MONOTONIC at the read. */
int lsm303_sample_read(struct lsm303 *dev, struct sample *out, struct error_info *err);

#endif
