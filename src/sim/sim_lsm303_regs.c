/* sim_lsm303_regs: register maps and control-field encodings (see sim_lsm303_regs.h). */
#include "headingd/sim/sim_lsm303_regs.h"

#include <math.h>
#include <string.h>

#include "headingd/base/vec3.h"

static void reg(struct sim_reg_map *m, uint8_t addr, enum sim_reg_kind kind, uint8_t reset, uint8_t write_mask)
{
	m->kind[addr] = (uint8_t)kind;
	m->reset[addr] = reset;
	m->write_mask[addr] = kind == SIM_REG_RW ? write_mask : 0;
}

static void regs_range(struct sim_reg_map *m, uint8_t first, uint8_t last, enum sim_reg_kind kind, uint8_t reset)
{
	for (unsigned a = first; a <= last; a++)
		reg(m, (uint8_t)a, kind, reset, 0xFF);
}

/* Accelerometer: DLHC Table 17 / AGR Table 26. WHO_AM_I_A reads 0x33 on both (the
 * DLHC datasheet lists 0x0F as reserved, but the die is the same family and answers
 * 0x33, which is how drivers tell it from other parts at 0x19). */
static void map_accel(enum sim_part part, struct sim_reg_map *m)
{
	bool agr = part == SIM_PART_LSM303AGR;

	reg(m, SIM_REG_WHO_AM_I_A, SIM_REG_RO, 0x33, 0);
	if (agr) {
		reg(m, SIM_REG_STATUS_REG_AUX_A, SIM_REG_RO, 0x00, 0);
		reg(m, SIM_REG_OUT_TEMP_L_A, SIM_REG_RO, 0x00, 0);
		reg(m, SIM_REG_OUT_TEMP_H_A, SIM_REG_RO, 0x00, 0);
		reg(m, 0x0E, SIM_REG_RO, 0x00, 0); /* INT_COUNTER_REG_A */
		reg(m, SIM_REG_TEMP_CFG_REG_A, SIM_REG_RW, 0x00, 0xC0);
	}
	reg(m, SIM_REG_CTRL_REG1_A, SIM_REG_RW, 0x07, 0xFF);   /* DLHC 8.1.1: default 0x07 */
	regs_range(m, 0x21, 0x23, SIM_REG_RW, 0x00);           /* CTRL_REG2..4_A */
	/* CTRL_REG4_A bits 2:1 must be 0 on the DLHC; AGR bit 0 is SPI mode */
	m->write_mask[SIM_REG_CTRL_REG4_A] = 0xF9;
	reg(m, SIM_REG_CTRL_REG5_A, SIM_REG_RW, 0x00, 0xCF);
	reg(m, 0x25, SIM_REG_RW, 0x00, 0xFA);                  /* CTRL_REG6_A */
	reg(m, 0x26, SIM_REG_RW, 0x00, 0xFF);                  /* REFERENCE_A */
	reg(m, SIM_REG_STATUS_REG_A, SIM_REG_RO, 0x00, 0);
	regs_range(m, SIM_REG_OUT_X_L_A, SIM_REG_OUT_X_L_A + 5, SIM_REG_RO, 0x00);
	reg(m, 0x2E, SIM_REG_RW, 0x00, 0xFF);                  /* FIFO_CTRL_REG_A */
	reg(m, SIM_REG_FIFO_SRC_REG_A, SIM_REG_RO, 0x20, 0);   /* EMPTY set: FIFO unused */
	reg(m, 0x30, SIM_REG_RW, 0x00, 0xFF);                  /* INT1_CFG_A */
	reg(m, 0x31, SIM_REG_RO, 0x00, 0);                     /* INT1_SRC_A */
	regs_range(m, 0x32, 0x34, SIM_REG_RW, 0x00);           /* INT1_THS, INT1_DURATION, INT2_CFG */
	reg(m, 0x35, SIM_REG_RO, 0x00, 0);                     /* INT2_SRC_A */
	regs_range(m, 0x36, 0x38, SIM_REG_RW, 0x00);           /* INT2_THS, INT2_DURATION, CLICK_CFG */
	reg(m, 0x39, SIM_REG_RO, 0x00, 0);                     /* CLICK_SRC_A */
	regs_range(m, 0x3A, 0x3D, SIM_REG_RW, 0x00);           /* CLICK_THS .. TIME_WINDOW */
	if (agr)
		regs_range(m, 0x3E, 0x3F, SIM_REG_RW, 0x00);   /* ACT_THS_A, ACT_DUR_A */
}

/* DLHC magnetometer: Table 17 and 8.2. Reset values: CRA 0x10 (15 Hz), CRB 0x20
 * (+-1.3 gauss), MR 0x03 (sleep); IRA/IRB/IRC = 'H', '4', '3'. */
static void map_dlhc_mag(struct sim_reg_map *m)
{
	reg(m, SIM_REG_CRA_REG_M, SIM_REG_RW, 0x10, 0x9C);
	reg(m, SIM_REG_CRB_REG_M, SIM_REG_RW, 0x20, 0xE0);
	reg(m, SIM_REG_MR_REG_M, SIM_REG_RW, 0x03, 0x03);
	regs_range(m, SIM_REG_OUT_X_H_M, SIM_REG_OUT_X_H_M + 5, SIM_REG_RO, 0x00);
	reg(m, SIM_REG_SR_REG_M, SIM_REG_RO, 0x00, 0);
	reg(m, SIM_REG_IRA_REG_M, SIM_REG_RO, 0x48, 0);
	reg(m, SIM_REG_IRA_REG_M + 1, SIM_REG_RO, 0x34, 0);
	reg(m, SIM_REG_IRA_REG_M + 2, SIM_REG_RO, 0x33, 0);
	reg(m, SIM_REG_TEMP_OUT_H_M, SIM_REG_RO, 0x00, 0);
	reg(m, SIM_REG_TEMP_OUT_L_M, SIM_REG_RO, 0x00, 0);
}

/* AGR magnetometer: Table 26 and 8.2. CFG_REG_A_M resets to 0x03 (idle),
 * INT_CTRL_REG_M to 0xE0, WHO_AM_I_M = 0x40. */
static void map_agr_mag(struct sim_reg_map *m)
{
	regs_range(m, SIM_REG_OFFSET_X_REG_L_M, SIM_REG_OFFSET_X_REG_L_M + 5, SIM_REG_RW, 0x00);
	reg(m, SIM_REG_WHO_AM_I_M, SIM_REG_RO, 0x40, 0);
	reg(m, SIM_REG_CFG_REG_A_M, SIM_REG_RW, 0x03, 0xFF);
	reg(m, SIM_REG_CFG_REG_B_M, SIM_REG_RW, 0x00, 0x1F);
	reg(m, SIM_REG_CFG_REG_C_M, SIM_REG_RW, 0x00, 0x7B);
	reg(m, 0x63, SIM_REG_RW, 0xE0, 0xE7);                  /* INT_CTRL_REG_M */
	reg(m, 0x64, SIM_REG_RO, 0x00, 0);                     /* INT_SOURCE_REG_M */
	regs_range(m, 0x65, 0x66, SIM_REG_RW, 0x00);           /* INT_THS_L/H_REG_M */
	reg(m, SIM_REG_STATUS_REG_M, SIM_REG_RO, 0x00, 0);
	regs_range(m, SIM_REG_OUTX_L_REG_M, SIM_REG_OUTX_L_REG_M + 5, SIM_REG_RO, 0x00);
}

bool sim_lsm303_regs_map(enum sim_part part, bool mag, struct sim_reg_map *out)
{
	memset(out, 0, sizeof(*out));
	switch (part) {
	case SIM_PART_LSM303DLHC:
		if (mag)
			map_dlhc_mag(out);
		else
			map_accel(part, out);
		return true;
	case SIM_PART_LSM303AGR:
		if (mag)
			map_agr_mag(out);
		else
			map_accel(part, out);
		return true;
	case SIM_PART_FOREIGN:
	default:
		if (mag)
			return false;
		/* Some other accelerometer at 0x19: only its identity is modelled. */
		reg(out, SIM_REG_WHO_AM_I_A, SIM_REG_RO, 0x44, 0);
		return true;
	}
}

/* DLHC Table 20 / AGR Table 31: ODR[3:0]. Code 8 exists in low-power only, code 9 is
 * 1.344 kHz (normal/HR) or 5.376 kHz (low-power); codes 10..15 are not allowed. */
double sim_lsm303_regs_accel_odr_hz(uint8_t ctrl_reg1)
{
	static const double odr_hz[8] = { 0.0, 1.0, 10.0, 25.0, 50.0, 100.0, 200.0, 400.0 };
	unsigned code = ctrl_reg1 >> 4;
	bool lp = (ctrl_reg1 & 0x08) != 0;

	if (code < 8)
		return odr_hz[code];
	if (code == 8)
		return lp ? 1620.0 : 0.0;
	if (code == 9)
		return lp ? 5376.0 : 1344.0;
	return 0.0;
}

/* AGR Table 12 (operating mode: LPen in CTRL_REG1_A, HR in CTRL_REG4_A; both set is
 * not allowed, taken as low-power here). The DLHC has the same bits. */
int sim_lsm303_regs_accel_bits(uint8_t ctrl_reg1, uint8_t ctrl_reg4)
{
	if (ctrl_reg1 & 0x08)
		return 8;
	if (ctrl_reg4 & 0x08)
		return 12;
	return 10;
}

double sim_lsm303_regs_accel_mg_per_lsb(enum sim_part part, uint8_t ctrl_reg1, uint8_t ctrl_reg4)
{
	/* DLHC Table 3 "So": 1/2/4/12 mg/LSB (12-bit); the datasheet gives no separate
	 * figures for the other modes: 4x per LSB at 10 bit, 16x at 8 bit.
	 * AGR Table 3 "So" lists all three modes. */
	static const double dlhc_hr[4] = { 1.0, 2.0, 4.0, 12.0 };
	static const double agr[3][4] = {
		{ 0.98, 1.95, 3.9, 11.72 },     /* high resolution, 12 bit */
		{ 3.9, 7.82, 15.63, 46.9 },     /* normal, 10 bit */
		{ 15.63, 31.26, 62.52, 187.58 }, /* low power, 8 bit */
	};
	unsigned fs = (ctrl_reg4 >> 4) & 3;
	int bits = sim_lsm303_regs_accel_bits(ctrl_reg1, ctrl_reg4);
	int mode = bits == 12 ? 0 : bits == 10 ? 1 : 2;

	if (part == SIM_PART_LSM303AGR)
		return agr[mode][fs];
	return dlhc_hr[fs] * (mode == 0 ? 1.0 : mode == 1 ? 4.0 : 16.0);
}

double sim_lsm303_regs_accel_full_scale_g(uint8_t ctrl_reg4)
{
	static const double fs_g[4] = { 2.0, 4.0, 8.0, 16.0 };

	return fs_g[(ctrl_reg4 >> 4) & 3];
}

double sim_lsm303_regs_mag_odr_hz(enum sim_part part, uint8_t odr_reg)
{
	/* DLHC Table 72: DO[2:0] in CRA_REG_M bits 4:2. AGR Table 93: ODR[1:0] in
	 * CFG_REG_A_M bits 3:2. */
	static const double dlhc_hz[8] = { 0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0, 220.0 };
	static const double agr_hz[4] = { 10.0, 20.0, 50.0, 100.0 };

	if (part == SIM_PART_LSM303AGR)
		return agr_hz[(odr_reg >> 2) & 3];
	return dlhc_hz[(odr_reg >> 2) & 7];
}

void sim_lsm303_regs_dlhc_gain(uint8_t crb, double *xy_lsb_per_gauss, double *z_lsb_per_gauss)
{
	/* DLHC Table 75: GN[2:0] = 1..7. GN = 0 is not listed; the part is taken to
	 * behave as GN = 1 (+-1.3 gauss). */
	static const double xy[8] = { 1100, 1100, 855, 670, 450, 400, 330, 230 };
	static const double z[8] = { 980, 980, 760, 600, 400, 355, 295, 205 };
	unsigned gn = (crb >> 5) & 7;

	*xy_lsb_per_gauss = xy[gn];
	*z_lsb_per_gauss = z[gn];
}

/* ---- output encoding: pure functions of the control registers and the truth ---- */

static void put16(uint8_t *regs, uint8_t lo_addr, uint8_t hi_addr, int32_t value)
{
	uint16_t u = (uint16_t)((uint32_t)value & 0xFFFFu);

	regs[lo_addr] = (uint8_t)(u & 0xFF);
	regs[hi_addr] = (uint8_t)(u >> 8);
}

static int32_t clampi(long v, long lo, long hi)
{
	return (int32_t)(v < lo ? lo : v > hi ? hi : v);
}

/* Accelerometer outputs: DLHC 8.1.1/8.1.4, AGR 8.20-8.25: right-justified counts of
 * 8/10/12 bits placed left-justified in 16, little-endian (big-endian with BLE). */
void sim_lsm303_regs_encode_accel(enum sim_part part, uint8_t regs[SIM_REG_COUNT],
				  const struct sim_world_state *truth, bool overrun)
{
	uint8_t c1 = regs[SIM_REG_CTRL_REG1_A], c4 = regs[SIM_REG_CTRL_REG4_A];
	int bits = sim_lsm303_regs_accel_bits(c1, c4);
	double mg_per_lsb = sim_lsm303_regs_accel_mg_per_lsb(part, c1, c4);
	double fs_g = sim_lsm303_regs_accel_full_scale_g(c4);
	long code_max = (1L << (bits - 1)) - 1, code_min = -(1L << (bits - 1));
	bool ble = (c4 & 0x40) != 0;
	uint8_t status = 0;

	/* The 16 g range codes go to ~24 g (12 mg/LSB * 2048): the sensing element clips
	 * at full scale first. Lower ranges clip at the code limits. */
	if (fs_g >= 16.0) {
		code_max = (long)(fs_g * 1000.0 / mg_per_lsb);
		code_min = -code_max;
	}
	for (int i = 0; i < 3; i++) {
		uint8_t lo = (uint8_t)(SIM_REG_OUT_X_L_A + 2 * i), hi = (uint8_t)(lo + 1);
		int32_t counts = 0;

		if (c1 & (1u << i)) {
			double mg = truth->accel_mps2[i] / STANDARD_GRAVITY_MPS2 * 1000.0;

			counts = clampi(lround(mg / mg_per_lsb), code_min, code_max);
			status |= (uint8_t)(1u << i);
			if (overrun)
				status |= (uint8_t)(0x10u << i);
		}
		if (ble)
			put16(regs, hi, lo, counts * (1 << (16 - bits)));
		else
			put16(regs, lo, hi, counts * (1 << (16 - bits)));
	}
	if (status & 0x07)
		status |= 0x08;
	if (status & 0x70)
		status |= 0x80;
	regs[SIM_REG_STATUS_REG_A] = status;

	/* AGR temperature (8.2, 8.5): with TEMP_EN = 11, OUT_TEMP is two's complement,
	 * left-justified, 0 at 25 C; 10-bit at 4 LSB/C (1 LSB/C in the high byte). */
	if (part == SIM_PART_LSM303AGR && (regs[SIM_REG_TEMP_CFG_REG_A] & 0xC0) == 0xC0) {
		int32_t t = clampi(lround((truth->temperature_c - 25.0) * 4.0), -512, 511);
		uint8_t aux = regs[SIM_REG_STATUS_REG_AUX_A];

		put16(regs, SIM_REG_OUT_TEMP_L_A, SIM_REG_OUT_TEMP_H_A, t * 64);
		regs[SIM_REG_STATUS_REG_AUX_A] = (uint8_t)(0x04 | ((aux & 0x04) ? 0x40 : 0x00));
	}
}

/* DLHC magnetometer outputs (8.2.4-8.2.5, Table 75): X, Z, Y, high byte first,
 * 12-bit two's complement -2048..2047; an axis out of range reads -4096. */
void sim_lsm303_regs_encode_dlhc_mag(uint8_t regs[SIM_REG_COUNT], const struct sim_world_state *truth)
{
	static const uint8_t hi_addr[3] = { 0x03, 0x07, 0x05 }; /* X, Y, Z */
	double gain_xy, gain_z;

	sim_lsm303_regs_dlhc_gain(regs[SIM_REG_CRB_REG_M], &gain_xy, &gain_z);
	for (int i = 0; i < 3; i++) {
		double gauss = truth->mag_ut[i] / 100.0;
		long counts = lround(gauss * (i == 2 ? gain_z : gain_xy));

		if (counts < -2048 || counts > 2047)
			counts = -4096;
		put16(regs, (uint8_t)(hi_addr[i] + 1), hi_addr[i], (int32_t)counts);
	}
	regs[SIM_REG_SR_REG_M] = 0x01; /* DRDY */

	/* TEMP_OUT_H/L_M (8.2.9-8.2.10): 12-bit left-justified, 8 LSB/C. The datasheet
	 * gives no zero point; the simulator reads 0 at 25 C. Only with TEMP_EN. */
	if (regs[SIM_REG_CRA_REG_M] & 0x80) {
		int32_t t = clampi(lround((truth->temperature_c - 25.0) * 8.0), -2048, 2047);

		put16(regs, SIM_REG_TEMP_OUT_L_M, SIM_REG_TEMP_OUT_H_M, t * 16);
	}
}

/* AGR magnetometer outputs (8.x OUTX_L_REG_M..): little-endian X, Y, Z (big-endian
 * with BLE), 1.5 mgauss/LSB, minus the OFFSET_x_REG_M hard-iron offsets. */
void sim_lsm303_regs_encode_agr_mag(const struct sim_params *p, uint8_t regs[SIM_REG_COUNT],
				    const struct sim_world_state *truth, bool overrun)
{
	uint8_t cfg_a = regs[SIM_REG_CFG_REG_A_M];
	bool off_canc = (regs[SIM_REG_CFG_REG_B_M] & 0x02) != 0;
	bool ble = (regs[SIM_REG_CFG_REG_C_M] & 0x08) != 0;

	for (int i = 0; i < 3; i++) {
		uint8_t lo = (uint8_t)(SIM_REG_OUTX_L_REG_M + 2 * i), hi = (uint8_t)(lo + 1);
		uint8_t off_lo = (uint8_t)(SIM_REG_OFFSET_X_REG_L_M + 2 * i);
		int16_t offset = (int16_t)(uint16_t)(regs[off_lo] | (regs[off_lo + 1] << 8));
		double ut = truth->mag_ut[i];
		int32_t counts;

		if (!off_canc)
			ut += p->agr_zero_offset_ut[i];
		if (!(cfg_a & 0x80))
			ut += p->agr_uncomp_tempco_ut_per_c * (truth->temperature_c - 25.0);
		counts = clampi(lround(ut * 10.0 / 1.5) - offset, -32767, 32767);
		if (ble)
			put16(regs, hi, lo, counts);
		else
			put16(regs, lo, hi, counts);
	}
	regs[SIM_REG_STATUS_REG_M] = (uint8_t)(overrun ? 0xFF : 0x0F);
}
