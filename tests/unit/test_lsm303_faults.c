/* test_lsm303_faults: bus faults and wrong devices against the simulator. Each fault must
 * come back as a negative errno with a message that says what to check, must never be
 * turned into a reading, and must be recovered by lsm303_reinit once the fault is gone
 * (readings then match the ground truth again). A part that lost its configuration
 * (brown-out) is caught by lsm303_verify. A foreign device is refused, saying what it is. */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "lsm303_sim_read.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sim/sim_world.h"

static void params_clean(struct sim_params *p, enum sim_part part)
{
	sim_params_defaults(p);
	p->part = part;
	p->motion = SIM_MOTION_STATIC;
	p->heading_deg = 75;
	p->pitch_deg = 12;
	p->roll_deg = -8;
	p->mag_noise_ut = 0.0;
	p->accel_noise_mps2 = 0.0;
}

/* 1 LSB in SI of the default configuration for each part. */
static void check_truth(const struct sample *s, const struct sim_lsm303 *sim, enum sim_part part,
			const char *what)
{
	const double accel_lsb = (part == SIM_PART_LSM303AGR ? 0.98e-3 : 1e-3) * 9.80665;
	const double dlhc_mag[3] = { 100.0 / 855, 100.0 / 855, 100.0 / 760 };
	struct sim_world_state w;

	sim_lsm303_truth(sim, &w);
	for (int i = 0; i < 3; i++) {
		double mag_lsb = part == SIM_PART_LSM303AGR ? 0.15 : dlhc_mag[i];

		CHECK_MSG(fabs(s->accel_mps2[i] - w.accel_mps2[i]) <= accel_lsb,
			  "%s accel[%d] %.5f vs %.5f", what, i, s->accel_mps2[i], w.accel_mps2[i]);
		CHECK_MSG(fabs(s->mag_ut[i] - w.mag_ut[i]) <= mag_lsb, "%s mag[%d] %.4f vs %.4f", what,
			  i, s->mag_ut[i], w.mag_ut[i]);
	}
}

struct fault_case {
	enum sim_fault fault;
	int code;            /* what sample_read must return */
	const char *words;   /* what the message must say */
};

static void test_bus_faults(enum sim_part part)
{
	static const struct fault_case cases[] = {
		{ SIM_FAULT_NACK, -EREMOTEIO, "check the wiring" },
		{ SIM_FAULT_ABSENT, -ENXIO, "check the wiring" },
		{ SIM_FAULT_EIO, -EIO, "Input/output error" },
	};
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	struct error_info err;
	double t = 0;

	params_clean(&p, part);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, &err), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);

	for (size_t k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
		const struct fault_case *c = &cases[k];
		const char *name = sim_fault_name(c->fault);
		unsigned long errors = dev.counters.errors;
		unsigned long reinits = dev.counters.reinits;
		struct sample before = s;
		int rc;

		t += 0.05;
		sim_lsm303_set_time(sim, t);
		sim_lsm303_inject_fault(sim, c->fault, 0.05);
		rc = lsm303_sample_read(&dev, &s, &err);
		CHECK_MSG(rc == c->code, "%s %s: rc %d, want %d", sim_part_name(part), name, rc, c->code);
		CHECK_MSG(strstr(err.text, c->words) && strstr(err.text, "sim") &&
				  strstr(err.text, "reading the"),
			  "%s: %s", name, err.text);
		CHECK(dev.counters.errors == errors + 1);
		CHECK(dev.fresh == 0);
		CHECK(!memcmp(&s, &before, sizeof(s))); /* nothing passed on */

		/* Re-init while the fault lasts fails the same way and leaves the driver
		 * unconfigured: no stale reading comes out of it. */
		rc = lsm303_reinit(&dev, &err);
		CHECK_MSG(rc == c->code, "%s reinit during fault: %d (%s)", name, rc, err.text);
		CHECK_MSG(strstr(err.text, "re-initialising"), "%s", err.text);
		CHECK(!dev.configured);
		t += 0.1; /* fault over */
		sim_lsm303_set_time(sim, t);
		CHECK_INT_EQ(lsm303_sample_read(&dev, &s, &err), -EIO);
		CHECK_MSG(strstr(err.text, "re-initialise"), "%s", err.text);

		CHECK_INT_EQ(lsm303_reinit(&dev, &err), 0);
		CHECK(dev.counters.reinits == reinits + 1);
		CHECK_INT_EQ(lsm303_verify(&dev, &err), 0);
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		check_truth(&s, sim, part, name);
	}
	sim_lsm303_destroy(sim);
}

/* Brown-out: the bus keeps working but the control registers are back at their reset
 * values. lsm303_verify names the register; lsm303_reinit restores the configuration. */
static void test_reset(enum sim_part part)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	struct error_info err;
	uint8_t mag_ctrl = part == SIM_PART_LSM303AGR ? 0x60 : 0x02;
	uint8_t mag_value = part == SIM_PART_LSM303AGR ? 0x8C : 0x00;
	double t = 0;
	int rc;

	params_clean(&p, part);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, &err), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);

	sim_lsm303_inject_fault(sim, SIM_FAULT_RESET, 0.01);
	t += 0.02;
	sim_lsm303_set_time(sim, t);
	rc = lsm303_verify(&dev, &err);
	CHECK_INT_EQ(rc, -ESTALE);
	/* The first changed register in write order, with found and expected values. */
	CHECK_MSG(strstr(err.text, part == SIM_PART_LSM303AGR ? "TEMP_CFG_REG_A (0x1f) reads 0x00, expected 0xc0"
							       : "CTRL_REG4_A (0x23) reads 0x00, expected 0x88") &&
			  strstr(err.text, "control registers changed") && strstr(err.text, "re-initialise"),
		  "%s", err.text);
	CHECK(dev.counters.verify_mismatches == 1);
	CHECK_INT_EQ(lsm303_reinit(&dev, &err), 0);
	CHECK_INT_EQ(lsm303_verify(&dev, &err), 0);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x57);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, mag_ctrl), mag_value);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	check_truth(&s, sim, part, "after reset");
	sim_lsm303_destroy(sim);
}

/* Nothing at the address when opening: the message says where to look. */
static void test_absent_at_open(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct error_info err;

	params_clean(&p, SIM_PART_LSM303DLHC);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	sim_lsm303_inject_fault(sim, SIM_FAULT_ABSENT, 1.0);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, &err), -ENXIO);
	CHECK_MSG(strstr(err.text, "0x19") && strstr(err.text, "wiring") && strstr(err.text, "i2cdetect"),
		  "%s", err.text);
	sim_lsm303_destroy(sim);
}

/* A different chip at 0x19 (WHO_AM_I_A = 0x44, no magnetometer) is refused. */
static void test_foreign(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct lsm303_settings set;
	struct error_info err;
	enum lsm303_part_id found;

	params_clean(&p, SIM_PART_FOREIGN);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_detect(&bus, &found, &err), -ENODEV);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, &err), -ENODEV);
	CHECK_MSG(strstr(err.text, "0x44") && strstr(err.text, "0x33") && strstr(err.text, "WHO_AM_I_A") &&
			  strstr(err.text, "LSM303DLHC"),
		  "%s", err.text);
	/* The same with a configured part: still the identity message, not a mismatch. */
	lsm303_settings_defaults(&set);
	set.part = LSM303_PART_AGR;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), -ENODEV);
	CHECK_MSG(strstr(err.text, "0x44"), "%s", err.text);
	/* Nothing was configured on the foreign device. */
	{
		struct sim_lsm303_counters c;

		sim_lsm303_counters(sim, &c);
		CHECK_INT_EQ(c.writes, 0);
	}
	sim_lsm303_destroy(sim);
}

/* Accelerometer clipping at +-2 g under heavy vibration: flagged, never passed on. */
static void test_accel_saturation(enum sim_part part)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	int flagged = 0, clean = 0;
	double t = 0;

	params_clean(&p, part);
	p.vibration_mps2 = 30.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	for (int i = 0; i < 400; i++) {
		t += 0.0025;
		sim_lsm303_set_time(sim, t);
		if (lsm303_sample_read(&dev, &s, NULL) != 0 || !(dev.fresh & LSM303_FRESH_ACCEL))
			continue;
		if (s.saturated & SAMPLE_SAT_ACCEL_ANY) {
			flagged++;
			CHECK(!s.has_accel);
		} else {
			clean++;
			CHECK(s.has_accel);
			for (int k = 0; k < 3; k++)
				CHECK(s.accel_raw[k] > -2048 && s.accel_raw[k] < 2047);
		}
	}
	CHECK_MSG(flagged > 5 && clean > 5, "%s: %d saturated, %d clean", sim_part_name(part), flagged,
		  clean);
	sim_lsm303_destroy(sim);
}

/* Polling slower than the ODR loses samples: counted as overruns (ZYXOR); polling
 * faster than the ODR loses none. */
static void test_overrun(enum sim_part part)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	double t = 0;

	params_clean(&p, part);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	for (int i = 0; i < 200; i++) {
		t += 0.001;
		sim_lsm303_set_time(sim, t);
		lsm303_sample_read(&dev, &s, NULL);
	}
	CHECK_MSG(dev.counters.overruns == 0, "%s fast polling: %lu overruns", sim_part_name(part),
		  dev.counters.overruns);
	for (int i = 0; i < 10; i++) {
		t += 0.05; /* 20 Hz polling of a 100 Hz accelerometer */
		sim_lsm303_set_time(sim, t);
		CHECK_INT_EQ(lsm303_sample_read(&dev, &s, NULL), 0);
	}
	CHECK_MSG(dev.counters.overruns >= 10, "%s slow polling: %lu overruns", sim_part_name(part),
		  dev.counters.overruns);
	sim_lsm303_destroy(sim);
}

int main(void)
{
	test_overrun(SIM_PART_LSM303DLHC);
	test_overrun(SIM_PART_LSM303AGR);
	test_bus_faults(SIM_PART_LSM303DLHC);
	test_bus_faults(SIM_PART_LSM303AGR);
	test_reset(SIM_PART_LSM303DLHC);
	test_reset(SIM_PART_LSM303AGR);
	test_absent_at_open();
	test_foreign();
	test_accel_saturation(SIM_PART_LSM303DLHC);
	test_accel_saturation(SIM_PART_LSM303AGR);
	return check_exit();
}
