/* bus: dispatch to a backend's hooks, plus the user-facing meaning of each errno. */
#include "headingd/sensor/bus.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

int bus_read(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	if (!bus || !bus->ops || !bus->ops->read)
		return -ENODEV;
	if (len == 0 || len > BUS_READ_MAX)
		return -EINVAL;
	return bus->ops->read(bus->ctx, addr, reg, buf, len);
}

int bus_write(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t value)
{
	if (!bus || !bus->ops || !bus->ops->write)
		return -ENODEV;
	return bus->ops->write(bus->ctx, addr, reg, value);
}

int bus_read_batch(struct bus *bus, const struct bus_read_req *reqs, size_t n, size_t *failed)
{
	size_t i;

	if (failed)
		*failed = 0;
	if (!bus || !bus->ops || !bus->ops->read)
		return -ENODEV;
	if (n == 0 || n > BUS_BATCH_MAX)
		return -EINVAL;
	for (i = 0; i < n; i++) {
		if (reqs[i].len == 0 || reqs[i].len > BUS_READ_MAX) {
			if (failed)
				*failed = i;
			return -EINVAL;
		}
	}
	if (n > 1 && bus->ops->read_batch && bus->ops->read_batch(bus->ctx, reqs, n) == 0)
		return 0;
	for (i = 0; i < n; i++) {
		int rc = bus->ops->read(bus->ctx, reqs[i].addr, reqs[i].reg, reqs[i].buf, reqs[i].len);

		if (rc < 0) {
			if (failed)
				*failed = i;
			return rc;
		}
	}
	return 0;
}

void bus_close(struct bus *bus)
{
	if (!bus || !bus->ops)
		return;
	if (bus->ops->close)
		bus->ops->close(bus->ctx);
	bus->ops = NULL;
	bus->ctx = NULL;
}

const char *bus_error_hint(const struct bus *bus, uint8_t addr, int err, char *buf, size_t len)
{
	const char *name = bus ? bus->name : "the bus";

	switch (-err) {
	case ENXIO:
	case EREMOTEIO:
		snprintf(buf, len,
			 "no device acknowledged address 0x%02x on %s: check the wiring (SDA on GPIO2, "
			 "SCL on GPIO3, 3V3, GND), that the board is powered, and the address "
			 "(run `i2cdetect -y N`)", addr, name);
		break;
	case ETIMEDOUT:
		snprintf(buf, len,
			 "the transfer to 0x%02x on %s timed out: a device may be holding SDA low or "
			 "the wires are too long; check pull-ups and cabling, then power-cycle the board",
			 addr, name);
		break;
	case EBUSY:
		snprintf(buf, len,
			 "address 0x%02x on %s is claimed by a kernel driver: unbind it (look for "
			 "lsm303/st_accel/st_magn in `ls /sys/bus/i2c/devices/*/driver`) or remove "
			 "its device-tree overlay", addr, name);
		break;
	case EACCES:
	case EPERM:
		snprintf(buf, len,
			 "permission denied opening %s: run as root or add the user to the i2c group "
			 "(`sudo usermod -aG i2c $USER`, then log in again)", name);
		break;
	case ENOENT:
		snprintf(buf, len,
			 "%s does not exist: load i2c-dev (`sudo modprobe i2c-dev`; on a Raspberry Pi "
			 "enable I2C with dtparam=i2c_arm=on) and check the bus number with `ls /dev/i2c-*`",
			 name);
		break;
	case EOPNOTSUPP:
		snprintf(buf, len,
			 "the adapter behind %s does not support the SMBus transfers headingd uses "
			 "(byte data and I2C block data): use a different I2C adapter", name);
		break;
	default:
		snprintf(buf, len, "I2C transfer with 0x%02x on %s failed: %s", addr, name,
			 strerror(err < 0 ? -err : err));
		break;
	}
	return buf;
}
