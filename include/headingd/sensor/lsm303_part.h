/* lsm303_part: one const table per supported part (LSM303DLHC, LSM303AGR) holding every
 * register fact the driver needs: addresses, identity registers, ODR and range encodings,
 * output order/endianness/justification, per-axis sensitivity, auto-increment rule,
 * status bits, overflow encoding, temperature registers and the control-register values
 * to write. The driver (lsm303.c) is generic over this table: no per-part if-chains.
 *
 * Sources: LSM303DLHC datasheet (ST DocID018771) and LSM303AGR datasheet (ST DocID027765);
 * section references are next to each entry in src/sensor/lsm303_part.c. */
#ifndef HEADINGD_LSM303_PART_H
#define HEADINGD_LSM303_PART_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum lsm303_part_id {
	LSM303_PART_AUTO,
	LSM303_PART_DLHC,
	LSM303_PART_AGR,
};

/* "auto", "lsm303dlhc", "lsm303agr". _parse is case-insensitive; returns 0 or -EINVAL. */
const char *lsm303_part_name(enum lsm303_part_id id);
int lsm303_part_parse(const char *name, enum lsm303_part_id *out);

enum lsm303_sensor {
	LSM303_SENSOR_ACCEL,
	LSM303_SENSOR_MAG,
	LSM303_SENSOR_COUNT,
};

/* One output data rate: the rate and its bit-field code. */
struct lsm303_rate {
	double hz;
	uint8_t code;
};

/* One full-scale setting: range (g for accel, gauss for mag), code, and the SI value of
 * one right-justified count per axis (m/s^2 or uT; DLHC mag Z differs from X/Y). */
struct lsm303_scale {
	double full_scale;
	uint8_t code;
	double si_per_lsb[3];
};

/* A control register: value = fixed | rate code in rate_mask | scale code in scale_mask
 * | option_mask when the sensor's option is on (AGR mag: offset cancellation). */
struct lsm303_ctrl {
	const char *name;
	uint8_t reg;
	uint8_t fixed;
	uint8_t rate_mask;
	uint8_t scale_mask;
	uint8_t option_mask;
};

#define LSM303_ID_MAX 3
#define LSM303_CTRL_MAX 10

struct lsm303_sensor_desc {
	const char *name;             /* "accelerometer", "magnetometer" */
	uint8_t addr;                 /* 7-bit I2C address */
	const char *id_name;          /* "WHO_AM_I_A", "IRA..IRC_REG_M" */
	uint8_t id_reg;
	uint8_t id_len;
	uint8_t id_value[LSM303_ID_MAX];
	uint8_t autoinc;              /* OR-ed into the sub-address of multi-byte reads */
	uint8_t status_reg;           /* data-ready status, read before the outputs */
	uint8_t status_ready;         /* ZYXDA / DRDY mask */
	uint8_t status_overrun;       /* ZYXOR mask (a sample was overwritten unread), 0 = none */
	uint8_t out_reg;              /* first output register */
	uint8_t out_axis[3];          /* axis (0=x,1=y,2=z) of the i-th 16-bit output word */
	bool out_big_endian;          /* high byte at the lower address */
	uint8_t out_shift;            /* right shift that right-justifies the word */
	int16_t raw_min, raw_max;     /* output rails (right-justified): reaching one = clipped */
	bool has_overflow_code;
	int16_t overflow_code;        /* DLHC mag: -4096 */
	const struct lsm303_rate *rates;
	size_t rate_count;
	const struct lsm303_scale *scales;
	size_t scale_count;
	const struct lsm303_ctrl *ctrl; /* written in this order */
	size_t ctrl_count;
};

struct lsm303_temp_desc {
	bool present;
	enum lsm303_sensor sensor;    /* which device holds the registers */
	uint8_t reg;                  /* first of the two bytes (the second is reg + 1) */
	bool burst;                   /* false: read the two bytes one at a time */
	bool big_endian;
	uint8_t shift;                /* right shift that right-justifies the word */
	double c_per_lsb;
	double offset_c;              /* value at raw 0 */
	bool absolute;                /* false: only changes are meaningful (offset unknown) */
};

struct lsm303_part {
	enum lsm303_part_id id;
	const char *name;             /* "lsm303dlhc" */
	const char *display_name;     /* "LSM303DLHC" */
	struct lsm303_sensor_desc sensor[LSM303_SENSOR_COUNT];
	struct lsm303_temp_desc temp;
};

/* The table of a concrete part (NULL for AUTO). */
const struct lsm303_part *lsm303_part_get(enum lsm303_part_id id);

/* All concrete parts, in detection order. */
const struct lsm303_part *const *lsm303_part_all(size_t *count);

/* Index of the slowest rate at or above hz (the fastest when hz is above all). */
size_t lsm303_part_rate_pick(const struct lsm303_sensor_desc *s, double hz);
/* Index of the smallest full scale at or above full_scale (the largest when above all). */
size_t lsm303_part_scale_pick(const struct lsm303_sensor_desc *s, double full_scale);

/* The byte to write into a control register for the chosen codes. */
uint8_t lsm303_part_ctrl_value(const struct lsm303_ctrl *c, uint8_t rate_code, uint8_t scale_code,
			       bool option);

#endif
