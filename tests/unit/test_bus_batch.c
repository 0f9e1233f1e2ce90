/* test_bus_batch: bus_read_batch, the driver's one-transaction read of both chips, and the
 * I2C_RDWR messages the Linux backend builds for it.
 *
 * - bus_read_batch over a recording backend: a batch the backend takes is one call and no
 *   single reads; a backend that refuses (-EOPNOTSUPP, as bus_linux on i2c-stub), a batch
 *   that fails (a device not answering) and a backend without the hook all get the same
 *   reads one by one, in order, with the same bytes; a failing read is named by its index.
 * - The driver (lsm303_sample_read) over the simulator behind a batching backend, against the
 *   same simulator behind the plain one: identical samples every step (DLHC and AGR), one
 *   batch per sample read, and the batch is the chips' first reads, accelerometer first.
 * - bus_linux_rdwr_fill: per read a 1-byte write of the sub-address and a read of len bytes
 *   into the caller's buffer, at the read's address. */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "headingd/sensor/bus.h"
#include "headingd/sensor/bus_linux.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"

/* ---- a recording backend ---- */

struct fake {
	int batch_rc;            /* what read_batch returns (0: serves the reads) */
	uint8_t fail_addr;       /* single reads of this address fail with -EREMOTEIO (0: none) */
	unsigned singles, batches;
	uint8_t order[8];        /* addresses of the single reads, in order */
};

static void fake_fill(uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	for (size_t i = 0; i < len; i++)
		buf[i] = (uint8_t)(addr ^ (reg + i));
}

static int fake_read(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	struct fake *f = ctx;

	if (f->singles < sizeof(f->order))
		f->order[f->singles] = addr;
	f->singles++;
	if (addr == f->fail_addr)
		return -EREMOTEIO;
	fake_fill(addr, reg, buf, len);
	return 0;
}

static int fake_write(void *ctx, uint8_t addr, uint8_t reg, uint8_t value)
{
	(void)ctx;
	(void)addr;
	(void)reg;
	(void)value;
	return 0;
}

static int fake_read_batch(void *ctx, const struct bus_read_req *reqs, size_t n)
{
	struct fake *f = ctx;

	f->batches++;
	if (f->batch_rc != 0)
		return f->batch_rc;
	for (size_t i = 0; i < n; i++)
		fake_fill(reqs[i].addr, reqs[i].reg, reqs[i].buf, reqs[i].len);
	return 0;
}

static const struct bus_ops fake_batching_ops = { .read = fake_read, .write = fake_write, .read_batch = fake_read_batch };
static const struct bus_ops fake_plain_ops = { .read = fake_read, .write = fake_write };

/* Two reads (accel burst, mag status) into zeroed buffers; true when both hold the bytes. */
static bool two_reads(struct bus *bus, int *rc, size_t *failed)
{
	uint8_t a[7] = { 0 }, m[1] = { 0 }, want_a[7], want_m[1];
	struct bus_read_req reqs[2] = {
		{ .addr = 0x19, .reg = 0xA7, .buf = a, .len = sizeof(a) },
		{ .addr = 0x1E, .reg = 0x09, .buf = m, .len = sizeof(m) },
	};

	*rc = bus_read_batch(bus, reqs, 2, failed);
	fake_fill(0x19, 0xA7, want_a, sizeof(want_a));
	fake_fill(0x1E, 0x09, want_m, sizeof(want_m));
	return memcmp(a, want_a, sizeof(a)) == 0 && memcmp(m, want_m, sizeof(m)) == 0;
}

static void test_batch_fallbacks(void)
{
	struct fake f;
	struct bus bus = { .ops = &fake_batching_ops, .ctx = &f, .name = "fake" };
	size_t failed = 99;
	uint8_t b[BUS_READ_MAX + 1];
	struct bus_read_req one = { .addr = 0x19, .reg = 0x0F, .buf = b, .len = 1 };
	struct bus_read_req many[BUS_BATCH_MAX + 1];
	int rc;

	/* taken: one call, no single reads */
	memset(&f, 0, sizeof(f));
	CHECK(two_reads(&bus, &rc, &failed));
	CHECK_INT_EQ(rc, 0);
	CHECK(f.batches == 1 && f.singles == 0);

	/* refused (bus_linux without I2C_FUNC_I2C): the reads one by one, in order */
	memset(&f, 0, sizeof(f));
	f.batch_rc = -EOPNOTSUPP;
	CHECK(two_reads(&bus, &rc, &failed));
	CHECK_INT_EQ(rc, 0);
	CHECK(f.batches == 1 && f.singles == 2 && f.order[0] == 0x19 && f.order[1] == 0x1E);

	/* failed (a device does not answer): read by read, which names the failing read; a
	 * failing first read stops there */
	static const struct {
		uint8_t fail_addr;
		size_t failed;
		unsigned singles;
	} failing[] = { { 0x1E, 1, 2 }, { 0x19, 0, 1 } };
	for (size_t i = 0; i < sizeof(failing) / sizeof(failing[0]); i++) {
		memset(&f, 0, sizeof(f));
		f.batch_rc = -EREMOTEIO;
		f.fail_addr = failing[i].fail_addr;
		two_reads(&bus, &rc, &failed);
		CHECK_INT_EQ(rc, -EREMOTEIO);
		CHECK_INT_EQ(failed, failing[i].failed);
		CHECK_INT_EQ(f.singles, failing[i].singles);
	}

	/* no hook (the simulator): one by one */
	bus.ops = &fake_plain_ops;
	memset(&f, 0, sizeof(f));
	CHECK(two_reads(&bus, &rc, &failed));
	CHECK(rc == 0 && f.singles == 2 && f.batches == 0);
	bus.ops = &fake_batching_ops;

	/* a batch of one is a plain read */
	memset(&f, 0, sizeof(f));
	CHECK_INT_EQ(bus_read_batch(&bus, &one, 1, NULL), 0);
	CHECK(f.batches == 0 && f.singles == 1);

	/* refused before any transfer: no reads, too many reads, a read of 0 or 33 bytes */
	memset(&f, 0, sizeof(f));
	for (int i = 0; i <= BUS_BATCH_MAX; i++)
		many[i] = one;
	CHECK_INT_EQ(bus_read_batch(&bus, many, 0, &failed), -EINVAL);
	CHECK_INT_EQ(bus_read_batch(&bus, many, BUS_BATCH_MAX + 1, &failed), -EINVAL);
	many[2].len = 0;
	CHECK_INT_EQ(bus_read_batch(&bus, many, 3, &failed), -EINVAL);
	CHECK_INT_EQ(failed, 2);
	many[2].len = BUS_READ_MAX + 1;
	CHECK_INT_EQ(bus_read_batch(&bus, many, 3, &failed), -EINVAL);
	CHECK(f.singles == 0 && f.batches == 0);
	CHECK_INT_EQ(bus_read_batch(NULL, many, 1, &failed), -ENODEV);
}

/* ---- the driver over the simulator, batching or not ---- */

struct batching_sim {
	struct bus inner;        /* the simulator's own bus */
	unsigned batches, batch_reads;
	uint8_t first_addr[2];   /* the addresses of the last batch */
};

static int bs_read(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	return bus_read(&((struct batching_sim *)ctx)->inner, addr, reg, buf, len);
}

static int bs_write(void *ctx, uint8_t addr, uint8_t reg, uint8_t value)
{
	return bus_write(&((struct batching_sim *)ctx)->inner, addr, reg, value);
}

/* A backend that takes batches: the same reads against the simulator, counted. */
static int bs_read_batch(void *ctx, const struct bus_read_req *reqs, size_t n)
{
	struct batching_sim *bs = ctx;

	bs->batches++;
	bs->batch_reads += (unsigned)n;
	for (size_t i = 0; i < n; i++) {
		int rc = bus_read(&bs->inner, reqs[i].addr, reqs[i].reg, reqs[i].buf, reqs[i].len);

		if (i < 2)
			bs->first_addr[i] = reqs[i].addr;
		if (rc < 0)
			return rc;
	}
	return 0;
}

static const struct bus_ops batching_sim_ops = { .read = bs_read, .write = bs_write, .read_batch = bs_read_batch };

static void test_driver_batches(enum sim_part part)
{
	struct sim_params p;
	struct sim_lsm303 *sim_a, *sim_b;
	struct batching_sim bs = { 0 };
	struct bus plain, batching = { .ops = &batching_sim_ops, .ctx = &bs, .name = "batching sim" };
	struct lsm303 dev_a, dev_b;
	struct lsm303_settings set;
	struct error_info err;
	unsigned differ = 0, reads = 0, fresh = 0;

	sim_params_defaults(&p);
	p.part = part;
	p.motion = SIM_MOTION_DRIVE;
	sim_a = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_b = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim_a, &plain);
	sim_lsm303_bus(sim_b, &bs.inner);
	lsm303_settings_defaults(&set);
	CHECK_INT_EQ(lsm303_open(&dev_a, &plain, &set, &err), 0);
	CHECK_INT_EQ(lsm303_open(&dev_b, &batching, &set, &err), 0);
	bs.batches = bs.batch_reads = 0;
	for (int i = 1; i <= 3000; i++) {
		struct sample sa, sb;
		int rca, rcb;

		sim_lsm303_set_time(sim_a, i * 0.0007);
		sim_lsm303_set_time(sim_b, i * 0.0007);
		rca = lsm303_sample_read(&dev_a, &sa, NULL);
		rcb = lsm303_sample_read(&dev_b, &sb, NULL);
		reads++;
		if (rca != rcb || dev_a.fresh != dev_b.fresh ||
		    (rca == 0 && (memcmp(sa.accel_raw, sb.accel_raw, sizeof(sa.accel_raw)) != 0 ||
				  memcmp(sa.mag_raw, sb.mag_raw, sizeof(sa.mag_raw)) != 0 ||
				  sa.saturated != sb.saturated || sa.has_temperature != sb.has_temperature ||
				  (sa.has_temperature && sa.temperature_c != sb.temperature_c))))
			differ++;
		if (rca == 0)
			fresh++;
	}
	CHECK_INT_EQ(differ, 0);
	/* the reads saw new data: the accelerometer alone has 210 samples in 2.1 s at 100 Hz */
	CHECK_MSG(fresh >= 200, "%u sample reads with new data", fresh);
	CHECK_INT_EQ(bs.batches, reads);
	CHECK_INT_EQ(bs.batch_reads, 2 * reads);
	CHECK(bs.first_addr[0] == 0x19 && bs.first_addr[1] == 0x1E);
	sim_lsm303_destroy(sim_a);
	sim_lsm303_destroy(sim_b);
}

/* ---- the Linux backend's messages ---- */

static void test_rdwr_fill(void)
{
	uint8_t a[7], m[6], subs[BUS_BATCH_MAX];
	struct i2c_msg msgs[2 * BUS_BATCH_MAX];
	struct bus_read_req reqs[2] = {
		{ .addr = 0x19, .reg = 0xA7, .buf = a, .len = sizeof(a) },
		{ .addr = 0x1E, .reg = 0x68, .buf = m, .len = sizeof(m) },
	};

	CHECK_INT_EQ(bus_linux_rdwr_fill(reqs, 2, subs, msgs), 4);
	CHECK(msgs[0].addr == 0x19 && msgs[0].flags == 0 && msgs[0].len == 1 && msgs[0].buf == &subs[0] &&
	      subs[0] == 0xA7);
	CHECK(msgs[1].addr == 0x19 && msgs[1].flags == I2C_M_RD && msgs[1].len == 7 && msgs[1].buf == a);
	CHECK(msgs[2].addr == 0x1E && msgs[2].flags == 0 && msgs[2].len == 1 && msgs[2].buf == &subs[1] &&
	      subs[1] == 0x68);
	CHECK(msgs[3].addr == 0x1E && msgs[3].flags == I2C_M_RD && msgs[3].len == 6 && msgs[3].buf == m);
}

int main(void)
{
	test_batch_fallbacks();
	test_driver_batches(SIM_PART_LSM303DLHC);
	test_driver_batches(SIM_PART_LSM303AGR);
	test_rdwr_fill();
	return check_exit();
}
