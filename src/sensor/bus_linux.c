/* bus_linux: i2c-dev SMBus transfers (see include/headingd/sensor/bus_linux.h). */
#include "headingd/sensor/bus_linux.h"

#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

/* What we need from the adapter: single-register reads and writes and multi-byte
 * register reads (Documentation/i2c/functionality.rst). */
#define BUS_LINUX_FUNCS_NEEDED \
	(I2C_FUNC_SMBUS_READ_BYTE_DATA | I2C_FUNC_SMBUS_WRITE_BYTE_DATA | I2C_FUNC_SMBUS_READ_I2C_BLOCK)

struct bus_linux {
	int fd;
	int slave; /* address last set with I2C_SLAVE, -1 before the first transfer */
	bool rdwr; /* batches go out as I2C_RDWR: the adapter has I2C_FUNC_I2C and did not refuse */
};

static int bus_linux_errno(void)
{
	return errno > 0 ? -errno : -EIO;
}

/* Each transfer names its device: switch the adapter's target only when it changes
 * (accel 0x19 and mag 0x1E alternate, one extra ioctl per switch is cheap). */
static int bus_linux_select(struct bus_linux *bl, uint8_t addr)
{
	if (bl->slave == addr)
		return 0;
	if (ioctl(bl->fd, I2C_SLAVE, (unsigned long)addr) < 0) {
		bl->slave = -1;
		return bus_linux_errno();
	}
	bl->slave = addr;
	return 0;
}

static int bus_linux_smbus(struct bus_linux *bl, uint8_t rw, uint8_t reg, uint32_t size,
			   union i2c_smbus_data *data)
{
	struct i2c_smbus_ioctl_data args = {
		.read_write = rw,
		.command = reg,
		.size = size,
		.data = data,
	};

	if (ioctl(bl->fd, I2C_SMBUS, &args) < 0)
		return bus_linux_errno();
	return 0;
}

static int bus_linux_read(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	struct bus_linux *bl = ctx;
	union i2c_smbus_data data;
	int rc;

	if (len == 0 || len > I2C_SMBUS_BLOCK_MAX)
		return -EINVAL;
	rc = bus_linux_select(bl, addr);
	if (rc < 0)
		return rc;
	memset(&data, 0, sizeof(data));
	if (len == 1) {
		rc = bus_linux_smbus(bl, I2C_SMBUS_READ, reg, I2C_SMBUS_BYTE_DATA, &data);
		if (rc < 0)
			return rc;
		buf[0] = data.byte;
		return 0;
	}
	/* I2C block read: block[0] carries the requested length in and the length
	 * delivered out (i2c-dev copies it both ways since Linux 2.6.23). */
	data.block[0] = (uint8_t)len;
	rc = bus_linux_smbus(bl, I2C_SMBUS_READ, reg, I2C_SMBUS_I2C_BLOCK_DATA, &data);
	if (rc < 0)
		return rc;
	if (data.block[0] != len)
		return -EIO; /* short read: treat as a failed transfer, never as data */
	memcpy(buf, &data.block[1], len);
	return 0;
}

static int bus_linux_write(void *ctx, uint8_t addr, uint8_t reg, uint8_t value)
{
	struct bus_linux *bl = ctx;
	union i2c_smbus_data data;
	int rc;

	rc = bus_linux_select(bl, addr);
	if (rc < 0)
		return rc;
	memset(&data, 0, sizeof(data));
	data.byte = value;
	return bus_linux_smbus(bl, I2C_SMBUS_WRITE, reg, I2C_SMBUS_BYTE_DATA, &data);
}

size_t bus_linux_rdwr_fill(const struct bus_read_req *reqs, size_t n, uint8_t subs[BUS_BATCH_MAX],
			   struct i2c_msg msgs[2 * BUS_BATCH_MAX])
{
	size_t i;

	for (i = 0; i < n && i < BUS_BATCH_MAX; i++) {
		subs[i] = reqs[i].reg;
		msgs[2 * i] = (struct i2c_msg){ .addr = reqs[i].addr, .flags = 0, .len = 1, .buf = &subs[i] };
		msgs[2 * i + 1] = (struct i2c_msg){
			.addr = reqs[i].addr, .flags = I2C_M_RD, .len = (uint16_t)reqs[i].len, .buf = reqs[i].buf,
		};
	}
	return 2 * i;
}

static int bus_linux_read_batch(void *ctx, const struct bus_read_req *reqs, size_t n)
{
	struct bus_linux *bl = ctx;
	struct i2c_msg msgs[2 * BUS_BATCH_MAX];
	uint8_t subs[BUS_BATCH_MAX];
	struct i2c_rdwr_ioctl_data data = { .msgs = msgs };
	int done;

	if (!bl->rdwr || n > BUS_BATCH_MAX)
		return -EOPNOTSUPP;
	data.nmsgs = (uint32_t)bus_linux_rdwr_fill(reqs, n, subs, msgs);
	done = ioctl(bl->fd, I2C_RDWR, &data);
	if (done < 0) {
		int rc = bus_linux_errno();

		/* The adapter cannot do plain I2C transfers after all (or i2c-dev refuses the
		 * batch): the reads one by one from now on, as the SMBus-only adapters get them. */
		if (rc == -EOPNOTSUPP || rc == -EINVAL || rc == -ENOTTY || rc == -ENOSYS) {
			bl->rdwr = false;
			return -EOPNOTSUPP;
		}
		return rc;
	}
	return (uint32_t)done == data.nmsgs ? 0 : -EIO; /* a short transfer is never data */
}

static void bus_linux_close(void *ctx)
{
	struct bus_linux *bl = ctx;

	if (!bl)
		return;
	if (bl->fd >= 0)
		close(bl->fd);
	free(bl);
}

static const struct bus_ops bus_linux_ops = {
	.read = bus_linux_read,
	.write = bus_linux_write,
	.close = bus_linux_close,
	.read_batch = bus_linux_read_batch,
};

int bus_linux_open(struct bus *bus, const char *path, struct error_info *err)
{
	char hint[ERROR_INFO_TEXT_MAX];
	struct bus_linux *bl;
	unsigned long funcs = 0;
	int rc;

	memset(bus, 0, sizeof(*bus));
	snprintf(bus->name, sizeof(bus->name), "%s", path);

	bl = calloc(1, sizeof(*bl));
	if (!bl)
		return error_info_set(err, -ENOMEM, "out of memory opening %s", path);
	bl->slave = -1;
	bl->fd = open(path, O_RDWR | O_CLOEXEC);
	if (bl->fd < 0) {
		rc = bus_linux_errno();
		free(bl);
		if (rc == -ENOENT || rc == -EACCES || rc == -EPERM)
			return error_info_set(err, rc, "cannot open %s: %s", path,
					      bus_error_hint(bus, 0, rc, hint, sizeof(hint)));
		/* ENODEV/ENXIO: a stale node whose adapter went away; EISDIR etc.: a wrong path. */
		return error_info_set(err, rc,
				      "cannot open %s: %s: give the /dev/i2c-N of the bus the board is "
				      "on (`i2cdetect -l` lists them)",
				      path, strerror(-rc));
	}
	if (ioctl(bl->fd, I2C_FUNCS, &funcs) < 0) {
		rc = bus_linux_errno();
		bus_linux_close(bl);
		if (rc == -ENOTTY || rc == -EINVAL)
			return error_info_set(err, rc,
					      "%s is not an I2C adapter (I2C_FUNCS: %s): give a "
					      "/dev/i2c-N device (`ls /dev/i2c-*`, `i2cdetect -l`)",
					      path, strerror(-rc));
		return error_info_set(err, rc, "cannot query %s: %s", path,
				      bus_error_hint(bus, 0, rc, hint, sizeof(hint)));
	}
	if ((funcs & BUS_LINUX_FUNCS_NEEDED) != BUS_LINUX_FUNCS_NEEDED) {
		bus_linux_close(bl);
		return error_info_set(err, -EOPNOTSUPP, "%s (functionality 0x%08lx)",
				      bus_error_hint(bus, 0, -EOPNOTSUPP, hint, sizeof(hint)), funcs);
	}
	bl->rdwr = (funcs & I2C_FUNC_I2C) != 0;
	bus->ops = &bus_linux_ops;
	bus->ctx = bl;
	error_info_clear(err);
	return 0;
}
