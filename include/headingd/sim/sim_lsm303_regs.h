/* sim_lsm303_regs: the register maps of the simulated parts (addresses, reset values,
 * which registers are writable) and the encodings of their control fields, as tables.
 *
 * Sources: LSM303DLHC datasheet DocID018771 section 7 (register mapping, Table 17)
 * and sections 8.1-8.3 (register description); LSM303AGR datasheet DocID027765 Rev 9 (2016)
 * section 7 (Table 26) and sections 8.1-8.2. Register addresses are 7-bit. */
#ifndef HEADINGD_SIM_LSM303_REGS_H
#define HEADINGD_SIM_LSM303_REGS_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/sim/sim_world.h"

/* Accelerometer (0x19), both parts. */
#define SIM_REG_STATUS_REG_AUX_A 0x07 /* AGR: TOR bit 6, TDA bit 2 */
#define SIM_REG_OUT_TEMP_L_A 0x0C     /* AGR */
#define SIM_REG_OUT_TEMP_H_A 0x0D     /* AGR */
#define SIM_REG_WHO_AM_I_A 0x0F
#define SIM_REG_TEMP_CFG_REG_A 0x1F   /* AGR: TEMP_EN[1:0] bits 7:6 */
#define SIM_REG_CTRL_REG1_A 0x20      /* ODR[3:0] 7:4, LPen 3, Zen 2, Yen 1, Xen 0 */
#define SIM_REG_CTRL_REG4_A 0x23      /* BDU 7, BLE 6, FS[1:0] 5:4, HR 3 */
#define SIM_REG_CTRL_REG5_A 0x24      /* BOOT 7 */
#define SIM_REG_STATUS_REG_A 0x27     /* ZYXOR 7, ZOR..XOR 6:4, ZYXDA 3, ZDA..XDA 2:0 */
#define SIM_REG_OUT_X_L_A 0x28        /* ..0x2D: X, Y, Z little-endian */
#define SIM_REG_FIFO_SRC_REG_A 0x2F

/* LSM303DLHC magnetometer (0x1E). */
#define SIM_REG_CRA_REG_M 0x00        /* TEMP_EN 7, DO[2:0] 4:2 */
#define SIM_REG_CRB_REG_M 0x01        /* GN[2:0] 7:5 */
#define SIM_REG_MR_REG_M 0x02         /* MD[1:0] 1:0 */
#define SIM_REG_OUT_X_H_M 0x03        /* ..0x08: X, Z, Y, high byte first */
#define SIM_REG_SR_REG_M 0x09         /* LOCK 1, DRDY 0 */
#define SIM_REG_IRA_REG_M 0x0A
#define SIM_REG_TEMP_OUT_H_M 0x31
#define SIM_REG_TEMP_OUT_L_M 0x32

/* LSM303AGR magnetometer (0x1E). */
#define SIM_REG_OFFSET_X_REG_L_M 0x45 /* ..0x4A: hard-iron offsets, 1.5 mG/LSB */
#define SIM_REG_WHO_AM_I_M 0x4F
#define SIM_REG_CFG_REG_A_M 0x60      /* COMP_TEMP_EN 7, REBOOT 6, SOFT_RST 5, LP 4, ODR 3:2, MD 1:0 */
#define SIM_REG_CFG_REG_B_M 0x61      /* OFF_CANC 1 */
#define SIM_REG_CFG_REG_C_M 0x62      /* BDU 4, BLE 3 */
#define SIM_REG_STATUS_REG_M 0x67     /* Zyxor 7, zor..xor 6:4, Zyxda 3, zda..xda 2:0 */
#define SIM_REG_OUTX_L_REG_M 0x68     /* ..0x6D: X, Y, Z little-endian */

#define SIM_REG_COUNT 128

enum sim_reg_kind {
	SIM_REG_ABSENT = 0, /* reserved: reads 0, writes ignored */
	SIM_REG_RW,
	SIM_REG_RO,
};

/* One device's register file description: kind, reset value and writable bits. */
struct sim_reg_map {
	uint8_t kind[SIM_REG_COUNT];
	uint8_t reset[SIM_REG_COUNT];
	uint8_t write_mask[SIM_REG_COUNT];
};

/* Fill *out for the accelerometer (mag = false, address 0x19) or the magnetometer
 * (mag = true, 0x1E) of part. Returns false when the part has no such device
 * (SIM_PART_FOREIGN's magnetometer). */
bool sim_lsm303_regs_map(enum sim_part part, bool mag, struct sim_reg_map *out);

/* Accelerometer ODR in Hz from CTRL_REG1_A (0 = power-down or reserved code). */
double sim_lsm303_regs_accel_odr_hz(uint8_t ctrl_reg1);

/* Accelerometer resolution in bits (8 low-power, 10 normal, 12 high-resolution). */
int sim_lsm303_regs_accel_bits(uint8_t ctrl_reg1, uint8_t ctrl_reg4);

/* Accelerometer sensitivity in mg per LSB of the right-justified count at that
 * resolution, and the full scale in g. */
double sim_lsm303_regs_accel_mg_per_lsb(enum sim_part part, uint8_t ctrl_reg1, uint8_t ctrl_reg4);
double sim_lsm303_regs_accel_full_scale_g(uint8_t ctrl_reg4);

/* Magnetometer ODR in Hz from the ODR field (DLHC CRA_REG_M, AGR CFG_REG_A_M). */
double sim_lsm303_regs_mag_odr_hz(enum sim_part part, uint8_t odr_reg);

/* DLHC gain in LSB/gauss from CRB_REG_M for X/Y and for Z. */
void sim_lsm303_regs_dlhc_gain(uint8_t crb, double *xy_lsb_per_gauss, double *z_lsb_per_gauss);

/* Encode one new sample into the output (and status) registers as the part does,
 * reading the configuration from the same register file. overrun: the previous
 * sample was not read (sets the xOR bits). */
void sim_lsm303_regs_encode_accel(enum sim_part part, uint8_t regs[SIM_REG_COUNT],
				  const struct sim_world_state *truth, bool overrun);
void sim_lsm303_regs_encode_dlhc_mag(uint8_t regs[SIM_REG_COUNT], const struct sim_world_state *truth);
/* p: the AGR zero-gauss offset and uncompensated temperature drift. */
void sim_lsm303_regs_encode_agr_mag(const struct sim_params *p, uint8_t regs[SIM_REG_COUNT],
				    const struct sim_world_state *truth, bool overrun);

#endif
