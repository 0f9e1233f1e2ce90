/* sim_lsm303: a register-level LSM303 (DLHC or AGR) behind the bus interface.
 *
 * Not a mock of the driver: it holds each part's register file, reacts to control
 * register writes (ODR, range/gain, mode), applies the part's auto-increment and
 * address-wrap rules, sets status/data-ready bits, and encodes outputs in the part's
 * order, endianness and saturation behaviour. Output values come from sim_world.
 * Register facts: include/headingd/sim/sim_lsm303_regs.h (datasheet sections cited there).
 *
 * Behaviour a driver sees (addresses 0x19 accel, 0x1E mag; any other -ENXIO):
 * - Reset state: accel CTRL_REG1_A = 0x07 (power-down), DLHC MR_REG_M = 0x03 (sleep),
 *   AGR CFG_REG_A_M = 0x03 (idle): nothing samples until the driver configures it.
 * - Samples appear at t0 + k/ODR, t0 = the time of the write that set the rate; a
 *   read sees the latest one. Status: accel STATUS_REG_A ZYXDA/xDA set per new sample,
 *   ZYXOR/xOR when a sample replaced unread data; per-axis bits clear once both bytes
 *   of the axis were read. AGR STATUS_REG_M the same. DLHC SR_REG_M DRDY clears once
 *   all six output bytes were read; LOCK (bit 1) is set while only some were, and the
 *   outputs do not update while locked. With BDU (accel CTRL_REG4_A bit 7, AGR
 *   CFG_REG_C_M bit 4) outputs do not update while an axis is half read.
 * - Multi-byte reads: accel auto-increments only with sub-address bit 7 (0x28|0x80),
 *   else returns the same register len times. DLHC mag: the pointer goes 08 -> 03 and
 *   from >= 0x0C to 0x00 (DocID018771 5.1.3), so read TEMP_OUT_H_M/L_M (0x31/0x32)
 *   with two single-byte reads. AGR mag: always increments (bit 7 ignored).
 * - Outputs: accel counts of 12 (HR) / 10 (normal) / 8 (LPen) bits, left-justified,
 *   little-endian (BLE: big), clipped at the code limits (at +-16 g on the 16 g range).
 *   DLHC mag X, Z, Y high byte first, -4096 for an axis out of -2048..2047. AGR mag
 *   X, Y, Z little-endian, 1.5 mG/LSB, clipped at +-32767, minus OFFSET_x_REG_M.
 * - Temperature: DLHC TEMP_OUT_H_M/L_M with CRA_REG_M TEMP_EN: 12-bit left-justified,
 *   8 LSB/C, 0 = 25 C (the datasheet gives no zero point: the sim's choice).
 *   AGR OUT_TEMP_L_A/H_A with TEMP_CFG_REG_A = 0xC0: 10-bit left-justified,
 *   4 LSB/C (high byte 1 LSB/C), 0 = 25 C; STATUS_REG_AUX_A TDA.
 * - Single mode (DLHC MR = 1, AGR MD = 01): one sample 1/ODR after the write, then
 *   MD reads back 11 (idle).
 * - Faults (scheduled in sim_params or injected; when they happen is sim_fault_schedule's,
 *   what they do is here): NACK every transfer -EREMOTEIO,
 *   ABSENT -ENXIO, EIO -EIO (both addresses); STUCK: transfers succeed, outputs freeze
 *   and the status registers report new data on every read (data-ready set, LOCK clear);
 *   RESET: at its start all registers return to
 *   their reset values (so sampling stops until the driver configures the part again).
 * - SIM_PART_FOREIGN: 0x19 answers WHO_AM_I_A = 0x44 and nothing else; 0x1E -ENXIO. */
#ifndef HEADINGD_SIM_LSM303_H
#define HEADINGD_SIM_LSM303_H

#include <stdint.h>

#include "headingd/sensor/bus.h"
#include "headingd/sim/sim_world.h"

struct sim_lsm303;

/* Clock the simulator runs on. VIRTUAL: time only moves with sim_lsm303_set_time
 * (tests). MONOTONIC: seconds of CLOCK_MONOTONIC since creation (the daemon). */
enum sim_clock {
	SIM_CLOCK_VIRTUAL,
	SIM_CLOCK_MONOTONIC,
};

struct sim_lsm303 *sim_lsm303_create(const struct sim_params *params, enum sim_clock clock);
void sim_lsm303_destroy(struct sim_lsm303 *sim);

/* Fill *bus with hooks into this simulator (bus->name = "sim"). bus_close() on it
 * does not destroy the simulator. */
void sim_lsm303_bus(struct sim_lsm303 *sim, struct bus *bus);

/* VIRTUAL clock: move to t_s (monotonic: earlier times are ignored; samples due by
 * then are latched, so peek sees them). No effect on a MONOTONIC simulator. */
void sim_lsm303_set_time(struct sim_lsm303 *sim, double t_s);
double sim_lsm303_time(const struct sim_lsm303 *sim);

/* Ground truth of the samples currently latched in the output registers: the accel
 * fields (accel_mps2, accel_clean_mps2) from the accelerometer's latched sample, the
 * rest (mag fields, temperature, disruptor_on) from the magnetometer's; t_s and the pose
 * from whichever was latched later. Before any sample: the world at the current time. */
void sim_lsm303_truth(const struct sim_lsm303 *sim, struct sim_world_state *out);

/* The world state latched with the current outputs of one device (addr 0x19 or 0x1E): its
 * own quantities (accel_* for 0x19; mag_*, disruptor_on for 0x1E) with t_s, the pose,
 * declination and temperature, the other device's members zero (sim_lsm303_truth joins
 * both); the whole world now if that device has not sampled yet. */
void sim_lsm303_truth_of(const struct sim_lsm303 *sim, uint8_t addr, struct sim_world_state *out);

/* The world state of the outputs of one device as they were last read over the bus (what a
 * driver that just read them holds), even if a later access latched a newer sample; as
 * sim_lsm303_truth_of before any read. */
void sim_lsm303_truth_read(const struct sim_lsm303 *sim, uint8_t addr, struct sim_world_state *out);

/* Test access: read a register without side effects (no status clearing).
 * addr is 0x19 (accel) or 0x1E (mag). */
uint8_t sim_lsm303_peek(const struct sim_lsm303 *sim, uint8_t addr, uint8_t reg);

/* Force a fault now for duration_s seconds of sim time (it takes precedence over the
 * scheduled one while active). RESET takes effect immediately. */
void sim_lsm303_inject_fault(struct sim_lsm303 *sim, enum sim_fault fault, double duration_s);

/* Replace the world parameters (e.g. switch motion) keeping the register state. The
 * part cannot change (it stays the one the simulator was created with). */
void sim_lsm303_set_params(struct sim_lsm303 *sim, const struct sim_params *params);

/* Counters for tests: transfers seen, transfers failed by faults. */
struct sim_lsm303_counters {
	unsigned long reads, writes, faulted;
};
void sim_lsm303_counters(const struct sim_lsm303 *sim, struct sim_lsm303_counters *out);

#endif
