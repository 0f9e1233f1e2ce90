/* lsm303_part: the register tables of the LSM303DLHC and LSM303AGR.
 *
 * Citations: "DLHC" = LSM303DLHC datasheet, ST DocID018771 (Rev 1/2); "AGR" = LSM303AGR
 * datasheet, ST DocID027765 (DocID027765). Register addresses come from each datasheet's
 * register address map and bit layouts from its register description chapter; the key is
 * the register name and address given with each entry (sub-section numbers shift between
 * revisions and are given where known: DLHC 5.1.2 linear acceleration / 5.1.3 magnetic
 * field digital interface). */
#include "headingd/sensor/lsm303_part.h"

#include <errno.h>
#include <strings.h>

#include "headingd/base/vec3.h"

#define ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

/* mg per count -> m/s^2 per count */
#define MG(x) ((x) * 1e-3 * STANDARD_GRAVITY_MPS2)
/* LSB/gauss -> uT per count (1 gauss = 100 uT) */
#define PER_GAUSS(x) (100.0 / (x))

/* ---- accelerometer, common to both parts ---------------------------------------
 * CTRL_REG1_A (20h), DLHC and AGR register description: ODR[3:0] in bits 7:4, LPen bit 3 (0: normal /
 * high resolution), Zen Yen Xen bits 2:0. ODR codes 1..7 = 1, 10, 25, 50, 100, 200,
 * 400 Hz; 9 = 1.344 kHz in normal/high-resolution mode (8 is a low-power-only rate, so it
 * is not offered). */
static const struct lsm303_rate accel_rates[] = {
	{ 1.0, 0x1 }, { 10.0, 0x2 }, { 25.0, 0x3 }, { 50.0, 0x4 },
	{ 100.0, 0x5 }, { 200.0, 0x6 }, { 400.0, 0x7 }, { 1344.0, 0x9 },
};

/* CTRL_REG4_A (23h), DLHC and AGR register description: BDU bit 7 (outputs not updated between
 * reading the low and high byte), BLE bit 6 = 0 (little-endian), FS[1:0] bits 5:4
 * (00 = 2 g, 01 = 4 g, 10 = 8 g, 11 = 16 g), HR bit 3 (high resolution: 12-bit
 * output). Bits 2:0 are 0 (DLHC: reserved and SIM; AGR: self-test off, SPI_ENABLE 0). */
#define ACCEL_CTRL_REG4_A_BDU_HR 0x88
#define ACCEL_CTRL_REG1_A_XYZ_EN 0x07
/* CTRL_REG2_A (21h): FDS bit 3 = 0 bypasses the high-pass filter on the outputs (a
 * filtered output would remove gravity, i.e. the tilt). Reset value 0, written anyway
 * because another program may have left it set. */
#define ACCEL_CTRL_REG2_A_HPF_OFF 0x00

/* DLHC sensor characteristics table, LA_So: 1, 2, 4, 12 mg/LSB at 2, 4, 8,
 * 16 g (per 12-bit count). */
static const struct lsm303_scale dlhc_accel_scales[] = {
	{ 2.0, 0x0, { MG(1.0), MG(1.0), MG(1.0) } },
	{ 4.0, 0x1, { MG(2.0), MG(2.0), MG(2.0) } },
	{ 8.0, 0x2, { MG(4.0), MG(4.0), MG(4.0) } },
	{ 16.0, 0x3, { MG(12.0), MG(12.0), MG(12.0) } },
};

/* AGR sensor characteristics table, LA_So in high-resolution mode: 0.98, 1.95,
 * 3.9, 11.72 mg/digit at 2, 4, 8, 16 g (the same chip family, trimmed differently from
 * the DLHC's round numbers). */
static const struct lsm303_scale agr_accel_scales[] = {
	{ 2.0, 0x0, { MG(0.98), MG(0.98), MG(0.98) } },
	{ 4.0, 0x1, { MG(1.95), MG(1.95), MG(1.95) } },
	{ 8.0, 0x2, { MG(3.9), MG(3.9), MG(3.9) } },
	{ 16.0, 0x3, { MG(11.72), MG(11.72), MG(11.72) } },
};

/* Range before enable so the first sample after power-up is already in the right scale. */
static const struct lsm303_ctrl dlhc_accel_ctrl[] = {
	{ "CTRL_REG2_A", 0x21, ACCEL_CTRL_REG2_A_HPF_OFF, 0x00, 0x00, 0x00 },
	{ "CTRL_REG4_A", 0x23, ACCEL_CTRL_REG4_A_BDU_HR, 0x00, 0x30, 0x00 },
	{ "CTRL_REG1_A", 0x20, ACCEL_CTRL_REG1_A_XYZ_EN, 0xF0, 0x00, 0x00 },
};

/* AGR TEMP_CFG_REG_A (1Fh), AGR register description: TEMP_EN[1:0] bits 7:6 = 11 enables the temperature
 * sensor (which also needs BDU set in CTRL_REG4_A, AGR 4.5 "Temperature sensor"). */
static const struct lsm303_ctrl agr_accel_ctrl[] = {
	{ "TEMP_CFG_REG_A", 0x1F, 0xC0, 0x00, 0x00, 0x00 },
	{ "CTRL_REG2_A", 0x21, ACCEL_CTRL_REG2_A_HPF_OFF, 0x00, 0x00, 0x00 },
	{ "CTRL_REG4_A", 0x23, ACCEL_CTRL_REG4_A_BDU_HR, 0x00, 0x30, 0x00 },
	{ "CTRL_REG1_A", 0x20, ACCEL_CTRL_REG1_A_XYZ_EN, 0xF0, 0x00, 0x00 },
};

/* ---- LSM303DLHC magnetometer ---------------------------------------------------
 * CRA_REG_M (00h), DLHC register description: TEMP_EN bit 7, DO[2:0] bits 4:2 = 0.75, 1.5, 3.0, 7.5,
 * 15, 30, 75, 220 Hz. */
static const struct lsm303_rate dlhc_mag_rates[] = {
	{ 0.75, 0x0 }, { 1.5, 0x1 }, { 3.0, 0x2 }, { 7.5, 0x3 },
	{ 15.0, 0x4 }, { 30.0, 0x5 }, { 75.0, 0x6 }, { 220.0, 0x7 },
};

/* CRB_REG_M (01h), DLHC register description: GN[2:0] bits 7:5 with gain in LSB/gauss for
 * X/Y and for Z (the Z axis is less sensitive). */
static const struct lsm303_scale dlhc_mag_scales[] = {
	{ 1.3, 0x1, { PER_GAUSS(1100), PER_GAUSS(1100), PER_GAUSS(980) } },
	{ 1.9, 0x2, { PER_GAUSS(855), PER_GAUSS(855), PER_GAUSS(760) } },
	{ 2.5, 0x3, { PER_GAUSS(670), PER_GAUSS(670), PER_GAUSS(600) } },
	{ 4.0, 0x4, { PER_GAUSS(450), PER_GAUSS(450), PER_GAUSS(400) } },
	{ 4.7, 0x5, { PER_GAUSS(400), PER_GAUSS(400), PER_GAUSS(355) } },
	{ 5.6, 0x6, { PER_GAUSS(330), PER_GAUSS(330), PER_GAUSS(295) } },
	{ 8.1, 0x7, { PER_GAUSS(230), PER_GAUSS(230), PER_GAUSS(205) } },
};

/* MR_REG_M (02h), DLHC register description: MD[1:0] = 00 continuous conversion (default 11 = sleep). */
static const struct lsm303_ctrl dlhc_mag_ctrl[] = {
	{ "CRA_REG_M", 0x00, 0x80, 0x1C, 0x00, 0x00 },
	{ "CRB_REG_M", 0x01, 0x00, 0x00, 0xE0, 0x00 },
	{ "MR_REG_M", 0x02, 0x00, 0x00, 0x00, 0x00 },
};

/* ---- LSM303AGR magnetometer ----------------------------------------------------
 * CFG_REG_A_M (60h), AGR register description: COMP_TEMP_EN bit 7 (temperature compensation: the
 * datasheet says it must be 1), REBOOT 6, SOFT_RST 5, LP bit 4 (0 = high resolution),
 * ODR[1:0] bits 3:2 = 10, 20, 50, 100 Hz, MD[1:0] bits 1:0 = 00 continuous. */
static const struct lsm303_rate agr_mag_rates[] = {
	{ 10.0, 0x0 }, { 20.0, 0x1 }, { 50.0, 0x2 }, { 100.0, 0x3 },
};

/* AGR sensor characteristics: magnetic sensitivity 1.5 mgauss/LSB = 0.15 uT/LSB, fixed +-50 gauss. */
static const struct lsm303_scale agr_mag_scales[] = {
	{ 50.0, 0x0, { 0.15, 0.15, 0.15 } },
};

/* CFG_REG_C_M (62h): BDU bit 4. CFG_REG_B_M (61h): OFF_CANC bit 1 (offset
 * cancellation, the configurable option), LPF bit 0 (digital low-pass, bandwidth ODR/4
 * instead of ODR/2: less noise, and a heading does not need the extra bandwidth).
 * Mode (CFG_REG_A_M) last, so conversions start with the rest already set. */
static const struct lsm303_ctrl agr_mag_ctrl[] = {
	/* OFFSET_X/Y/Z_REG_L/H_M (45h..4Ah): the chip subtracts these hard-iron offsets
	 * from its outputs. headingd's calibration does that itself, so they are zeroed:
	 * values left by another program (and lost at the next power cycle) would
	 * silently shift the stored calibration. */
	{ "OFFSET_X_REG_L_M", 0x45, 0x00, 0x00, 0x00, 0x00 },
	{ "OFFSET_X_REG_H_M", 0x46, 0x00, 0x00, 0x00, 0x00 },
	{ "OFFSET_Y_REG_L_M", 0x47, 0x00, 0x00, 0x00, 0x00 },
	{ "OFFSET_Y_REG_H_M", 0x48, 0x00, 0x00, 0x00, 0x00 },
	{ "OFFSET_Z_REG_L_M", 0x49, 0x00, 0x00, 0x00, 0x00 },
	{ "OFFSET_Z_REG_H_M", 0x4A, 0x00, 0x00, 0x00, 0x00 },
	{ "CFG_REG_C_M", 0x62, 0x10, 0x00, 0x00, 0x00 },
	{ "CFG_REG_B_M", 0x61, 0x01, 0x00, 0x00, 0x02 },
	{ "CFG_REG_A_M", 0x60, 0x80, 0x0C, 0x00, 0x00 },
};

/* Both accelerometers: 7-bit address 0011001b (DLHC 5.1.2, AGR 6.1.1), multi-byte reads
 * need bit 7 of the sub-address set (DLHC 5.1.2, AGR 6.1.1: the MSb of the SUB field
 * enables address auto-increment). STATUS_REG_A (27h) ZYXDA bit 3
 * (ZYXOR bit 7: a sample was overwritten unread), just
 * before OUT_X_L_A (28h): one burst reads status then X, Y, Z little-endian (BLE = 0),
 * 12-bit left-justified in high-resolution mode (hence shift 4, rails -2048/2047).
 * WHO_AM_I_A (0Fh) = 0x33: in the AGR register map; the DLHC datasheet does not list it but
 * the DLHC accelerometer die answers 0x33 there too (it is a LIS3DH-class core). */
#define LSM303_ACCEL_DESC(scales_, ctrl_)                                              \
	{                                                                              \
		.name = "accelerometer", .addr = 0x19, .id_name = "WHO_AM_I_A",        \
		.id_reg = 0x0F, .id_len = 1, .id_value = { 0x33 }, .autoinc = 0x80,     \
		.status_reg = 0x27, .status_ready = 0x08, .status_overrun = 0x80,       \
		.out_reg = 0x28,                                                        \
		.out_axis = { 0, 1, 2 }, .out_big_endian = false, .out_shift = 4,       \
		.raw_min = -2048, .raw_max = 2047, .has_overflow_code = false,          \
		.rates = accel_rates, .rate_count = ARRAY_LEN(accel_rates),             \
		.scales = scales_, .scale_count = ARRAY_LEN(scales_), .ctrl = ctrl_,    \
		.ctrl_count = ARRAY_LEN(ctrl_),                                          \
	}

static const struct lsm303_part part_dlhc = {
	.id = LSM303_PART_DLHC,
	.name = "lsm303dlhc",
	.display_name = "LSM303DLHC",
	.sensor = {
		[LSM303_SENSOR_ACCEL] = LSM303_ACCEL_DESC(dlhc_accel_scales, dlhc_accel_ctrl),
		/* Address 0011110b (DLHC 5.1.3). No WHO_AM_I: IRA/IRB/IRC_REG_M (0Ah..0Ch)
		 * read 'H' '4' '3'. The mag's register pointer updates by itself (DLHC 5.1.3:
		 * 08h rolls back to 03h, 12 or higher goes to 00h, else +1), so no SUB bit 7
		 * (that would address 8xh: invalid addresses read 0).
		 * SR_REG_M (09h) DRDY bit 0 sits after the outputs, so it is read on its own
		 * (it has no overrun bit).
		 * Outputs from 03h: X, Z, Y (that order, DLHC register address map), high byte first,
		 * 12-bit two's complement right-justified, range 0xF800..0x07FF; -4096 (0xF000)
		 * marks an ADC overflow. */
		[LSM303_SENSOR_MAG] = {
			.name = "magnetometer", .addr = 0x1E, .id_name = "IRA..IRC_REG_M",
			.id_reg = 0x0A, .id_len = 3, .id_value = { 'H', '4', '3' },
			.autoinc = 0x00, .status_reg = 0x09, .status_ready = 0x01,
			.out_reg = 0x03, .out_axis = { 0, 2, 1 }, .out_big_endian = true,
			.out_shift = 0, .raw_min = -2048, .raw_max = 2047,
			.has_overflow_code = true, .overflow_code = -4096,
			.rates = dlhc_mag_rates, .rate_count = ARRAY_LEN(dlhc_mag_rates),
			.scales = dlhc_mag_scales, .scale_count = ARRAY_LEN(dlhc_mag_scales),
			.ctrl = dlhc_mag_ctrl, .ctrl_count = ARRAY_LEN(dlhc_mag_ctrl),
		},
	},
	/* TEMP_OUT_H_M (31h) = TEMP[11:4], TEMP_OUT_L_M (32h) bits 7:4 = TEMP[3:0]
	 * 8 LSB/degC (DLHC temperature sensor characteristics); enabled by CRA_REG_M TEMP_EN. The
	 * datasheet gives no offset, so only changes are meaningful. The mag's pointer goes
	 * from 31h to 00h (5.1.3: "12 or higher" -> 00h), so the bytes are read one at a time. */
	.temp = { .present = true, .sensor = LSM303_SENSOR_MAG, .reg = 0x31, .burst = false,
		  .big_endian = true,
		  .shift = 4, .c_per_lsb = 1.0 / 8.0, .offset_c = 0.0, .absolute = false },
};

static const struct lsm303_part part_agr = {
	.id = LSM303_PART_AGR,
	.name = "lsm303agr",
	.display_name = "LSM303AGR",
	.sensor = {
		[LSM303_SENSOR_ACCEL] = LSM303_ACCEL_DESC(agr_accel_scales, agr_accel_ctrl),
		/* Address 0011110b (AGR 6.1.1), WHO_AM_I_M (4Fh) = 0x40. The mag
		 * auto-increments without SUB bit 7 (the accel rule does not apply to it).
		 * STATUS_REG_M (67h) Zyxda bit 3 (Zyxor bit 7: overwritten unread) precedes
		 * OUTX_L_REG_M (68h): one burst reads
		 * status then X, Y, Z, little-endian 16-bit two's complement. No overflow code,
		 * and the datasheet does not say where the output clips (+-50 gauss nominal is
		 * beyond 16 bits at 1.5 mgauss/LSB): +-32767 and -32768 all count as a rail. */
		[LSM303_SENSOR_MAG] = {
			.name = "magnetometer", .addr = 0x1E, .id_name = "WHO_AM_I_M",
			.id_reg = 0x4F, .id_len = 1, .id_value = { 0x40 },
			.autoinc = 0x00, .status_reg = 0x67, .status_ready = 0x08,
			.status_overrun = 0x80,
			.out_reg = 0x68, .out_axis = { 0, 1, 2 }, .out_big_endian = false,
			.out_shift = 0, .raw_min = -INT16_MAX, .raw_max = INT16_MAX,
			.has_overflow_code = false,
			.rates = agr_mag_rates, .rate_count = ARRAY_LEN(agr_mag_rates),
			.scales = agr_mag_scales, .scale_count = ARRAY_LEN(agr_mag_scales),
			.ctrl = agr_mag_ctrl, .ctrl_count = ARRAY_LEN(agr_mag_ctrl),
		},
	},
	/* OUT_TEMP_L_A (0Ch), OUT_TEMP_H_A (0Dh), little-endian, left-justified two's
	 * complement: 1 digit/degC at 8 bits (AGR temperature sensor characteristics, TSDr), i.e. 256 per degC in the
	 * 16-bit word, 0 at the nominal 25 degC (the offset is not trimmed per part). */
	.temp = { .present = true, .sensor = LSM303_SENSOR_ACCEL, .reg = 0x0C, .burst = true,
		  .big_endian = false,
		  .shift = 0, .c_per_lsb = 1.0 / 256.0, .offset_c = 25.0, .absolute = true },
};

static const struct lsm303_part *const all_parts[] = { &part_dlhc, &part_agr };

const char *lsm303_part_name(enum lsm303_part_id id)
{
	switch (id) {
	case LSM303_PART_AUTO:
		return "auto";
	case LSM303_PART_DLHC:
		return part_dlhc.name;
	case LSM303_PART_AGR:
		return part_agr.name;
	}
	return "unknown";
}

int lsm303_part_parse(const char *name, enum lsm303_part_id *out)
{
	if (!name)
		return -EINVAL;
	if (!strcasecmp(name, "auto")) {
		*out = LSM303_PART_AUTO;
		return 0;
	}
	for (size_t i = 0; i < ARRAY_LEN(all_parts); i++) {
		if (!strcasecmp(name, all_parts[i]->name)) {
			*out = all_parts[i]->id;
			return 0;
		}
	}
	return -EINVAL;
}

const struct lsm303_part *lsm303_part_get(enum lsm303_part_id id)
{
	for (size_t i = 0; i < ARRAY_LEN(all_parts); i++)
		if (all_parts[i]->id == id)
			return all_parts[i];
	return NULL;
}

const struct lsm303_part *const *lsm303_part_all(size_t *count)
{
	*count = ARRAY_LEN(all_parts);
	return all_parts;
}

size_t lsm303_part_rate_pick(const struct lsm303_sensor_desc *s, double hz)
{
	for (size_t i = 0; i < s->rate_count; i++)
		if (s->rates[i].hz >= hz * (1.0 - 1e-9))
			return i;
	return s->rate_count - 1;
}

size_t lsm303_part_scale_pick(const struct lsm303_sensor_desc *s, double full_scale)
{
	for (size_t i = 0; i < s->scale_count; i++)
		if (s->scales[i].full_scale >= full_scale * (1.0 - 1e-9))
			return i;
	return s->scale_count - 1;
}

static uint8_t field_put(uint8_t mask, uint8_t code)
{
	if (!mask)
		return 0;
	return (uint8_t)((code << __builtin_ctz(mask)) & mask);
}

uint8_t lsm303_part_ctrl_value(const struct lsm303_ctrl *c, uint8_t rate_code, uint8_t scale_code,
			       bool option)
{
	return (uint8_t)(c->fixed | field_put(c->rate_mask, rate_code) |
			 field_put(c->scale_mask, scale_code) | (option ? c->option_mask : 0));
}

_Static_assert(ARRAY_LEN(dlhc_accel_ctrl) <= LSM303_CTRL_MAX, "LSM303_CTRL_MAX too small");
_Static_assert(ARRAY_LEN(agr_accel_ctrl) <= LSM303_CTRL_MAX, "LSM303_CTRL_MAX too small");
_Static_assert(ARRAY_LEN(dlhc_mag_ctrl) <= LSM303_CTRL_MAX, "LSM303_CTRL_MAX too small");
_Static_assert(ARRAY_LEN(agr_mag_ctrl) <= LSM303_CTRL_MAX, "LSM303_CTRL_MAX too small");
