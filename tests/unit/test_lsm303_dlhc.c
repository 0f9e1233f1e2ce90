/* test_lsm303_dlhc: the driver against the simulated LSM303DLHC: detection, the exact
 * control-register bytes written, scaling of every axis to within 1 LSB of the world's
 * ground truth, output order/byte order, saturation (-4096 overflow) and temperature.
 *
 * Expected register bytes are written out by hand from the datasheet (DocID018771), not
 * taken from the driver's table, so a table error fails here. */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "lsm303_sim_read.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sim/sim_world.h"

/* One LSB in SI at the default ranges: accel +-2 g HR 1 mg; mag +-1.9 gauss X/Y 855 LSB/gauss, Z 760. */
#define ACCEL_LSB_2G (1e-3 * 9.80665)

static void params_clean(struct sim_params *p)
{
	sim_params_defaults(p);
	p->part = SIM_PART_LSM303DLHC;
	p->motion = SIM_MOTION_STATIC;
	p->mag_noise_ut = 0.0;
	p->accel_noise_mps2 = 0.0;
}

static void check_against_truth(const struct sample *s, const struct sim_lsm303 *sim, double accel_lsb,
				const double mag_lsb[3], const char *what)
{
	struct sim_world_state w;

	sim_lsm303_truth(sim, &w);
	for (int i = 0; i < 3; i++) {
		CHECK_MSG(fabs(s->accel_mps2[i] - w.accel_mps2[i]) <= accel_lsb,
			  "%s accel[%d] %.5f vs truth %.5f", what, i, s->accel_mps2[i], w.accel_mps2[i]);
		CHECK_MSG(fabs(s->mag_ut[i] - w.mag_ut[i]) <= mag_lsb[i],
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
	CHECK_INT_EQ(found, LSM303_PART_DLHC);

	/* A high-pass filter left on the outputs by another program must be cleared. */
	CHECK_INT_EQ(bus_write(&bus, 0x19, 0x21, 0x08), 0);

	lsm303_settings_defaults(&set);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK(dev.part && dev.part->id == LSM303_PART_DLHC);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x21), 0x00);
	CHECK_NEAR(dev.chosen.accel_odr_hz, 100.0, 0);
	CHECK_NEAR(dev.chosen.accel_range_g, 2.0, 0);
	CHECK_NEAR(dev.chosen.mag_odr_hz, 75.0, 0);
	CHECK_NEAR(dev.chosen.mag_range_gauss, 1.9, 0);
	/* CTRL_REG1_A: ODR 0101 (100 Hz), LPen 0, Z/Y/X on. CTRL_REG4_A: BDU, FS 00, HR. */
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x57);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0x88);
	/* CRA_REG_M: TEMP_EN, DO 110 (75 Hz). CRB_REG_M: GN 010 (1.9 gauss). MR_REG_M continuous. */
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x00), 0x98);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x01), 0x40);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x02), 0x00);
	CHECK_INT_EQ(lsm303_verify(&dev, &err), 0);

	/* Other settings: 50 Hz / 4 g accel; mag 200 Hz rounds up to 220 Hz, 1.0 gauss up to 1.3. */
	set.accel_odr_hz = 50;
	set.accel_range_g = 4;
	set.mag_odr_hz = 200;
	set.mag_range_gauss = 1.0;
	set.part = LSM303_PART_DLHC;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK_NEAR(dev.chosen.mag_odr_hz, 220.0, 0);
	CHECK_NEAR(dev.chosen.mag_range_gauss, 1.3, 0);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x47);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0x98);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x00), 0x9C);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x01), 0x20);

	/* 16 g, 8.1 gauss, 1 Hz / 0.75 Hz. */
	set.accel_odr_hz = 1;
	set.accel_range_g = 16;
	set.mag_odr_hz = 0.5;
	set.mag_range_gauss = 8.1;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), 0);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x20), 0x17);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x19, 0x23), 0xB8);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x00), 0x80);
	CHECK_INT_EQ(sim_lsm303_peek(sim, 0x1E, 0x01), 0xE0);

	/* A configured part that disagrees with the board: an error naming both. */
	set.part = LSM303_PART_AGR;
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "lsm303agr") && strstr(err.text, "LSM303DLHC"), "%s", err.text);

	sim_lsm303_destroy(sim);
}

/* Every axis of both sensors, in several poses, to within 1 LSB of the truth. */
static void test_scaling_and_byte_order(void)
{
	static const double poses[][3] = {
		{ 30, 10, -20 }, { 200, -35, 40 }, { 0, 0, 180 }, { 123, 60, 5 }, { 300, -70, -150 },
	};
	/* Field along one body axis at a time (mostly): high bytes non-zero, both signs,
	 * X/Z/Y output order and the different Z gain all show up as a wrong axis. */
	static const struct {
		double field_ned[3];
		double heading, pitch, roll;
	} fields[] = {
		{ { 60, 0, 5 }, 0, 0, 0 },    /* +x */
		{ { 60, 0, 5 }, 180, 0, 0 },  /* -x */
		{ { 60, 0, 5 }, 90, 0, 0 },   /* +-y */
		{ { 60, 0, 5 }, 270, 0, 0 },  /* -+y */
		{ { 3, 0, 70 }, 0, 0, 0 },    /* z */
		{ { 3, 0, 70 }, 0, 0, 180 },  /* -z */
	};
	const double mag_lsb[3] = { 100.0 / 855, 100.0 / 855, 100.0 / 760 };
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
		t += 0.1; /* let any earlier latched sample age out */
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		CHECK(s.has_accel && s.has_mag && s.saturated == 0);
		snprintf(what, sizeof(what), "pose %zu", k);
		check_against_truth(&s, sim, ACCEL_LSB_2G, mag_lsb, what);
		/* Raw counts are the SI values over the datasheet gain, reordered to x, y, z. */
		CHECK_NEAR(s.mag_raw[2], s.mag_ut[2] * 7.60, 1e-6);
		CHECK_NEAR(s.mag_raw[1], s.mag_ut[1] * 8.55, 1e-6);
		CHECK_NEAR(s.accel_raw[0], s.accel_mps2[0] / ACCEL_LSB_2G, 1e-6);
	}

	for (size_t k = 0; k < sizeof(fields) / sizeof(fields[0]); k++) {
		char what[64];
		int big = 0;

		memcpy(p.earth_field_ned_ut, fields[k].field_ned, sizeof(p.earth_field_ned_ut));
		p.heading_deg = fields[k].heading;
		p.pitch_deg = fields[k].pitch;
		p.roll_deg = fields[k].roll;
		sim_lsm303_set_params(sim, &p);
		t += 0.1;
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		snprintf(what, sizeof(what), "field %zu", k);
		check_against_truth(&s, sim, ACCEL_LSB_2G, mag_lsb, what);
		sim_lsm303_truth(sim, &w);
		for (int i = 1; i < 3; i++)
			if (fabs(w.mag_ut[i]) > fabs(w.mag_ut[big]))
				big = i;
		/* The dominant axis: right sign and > 256 counts (so the high byte matters). */
		CHECK_MSG(s.mag_ut[big] * w.mag_ut[big] > 0 && abs(s.mag_raw[big]) > 256,
			  "%s axis %d: %.2f uT (raw %d) vs truth %.2f", what, big, s.mag_ut[big],
			  s.mag_raw[big], w.mag_ut[big]);
	}
	sim_lsm303_destroy(sim);
}

/* A hard-iron field beyond the +-1.9 gauss range: the DLHC reports -4096 on that axis;
 * the axis is flagged and the mag is not passed on as a reading. */
static void test_saturation(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	double t = 0;

	params_clean(&p);
	p.hard_iron_ut[1] = 400.0; /* 4 gauss on y */
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK_MSG(s.saturated & SAMPLE_SAT_MAG_Y, "saturated = 0x%x", s.saturated);
	CHECK(!(s.saturated & (SAMPLE_SAT_MAG_X | SAMPLE_SAT_MAG_Z | SAMPLE_SAT_ACCEL_ANY)));
	CHECK(!s.has_mag);
	CHECK(s.has_accel);
	CHECK_INT_EQ(s.mag_raw[1], -4096);
	CHECK(dev.counters.saturated > 0);

	/* Back in range (raise the gain range instead): a valid reading again. */
	{
		struct lsm303_settings set;
		const double mag_lsb[3] = { 100.0 / 330, 100.0 / 330, 100.0 / 295 };

		lsm303_settings_defaults(&set);
		set.mag_range_gauss = 5.6;
		CHECK_INT_EQ(lsm303_open(&dev, &bus, &set, NULL), 0);
		t += 0.1;
		CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
		CHECK(s.has_mag && s.saturated == 0);
		check_against_truth(&s, sim, ACCEL_LSB_2G, mag_lsb, "5.6 gauss");
	}
	sim_lsm303_destroy(sim);
}

/* The DLHC temperature has no specified offset: only changes are compared (8 LSB/degC). */
static void test_temperature(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct lsm303 dev;
	struct sample s;
	double t = 0, t20;

	params_clean(&p);
	p.temperature_c = 20.0;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, NULL, NULL), 0);
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK(s.has_temperature);
	CHECK(!dev.part->temp.absolute);
	t20 = s.temperature_c;
	p.temperature_c = 32.5;
	sim_lsm303_set_params(sim, &p);
	t += 0.1;
	CHECK_INT_EQ(read_both(&dev, sim, &t, &s), 0);
	CHECK_NEAR(s.temperature_c - t20, 12.5, 2.0 / 8.0);
	sim_lsm303_destroy(sim);
}

int main(void)
{
	test_detect_and_registers();
	test_scaling_and_byte_order();
	test_saturation();
	test_temperature();
	return check_exit();
}
