/* bus: the small register-access interface every sensor backend sits behind.
 *
 * Like ST's portable drivers (a context plus read/write hooks), a driver never knows
 * whether it talks to /dev/i2c-N (bus_linux) or to the register-level simulator
 * (sim_lsm303). Results are errno-style: 0 on success, a negative errno on failure. */
#ifndef HEADINGD_BUS_H
#define HEADINGD_BUS_H

#include <stddef.h>
#include <stdint.h>

/* SMBus I2C-block transfers carry at most 32 data bytes (I2C_SMBUS_BLOCK_MAX). */
#define BUS_READ_MAX 32

struct bus_ops {
	/* Read len (1..BUS_READ_MAX) consecutive registers starting at sub-address reg
	 * of the 7-bit device addr. The sub-address is sent as given: a driver whose part
	 * needs an auto-increment flag (LSM303 accel: bit 7) sets it itself. */
	int (*read)(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
	/* Write one register. */
	int (*write)(void *ctx, uint8_t addr, uint8_t reg, uint8_t value);
	/* Release the backend; ctx is invalid afterwards. May be NULL. */
	void (*close)(void *ctx);
};

struct bus {
	const struct bus_ops *ops;
	void *ctx;
	char name[64]; /* "/dev/i2c-1" or "sim": for messages */
};

int bus_read(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
int bus_write(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t value);
void bus_close(struct bus *bus);

/* What to check for a failed transfer on this bus, as one sentence: e.g. for -ENXIO
 * "no device acknowledged address 0x19: check wiring (SDA, SCL, 3V3, GND) and the address".
 * Writes into buf and returns it. */
const char *bus_error_hint(const struct bus *bus, uint8_t addr, int err, char *buf, size_t len);

#endif
