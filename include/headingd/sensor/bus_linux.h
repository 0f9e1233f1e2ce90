/* bus_linux: the bus interface on a Linux /dev/i2c-N adapter through i2c-dev.
 *
 * Only the SMBus ioctls are used (I2C_SLAVE, then I2C_SMBUS with BYTE_DATA for one-byte
 * reads and writes and I2C_BLOCK_DATA for multi-byte reads of up to 32 bytes). Those work
 * on the Raspberry Pi's bcm2835 adapter and on the kernel's i2c-stub, which has no
 * I2C_RDWR. I2C_SLAVE (not I2C_SLAVE_FORCE) is deliberate: when a kernel driver (st_accel,
 * st_magn) already owns the address we want EBUSY and a hint, not two drivers fighting. */
#ifndef HEADINGD_BUS_LINUX_H
#define HEADINGD_BUS_LINUX_H

#include "headingd/sensor/bus.h"
#include "headingd/base/error_info.h"

/* Open path (e.g. "/dev/i2c-1") and fill *bus. Checks with I2C_FUNCS that the adapter
 * can do the transfers above. Returns 0, or a negative errno (-ENOENT, -EACCES,
 * -ENOTTY for a file that is not an I2C adapter, -EOPNOTSUPP, ...) with err naming the
 * cause and what to check (bus_error_hint). On failure *bus is left closed. */
int bus_linux_open(struct bus *bus, const char *path, struct error_info *err);

#endif
