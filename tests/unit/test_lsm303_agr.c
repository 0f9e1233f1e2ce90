/* test_lsm303_agr: the driver against the simulated LSM303AGR: detection, the exact
 * control-register bytes written, scaling of every axis to within 1 LSB of the world's
 * ground truth, byte order, offset cancellation, saturation (clipped output) and the
 * temperature sensor.
 *
 * Expected register bytes are written out by hand from the datasheet (DocID027765), not
 * taken from the driver's table, so a table error fails here. */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "lsm303_sim_read.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sim/sim_world.h"

/* One LSB in SI: accel +-2 g high resolution 0.98 mg; mag 1.5 mgauss = 0.15 uT. */
#define ACCEL_LSB_2G (0.98e-3 * 9.80665)
#define MAG_LSB_UT 0.15

static void params_clean(struct sim_params *p)
{
	sim_params_defaults(p);
	p->part = SIM_PART_LSM303AGR;
	p->motion = SIM_MOTION_STATIC;
	p->mag_noise_ut = 0.0;
	p->accel_noise_mps2 = 0.0;
}

static void check_against_truth(const struct sample *s, const struct sim_lsm303 *sim, double accel_lsb,
				const char *what)
{
	struct sim_world_state w;

	sim_lsm303_truth(sim, &w);
	for (int i = 0; i < 3; i++) {
		CHECK_MSG(fabs(s->accel_mps2[i] - w.accel_mps2[i]) <= accel_lsb,
			  "%s accel[%d] %.5f vs truth %.5f", what, i, s->accel_mps2[i], w.accel_mps2[i]);
		CHECK_MSG(fabs(s->mag_ut[i] - w.mag_ut[i]) <= MAG_LSB_UT,
			  "%s mag[%d] %.4f vs truth %.4f", what, i, s->mag_ut[i], w.mag_ut[i]);
	}
}

static void test_detect_and_registers(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct lsm303_settings set;
	struct error_info err;
	enum lsm303_part_id found = LSM303_PART_AUTO;

	params_clean(&p);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);

	CHECK_INT_EQ(lsm303_detect(&bus, &found, &err), 0);
	CHECK_INT_EQ(found, LSM303_PART_AGR);

	/* Leftovers of another program: high-pass filter on the outputs, chip-side hard-iron
	 * offsets. Opening must clear them. */
	CHECK_INT_EQ(bus_write(&bus, 0x19, 0x21, 0x08), 0);
	for (uint8_t r = 0x45; r <= 0x4A; r++)
		CHECK_INT_EQ(bus_write(&bus, 0x1E, r, 0x5A), 0);

	lsm303_settings_defaults(&set);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK(dev.part && dev.part->id == LSM303_PART_AGR);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x21), 0x00);
	for (uint8_t r = 0x45; r <= 0x4A; r++)
		CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, r), 0x00);
	CHECK_NEAR(dev.chosen.accel_odr_hz, 100.0, 0);
	CHECK_NEAR(dev.chosen.mag_odr_hz, 100.0, 0); /* 75 requested: next AGR rate up */
	CHECK_NEAR(dev.chosen.mag_range_gauss, 50.0, 0);
	CHECK(!dev.chosen.mag_offset_cancellation);
	/* TEMP_CFG_REG_A: TEMP_EN 11. CTRL_REG1_A: 100 Hz, all axes. CTRL_REG4_A: BDU, 2 g, HR. */
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x1F), 0xC0);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x57);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0x88);
	/* CFG_REG_A_M: COMP_TEMP_EN, high resolution, 100 Hz (11), continuous (00).
	 * CFG_REG_B_M: LPF, no offset cancellation. CFG_REG_C_M: BDU. */
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x60), 0x8C);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x61), 0x01);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x62), 0x10);
	CHECK_INT_EQ(lsm303_verify(&dev, &err), 0);

	set.part = LSM303_PART_AGR;
	set.accel_odr_hz = 400;
	set.accel_range_g = 8;
	set.mag_odr_hz = 12;
	set.mag_offset_cancellation = true;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK_NEAR(dev.chosen.mag_odr_hz, 20.0, 0);
	CHECK(dev.chosen.mag_offset_cancellation);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x77);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0xA8);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x60), 0x84);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x61), 0x03);

	set.mag_odr_hz = 1;
	set.accel_odr_hz = 2000; /* above every rate: the fastest, 1.344 kHz */
	set.accel_range_g = 3;   /* rounds up to 4 g */
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK_NEAR(dev.chosen.accel_odr_hz, 1344.0, 0);
	CHECK_NEAR(dev.chosen.accel_range_g, 4.0, 0);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x97);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0x98);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x60), 0x80);

	set.part = LSM303_PART_DLHC;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "lsm303dlhc") && strstr(err.text, "LSM303AGR"), "%s", err.text);

	sim_lsm303_destroy(sim);
}

static void test_scaling_and_byte_order(void)
{
	static const double poses[][3] = {
		{ 30, 10, -20 }, { 200, -35, 40 }, { 0, 0, 180 }, { 123, 60, 5 }, { 300, -70, -150 },
	};
	static const struct {
		double field_ned[3];
		double heading, roll;
	} fields[] = {
		{ { 60, 0, 5 }, 0, 0 }, { { 60, 0, 5 }, 180, 0 }, { { 60, 0, 5 }, 90, 0 },
		{ { 60, 0, 5 }, 270, 0 }, { { 3, 0, 70 }, 0, 0 }, { { 3, 0, 70 }, 0, 180 },
	};
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	struct sim_world_state w;
	double t = 0;

	params_clean(&p);
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);

	for (size_t k = 0; k < sizeof(poses) / sizeof(poses[0]); k++) {
		char what[64];

		p.heading_deg = poses[k][0];
		p.pitch_deg = poses[k][1];
		p.roll_deg = poses[k][2];
		sim_lsm303_set_params(sim, &p);
		t += 0.1;
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		CHECK(s.has_accel && s.has_mag && s.saturated == 0);
		snprintf(what, sizeof(what), "pose %zu", k);
		check_against_truth(&s, sim, ACCEL_LSB_2G, what);
		CHECK_NEAR(s.mag_raw[0], s.mag_ut[0] / MAG_LSB_UT, 1e-6);
		CHECK_NEAR(s.accel_raw[2], s.accel_mps2[2] / ACCEL_LSB_2G, 1e-6);
	}

	for (size_t k = 0; k < sizeof(fields) / sizeof(fields[0]); k++) {
		char what[64];
		int big = 0;

		memcpy(p.earth_field_ned_ut, fields[k].field_ned, sizeof(p.earth_field_ned_ut));
		p.heading_deg = fields[k].heading;
		p.pitch_deg = 0;
		p.roll_deg = fields[k].roll;
		sim_lsm303_set_params(sim, &p);
		t += 0.1;
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		snprintf(what, sizeof(what), "field %zu", k);
		check_against_truth(&s, sim, ACCEL_LSB_2G, what);
		sim_lsm303_truth(sim, &w);
		for (int i = 1; i < 3; i++)
			if (fabs(w.mag_ut[i]) > fabs(w.mag_ut[big]))
				big = i;
		CHECK_MSG(s.mag_ut[big] * w.mag_ut[big] > 0 && abs(s.mag_raw[big]) > 256,
			  "%s axis %d: %.2f uT (raw %d) vs truth %.2f", what, big, s.mag_ut[big],
			  s.mag_raw[big], w.mag_ut[big]);
	}
	sim_lsm303_destroy(sim);
}

/* The AGR's own zero-gauss offset shows up unless OFF_CANC is on. */
static void test_offset_cancellation(void)
{
	static const double offset_ut[3] = { 6.0, -4.5, 3.0 };
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct lsm303_settings set;
	struct sample s;
	struct sim_world_state w;
	double t = 0;

	params_clean(&p);
	p.heading_deg = 40;
	memcpy(p.agr_zero_offset_ut, offset_ut, sizeof(offset_ut));
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);

	lsm303_settings_defaults(&set);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	sim_lsm303_truth(sim, &w);
	for (int i = 0; i < 3; i++)
		CHECK_NEAR(s.mag_ut[i] - w.mag_ut[i], offset_ut[i], MAG_LSB_UT);

	set.mag_offset_cancellation = true;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, NULL), 0);
	t += 0.1;
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	check_against_truth(&s, sim, ACCEL_LSB_2G, "offset cancellation on");
	sim_lsm303_destroy(sim);
}

/* 60 gauss of hard iron on z exceeds the +-50 gauss (16-bit) range: clipped, flagged. */
static void test_saturation(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	double t = 0;

	params_clean(&p);
	p.hard_iron_ut[2] = -6000.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK_MSG(s.saturated & SAMPLE_SAT_MAG_Z, "saturated = 0x%x", s.saturated);
	CHECK(!(s.saturated & (SAMPLE_SAT_MAG_X | SAMPLE_SAT_MAG_Y | SAMPLE_SAT_ACCEL_ANY)));
	CHECK(!s.has_mag);
	CHECK(s.has_accel);
	CHECK_MSG(s.mag_raw[2] <= -32767, "raw z %d", s.mag_raw[2]);

	/* Gone again: the next reading is valid (saturation is per reading, not latched). */
	p.hard_iron_ut[2] = 0.0;
	sim_lsm303_set_params(sim, &p);
	t += 0.1;
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK(s.has_mag && s.saturated == 0);
	check_against_truth(&s, sim, ACCEL_LSB_2G, "after saturation");
	sim_lsm303_destroy(sim);
}

/* AGR temperature: 0 at the nominal 25 degC, 1 digit/degC at 8 bits. */
static void test_temperature(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	double t = 0;

	params_clean(&p);
	p.temperature_c = 31.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK(s.has_temperature);
	CHECK(dev.part->temp.absolute);
	CHECK_NEAR(s.temperature_c, 31.0, 1.0);
	p.temperature_c = 12.0;
	sim_lsm303_set_params(sim, &p);
	t += 0.1;
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK_NEAR(s.temperature_c, 12.0, 1.0);
	sim_lsm303_destroy(sim);
}

int main(void)
{
	test_detect_and_registers();
	test_scaling_and_byte_order();
	test_offset_cancellation();
	test_saturation();
	test_temperature();
	return check_exit();
}
