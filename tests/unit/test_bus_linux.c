/* test_bus_linux: what the Linux i2c-dev backend does without hardware: a missing
 * /dev/i2c-N, a file that is not an I2C adapter, a directory, a file without permission;
 * and the hint text bus_error_hint gives for each errno the backend can return.
 * (Real transfers run against i2c-stub in the robustness tests, which need root.) */
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "headingd/sensor/bus.h"
#include "headingd/sensor/bus_linux.h"

static void test_missing_device(void)
{
	struct bus bus;
	struct error_info err;
	uint8_t b;

	CHECK_INT_EQ(bus_linux_open(&bus, "/dev/i2c-99", &err), -ENOENT);
	CHECK_INT_EQ(err.code, -ENOENT);
	CHECK_MSG(strstr(err.text, "/dev/i2c-99") && strstr(err.text, "i2c-dev") &&
			  strstr(err.text, "modprobe"),
		  "%s", err.text);
	/* Left closed: transfers fail cleanly instead of touching freed state. */
	CHECK(bus.ops == NULL);
	CHECK_INT_EQ(bus_read(&bus, 0x19, 0x0F, &b, 1), -ENODEV);
	CHECK_INT_EQ(bus_write(&bus, 0x19, 0x20, 0x57), -ENODEV);
	bus_close(&bus);
	/* NULL error_info is allowed. */
	CHECK_INT_EQ(bus_linux_open(&bus, "/dev/i2c-99", NULL), -ENOENT);
}

static void test_not_an_adapter(void)
{
	struct bus bus;
	struct error_info err;

	CHECK_INT_EQ(bus_linux_open(&bus, "/dev/null", &err), -ENOTTY);
	CHECK_MSG(strstr(err.text, "/dev/null") && strstr(err.text, "not an I2C adapter") &&
			  strstr(err.text, "/dev/i2c-"),
		  "%s", err.text);
	CHECK(bus.ops == NULL);

	CHECK_INT_EQ(bus_linux_open(&bus, "/", &err), -EISDIR);
	CHECK_MSG(strstr(err.text, "cannot open /"), "%s", err.text);
}

static void test_permission(void)
{
	char path[] = "/tmp/test_bus_linux_XXXXXX";
	struct bus bus;
	struct error_info err;
	int fd = mkstemp(path);

	CHECK(fd >= 0);
	if (fd < 0)
		return;
	close(fd);
	chmod(path, 0);
	if (geteuid() == 0) {
		/* root ignores file modes: the open succeeds and I2C_FUNCS fails instead */
		CHECK_INT_EQ(bus_linux_open(&bus, path, &err), -ENOTTY);
	} else {
		CHECK_INT_EQ(bus_linux_open(&bus, path, &err), -EACCES);
		CHECK_MSG(strstr(err.text, "i2c group") && strstr(err.text, path), "%s", err.text);
	}
	unlink(path);
}

struct hint_case {
	int err;
	const char *words[3];
};

static void test_hints(void)
{
	static const struct hint_case cases[] = {
		{ -ENXIO, { "no device acknowledged address 0x1e", "wiring", "i2cdetect" } },
		{ -EREMOTEIO, { "no device acknowledged address 0x1e", "SDA", "powered" } },
		{ -ETIMEDOUT, { "timed out", "pull-ups", "power-cycle" } },
		{ -EBUSY, { "claimed by a kernel driver", "unbind", "0x1e" } },
		{ -EACCES, { "permission denied", "i2c group", "/dev/i2c-7" } },
		{ -EPERM, { "permission denied", "root", "usermod" } },
		{ -ENOENT, { "/dev/i2c-7 does not exist", "i2c-dev", "ls /dev/i2c-*" } },
		{ -EOPNOTSUPP, { "SMBus", "I2C block data", "adapter" } },
		{ -EIO, { "0x1e", "/dev/i2c-7", "Input/output error" } },
	};
	struct bus bus;
	char buf[512];

	memset(&bus, 0, sizeof(bus));
	strcpy(bus.name, "/dev/i2c-7");
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		const char *text = bus_error_hint(&bus, 0x1E, cases[i].err, buf, sizeof(buf));

		CHECK(text == buf);
		for (int w = 0; w < 3; w++)
			CHECK_MSG(strstr(text, cases[i].words[w]), "errno %d: '%s' not in: %s", -cases[i].err,
				  cases[i].words[w], text);
	}
	/* A short buffer is truncated, never overrun. */
	memset(buf, 'x', sizeof(buf));
	bus_error_hint(&bus, 0x19, -ENXIO, buf, 16);
	CHECK_INT_EQ(strlen(buf), 15);
	CHECK(buf[16] == 'x');
}

int main(void)
{
	test_missing_device();
	test_not_an_adapter();
	test_permission();
	test_hints();
	return check_exit();
}
