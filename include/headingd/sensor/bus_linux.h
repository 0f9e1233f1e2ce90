/* bus_linux: the bus interface on a Linux /dev/i2c-N adapter through i2c-dev.
 *
 * Only the SMBus ioctls are used (I2C_SLAVE, then I2C_SMBUS with BYTE_DATA for one-byte
 * reads and writes and I2C_BLOCK_DATA for multi-byte reads of up to 32 bytes). Those work
 * on the Raspberry Pi's bcm2835 adapter and on the kernel's i2c-stub, which has no
 * I2C_RDWR. I2C_SLAVE (not I2C_SLAVE_FORCE) is deliberate: when a kernel driver (st_accel,
 * st_magn) already owns the address we want EBUSY and a hint, not two drivers fighting.
 *
 * A batch of reads (bus_read_batch: the driver's per-sample reads of both chips) goes out as
 * one I2C_RDWR ioctl when the adapter has I2C_FUNC_I2C (the bcm2835 has): per read a write
 * of the sub-address and a read with a repeated start, the same bus transfers as the SMBus
 * block read, one system call instead of one per read plus the I2C_SLAVE switches. An
 * adapter without it (i2c-stub), or one that refuses the first I2C_RDWR, gets the reads one
 * by one from then on. The chips are opened and configured through I2C_SLAVE first, so a
 * kernel driver holding an address is still found (EBUSY) before any batch. */
#ifndef HEADINGD_BUS_LINUX_H
#define HEADINGD_BUS_LINUX_H

#include <linux/i2c.h>

#include "headingd/sensor/bus.h"
#include "headingd/base/error_info.h"

/* The I2C_RDWR messages of a batch of n (1..BUS_BATCH_MAX) reads into msgs (2 n of them):
 * for each read a 1-byte write of its sub-address (kept in subs[i]) and a read of len bytes
 * into its buf. Returns the number of messages. Pure (exposed for the tests). */
size_t bus_linux_rdwr_fill(const struct bus_read_req *reqs, size_t n, uint8_t subs[BUS_BATCH_MAX],
			   struct i2c_msg msgs[2 * BUS_BATCH_MAX]);

/* Open path (e.g. "/dev/i2c-1") and fill *bus. Checks with I2C_FUNCS that the adapter
 * can do the transfers above. Returns 0, or a negative errno (-ENOENT, -EACCES,
 * -ENOTTY for a file that is not an I2C adapter, -EOPNOTSUPP, ...) with err naming the
 * cause and what to check (bus_error_hint). On failure *bus is left closed. */
int bus_linux_open(struct bus *bus, const char *path, struct error_info *err);

#endif
