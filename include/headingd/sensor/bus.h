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
/* Reads in one batch (bus_read_batch): the driver batches one per chip. */
#define BUS_BATCH_MAX 4

/* One read of a batch: len (1..BUS_READ_MAX) registers from sub-address reg of addr. */
struct bus_read_req {
	uint8_t addr;
	uint8_t reg;
	uint8_t *buf;
	size_t len;
};

struct bus_ops {
	/* Read len (1..BUS_READ_MAX) consecutive registers starting at sub-address reg
	 * of the 7-bit device addr. The sub-address is sent as given: a driver whose part
	 * needs an auto-increment flag (LSM303 accel: bit 7) sets it itself. */
	int (*read)(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
	/* Write one register. */
	int (*write)(void *ctx, uint8_t addr, uint8_t reg, uint8_t value);
	/* Release the backend; ctx is invalid afterwards. May be NULL. */
	void (*close)(void *ctx);
	/* Optional (NULL: never batches): the n (2..BUS_BATCH_MAX) reads of reqs, in order, as
	 * one transaction (Linux: one I2C_RDWR ioctl instead of an I2C_SMBUS ioctl per read and
	 * an I2C_SLAVE per change of device). -EOPNOTSUPP when the adapter cannot. */
	int (*read_batch)(void *ctx, const struct bus_read_req *reqs, size_t n);
};

struct bus {
	const struct bus_ops *ops;
	void *ctx;
	char name[64]; /* "/dev/i2c-1" or "sim": for messages */
};

int bus_read(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
int bus_write(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t value);
/* The n (1..BUS_BATCH_MAX) reads of reqs, in order: as one transaction when the backend can
 * batch them, else one bus_read each. A failed batch (a device not answering, an adapter
 * that refuses) is done again read by read, which also tells which read failed: returns 0,
 * or that read's negative errno with *failed (may be NULL) set to its index. */
int bus_read_batch(struct bus *bus, const struct bus_read_req *reqs, size_t n, size_t *failed);
void bus_close(struct bus *bus);

/* What to check for a failed transfer on this bus, as one sentence: e.g. for -ENXIO
 * "no device acknowledged address 0x19: check wiring (SDA, SCL, 3V3, GND) and the address".
 * Writes into buf and returns it. */
const char *bus_error_hint(const struct bus *bus, uint8_t addr, int err, char *buf, size_t len);

#endif
