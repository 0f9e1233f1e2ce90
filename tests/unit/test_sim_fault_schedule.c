/* The simulator's fault schedule: repeating windows (fault_period_s), one brown-out per
 * window, and faults counted from the N-th bus transfer (fault_after_transfers) that hit the
 * driver in the middle of its initialisation. Virtual clock throughout: exact instants. */
#include <errno.h>
#include <string.h>

#include "check.h"

#include "headingd/sensor/bus.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_fault_schedule.h"
#include "headingd/sim/sim_lsm303.h"

#define ACC 0x19
#define MAG 0x1E

static void test_periodic_window_pure(void)
{
	struct sim_params p;

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_ABSENT;
	p.fault_start_s = 2.0;
	p.fault_duration_s = 0.5;
	/* One window without a period. */
	CHECK_INT_EQ(sim_world_fault_at(&p, 1.999), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.0), SIM_FAULT_ABSENT);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.499), SIM_FAULT_ABSENT);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.5), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_world_fault_at(&p, 5.1), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_world_fault_window_at(&p, 1.0), -1);
	CHECK_INT_EQ(sim_world_fault_window_at(&p, 100.0), 0);

	/* Every 3 s from 2 s on: [2, 2.5), [5, 5.5), [8, 8.5), ... */
	p.fault_period_s = 3.0;
	for (int k = 0; k < 50; k++) {
		double open_s = 2.0 + 3.0 * k;

		CHECK_INT_EQ(sim_world_fault_at(&p, open_s - 0.001), SIM_FAULT_NONE);
		CHECK_INT_EQ(sim_world_fault_at(&p, open_s + 0.001), SIM_FAULT_ABSENT);
		CHECK_INT_EQ(sim_world_fault_at(&p, open_s + 0.499), SIM_FAULT_ABSENT);
		CHECK_INT_EQ(sim_world_fault_at(&p, open_s + 0.501), SIM_FAULT_NONE);
		CHECK_INT_EQ(sim_world_fault_window_at(&p, open_s + 0.001), k);
		CHECK_INT_EQ(sim_world_fault_window_at(&p, open_s + 2.9), k);
	}
	CHECK_INT_EQ(sim_world_fault_window_at(&p, 1.9), -1);

	/* No fault kind or no duration: never. */
	p.fault_duration_s = 0.0;
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.1), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_world_fault_window_at(&p, 2.1), -1);
	p.fault_duration_s = 0.5;
	p.fault = SIM_FAULT_NONE;
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.1), SIM_FAULT_NONE);
}

/* The schedule on its own, without a device: the clock starts at the N-th transfer, an
 * injected fault wins while it lasts, a brown-out window is due once, and new params do not
 * replay a window that has already opened. */
static void test_schedule_alone(void)
{
	struct sim_fault_schedule s;
	struct sim_params p;

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_RESET;
	p.fault_start_s = 1.0;
	p.fault_duration_s = 0.1;
	p.fault_period_s = 2.0;
	p.fault_after_transfers = 2;
	sim_fault_schedule_init(&s, &p);
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 1.05), SIM_FAULT_NONE);
	CHECK(!sim_fault_schedule_reset_due(&s, &p, 5.0));
	sim_fault_schedule_note_transfer(&s, &p, 10.0);
	CHECK(!sim_fault_schedule_reset_due(&s, &p, 11.05));
	sim_fault_schedule_note_transfer(&s, &p, 10.0); /* the second: the clock starts at 10 s */
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 10.9), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 11.05), SIM_FAULT_RESET);
	CHECK(sim_fault_schedule_reset_due(&s, &p, 11.05));
	CHECK(!sim_fault_schedule_reset_due(&s, &p, 12.5)); /* same window */
	CHECK(sim_fault_schedule_reset_due(&s, &p, 13.2));  /* the next one, already closed */

	sim_fault_schedule_inject(&s, SIM_FAULT_NACK, 13.5, 0.5);
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 13.9), SIM_FAULT_NACK);
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 14.0), SIM_FAULT_NONE);
	sim_fault_schedule_inject(&s, SIM_FAULT_EIO, 15.0, 1.0);
	CHECK_INT_EQ(sim_fault_schedule_fault_at(&s, &p, 15.05), SIM_FAULT_EIO); /* over RESET */

	/* New params at 17.5 s: the window opened at 17 s is not replayed, the next one is. */
	sim_fault_schedule_set_params(&s, &p, 17.5);
	CHECK(!sim_fault_schedule_reset_due(&s, &p, 17.6));
	CHECK(sim_fault_schedule_reset_due(&s, &p, 19.0));
}

static int read1(struct bus *bus, uint8_t addr, uint8_t reg, uint8_t *v)
{
	return bus_read(bus, addr, reg, v, 1);
}

static void test_periodic_nack_through_bus(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	uint8_t v;
	int faulted = 0, ok = 0;

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_NACK;
	p.fault_start_s = 1.0;
	p.fault_duration_s = 0.2;
	p.fault_period_s = 1.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	/* 10 ms steps over 10 s: 9 windows of 0.2 s (t = 1..10) = 20 steps each, minus edges. */
	for (int i = 0; i < 1000; i++) {
		int rc;

		sim_lsm303_set_time(sim, 0.005 + 0.01 * i);
		rc = read1(&bus, ACC, 0x0F, &v);
		if (rc == -EREMOTEIO)
			faulted++;
		else if (rc == 0 && v == 0x33)
			ok++;
	}
	CHECK_INT_EQ(faulted, 9 * 20);
	CHECK_INT_EQ(ok, 1000 - 9 * 20);
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

static void test_reset_once_per_window(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	uint8_t v = 0;

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_RESET;
	p.fault_start_s = 1.0;
	p.fault_duration_s = 0.01;
	p.fault_period_s = 2.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	for (int k = 0; k < 4; k++) {
		double open_s = 1.0 + 2.0 * k;

		/* Configure CTRL_REG1_A (reset value 0x07) before each window ... */
		sim_lsm303_set_time(sim, open_s - 0.5);
		CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), 0);
		CHECK_INT_EQ(read1(&bus, ACC, 0x20, &v), 0);
		CHECK_INT_EQ(v, 0x57);
		/* ... the window browns it out even without a transfer inside it ... */
		sim_lsm303_set_time(sim, open_s + 0.5);
		CHECK_INT_EQ(read1(&bus, ACC, 0x20, &v), 0);
		CHECK_INT_EQ(v, 0x07);
		/* ... and only once per window. */
		CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), 0);
		sim_lsm303_set_time(sim, open_s + 1.2);
		CHECK_INT_EQ(read1(&bus, ACC, 0x20, &v), 0);
		CHECK_INT_EQ(v, 0x57);
	}
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

static void test_after_transfers(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	uint8_t v;

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_EIO;
	p.fault_start_s = 0.0;
	p.fault_duration_s = 0.5;
	p.fault_after_transfers = 3;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	/* Time alone does not start the schedule. */
	sim_lsm303_set_time(sim, 10.0);
	CHECK_INT_EQ(read1(&bus, ACC, 0x0F, &v), 0);
	CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), 0);
	/* The third transfer is the first faulted, and so is every one for 0.5 s. */
	CHECK_INT_EQ(read1(&bus, ACC, 0x0F, &v), -EIO);
	CHECK_INT_EQ(read1(&bus, MAG, 0x0A, &v), -EIO);
	sim_lsm303_set_time(sim, 10.49);
	CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), -EIO);
	sim_lsm303_set_time(sim, 10.5);
	CHECK_INT_EQ(read1(&bus, ACC, 0x0F, &v), 0);
	CHECK_INT_EQ(v, 0x33);
	/* Without a period, once. */
	sim_lsm303_set_time(sim, 20.0);
	CHECK_INT_EQ(read1(&bus, ACC, 0x0F, &v), 0);
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

/* The driver's initialisation hit by EIO at each of its transfers in turn: the open fails
 * with the errno and a message (never a half-configured success), and an open after the
 * window configures the part fully (CTRL_REG1_A and MR_REG_M as on a clean open). */
static void test_eio_in_the_middle_of_init(void)
{
	struct lsm303_settings settings;
	struct error_info err;
	uint8_t clean_ctrl1 = 0, clean_mr = 0;
	unsigned long clean_transfers;
	int failed_opens = 0;

	lsm303_settings_defaults(&settings);
	{
		struct sim_params p;
		struct sim_lsm303 *sim;
		struct sim_lsm303_counters c;
		struct lsm303 dev;
		struct bus bus;

		sim_params_defaults(&p);
		sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
		sim_lsm303_bus(sim, &bus);
		CHECK_INT_EQ(lsm303_open(&dev, &bus, &settings, &err), 0);
		clean_ctrl1 = sim_lsm303_peek(sim, ACC, 0x20);
		clean_mr = sim_lsm303_peek(sim, MAG, 0x02);
		sim_lsm303_counters(sim, &c);
		clean_transfers = c.reads + c.writes;
		bus_close(&bus);
		sim_lsm303_destroy(sim);
	}
	CHECK(clean_transfers >= 5);
	CHECK_INT_EQ(clean_mr, 0x00); /* continuous conversion */
	for (unsigned long n = 1; n <= clean_transfers; n++) {
		struct sim_params p;
		struct sim_lsm303 *sim;
		struct lsm303 dev;
		struct bus bus;
		int rc;

		sim_params_defaults(&p);
		p.fault = SIM_FAULT_EIO;
		p.fault_duration_s = 1.0;
		p.fault_after_transfers = (int)n;
		sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
		sim_lsm303_bus(sim, &bus);
		error_info_clear(&err);
		rc = lsm303_open(&dev, &bus, &settings, &err);
		CHECK_MSG(rc == -EIO, "EIO at transfer %lu of init: open returned %d", n, rc);
		CHECK_MSG(err.text[0] != '\0', "EIO at transfer %lu: no message", n);
		failed_opens += rc == -EIO;
		sim_lsm303_set_time(sim, 1.0);
		rc = lsm303_open(&dev, &bus, &settings, &err);
		CHECK_MSG(rc == 0, "open after the EIO window (at transfer %lu): %d %s", n, rc, err.text);
		CHECK_INT_EQ(sim_lsm303_peek(sim, ACC, 0x20), clean_ctrl1);
		CHECK_INT_EQ(sim_lsm303_peek(sim, MAG, 0x02), clean_mr);
		bus_close(&bus);
		sim_lsm303_destroy(sim);
	}
	CHECK_INT_EQ(failed_opens, (int)clean_transfers);
}

/* STUCK after the driver has read everything (status cleared): the status still reports
 * new data on every read, the outputs never change. Accel at 0x19 and DLHC mag at 0x1E. */
static void test_stuck_reports_data_ready(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	uint8_t a0[6], m0[6], a1[6], m1[6], st;

	sim_params_defaults(&p);
	p.motion = SIM_MOTION_SPIN;
	p.fault = SIM_FAULT_STUCK;
	p.fault_start_s = 1.0;
	p.fault_duration_s = 1.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), 0); /* 100 Hz, xyz on */
	CHECK_INT_EQ(bus_write(&bus, MAG, 0x00, 0x18), 0); /* 75 Hz */
	CHECK_INT_EQ(bus_write(&bus, MAG, 0x02, 0x00), 0); /* continuous */
	sim_lsm303_set_time(sim, 0.95);
	CHECK_INT_EQ(bus_read(&bus, ACC, 0xA8, a0, 6), 0);
	CHECK_INT_EQ(bus_read(&bus, MAG, 0x03, m0, 6), 0);
	CHECK_INT_EQ(read1(&bus, ACC, 0x27, &st), 0);
	CHECK_INT_EQ(st & 0x08, 0); /* read: no new data yet */
	CHECK_INT_EQ(read1(&bus, MAG, 0x09, &st), 0);
	CHECK_INT_EQ(st & 0x01, 0);
	for (int i = 0; i < 20; i++) {
		sim_lsm303_set_time(sim, 1.0 + 0.04 * i);
		CHECK_INT_EQ(read1(&bus, ACC, 0x27, &st), 0);
		CHECK_INT_EQ(st & 0x08, 0x08);
		CHECK_INT_EQ(read1(&bus, MAG, 0x09, &st), 0);
		CHECK_INT_EQ(st & 0x03, 0x01);
		CHECK_INT_EQ(bus_read(&bus, ACC, 0xA8, a1, 6), 0);
		CHECK_INT_EQ(bus_read(&bus, MAG, 0x03, m1, 6), 0);
		CHECK(memcmp(a0, a1, 6) == 0);
		CHECK(memcmp(m0, m1, 6) == 0);
	}
	/* After the window: moving again (30 deg/s spin plus noise). */
	sim_lsm303_set_time(sim, 2.5);
	CHECK_INT_EQ(bus_read(&bus, MAG, 0x03, m1, 6), 0);
	CHECK(memcmp(m0, m1, 6) != 0);
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

int main(void)
{
	test_periodic_window_pure();
	test_schedule_alone();
	test_periodic_nack_through_bus();
	test_reset_once_per_window();
	test_after_transfers();
	test_eio_in_the_middle_of_init();
	test_stuck_reports_data_ready();
	return check_exit();
}
