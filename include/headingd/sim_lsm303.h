/* sim_lsm303: a register-level LSM303 (DLHC or AGR) behind the bus interface.
 *
 * Not a mock of the driver: it holds each part's register file, reacts to control
 * register writes (ODR, range/gain, mode), applies the part's auto-increment and
 * address-wrap rules, sets status/data-ready bits, and encodes outputs in the part's
 * order, endianness and saturation behaviour. Output values come from sim_world. */
#ifndef HEADINGD_SIM_LSM303_H
#define HEADINGD_SIM_LSM303_H

#include <stdint.h>

#include "headingd/bus.h"
#include "headingd/sim_world.h"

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

/* VIRTUAL clock: move to t_s (monotonic; new samples appear at the configured ODR). */
void sim_lsm303_set_time(struct sim_lsm303 *sim, double t_s);
double sim_lsm303_time(const struct sim_lsm303 *sim);

/* Ground truth of the sample currently latched in the output registers. */
void sim_lsm303_truth(const struct sim_lsm303 *sim, struct sim_world_state *out);

/* Test access: read a register without side effects (no status clearing).
 * addr is 0x19 (accel) or 0x1E (mag). */
uint8_t sim_lsm303_peek(const struct sim_lsm303 *sim, uint8_t addr, uint8_t reg);

/* Force a fault now for duration_s seconds of sim time (in addition to the scheduled one). */
void sim_lsm303_inject_fault(struct sim_lsm303 *sim, enum sim_fault fault, double duration_s);

/* Replace the world parameters (e.g. switch motion) keeping the register state. */
void sim_lsm303_set_params(struct sim_lsm303 *sim, const struct sim_params *params);

/* Counters for tests: transfers seen, transfers failed by faults. */
struct sim_lsm303_counters {
	unsigned long reads, writes, faulted;
};
void sim_lsm303_counters(const struct sim_lsm303 *sim, struct sim_lsm303_counters *out);

#endif
