/* sim_lsm303: the register-level simulator through the bus interface, decoding raw
 * bytes by hand (datasheet encodings) and comparing with the latched ground truth. */
#include <errno.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include "check.h"

#include "headingd/sensor/bus.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/base/vec3.h"

#define ACC 0x19
#define MAG 0x1E
#define G0 STANDARD_GRAVITY_MPS2

struct rig {
	struct sim_lsm303 *sim;
	struct bus bus;
};

static void rig_open(struct rig *r, const struct sim_params *p)
{
	r->sim = sim_lsm303_create(p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(r->sim, &r->bus);
}

static void rig_close(struct rig *r)
{
	bus_close(&r->bus);
	sim_lsm303_destroy(r->sim);
}

static uint8_t rd(struct rig *r, uint8_t addr, uint8_t reg)
{
	uint8_t v = 0xEE;

	CHECK_INT_EQ(bus_read(&r->bus, addr, reg, &v, 1), 0);
	return v;
}

static void wr(struct rig *r, uint8_t addr, uint8_t reg, uint8_t v)
{
	CHECK_INT_EQ(bus_write(&r->bus, addr, reg, v), 0);
}

static void quiet_params(struct sim_params *p, enum sim_part part)
{
	sim_params_defaults(p);
	p->part = part;
	p->mag_noise_ut = 0.0;
	p->accel_noise_mps2 = 0.0;
	p->heading_deg = 37.0;
	p->pitch_deg = 25.0;
	p->roll_deg = -40.0;
}

static int16_t le16(const uint8_t *b)
{
	return (int16_t)(uint16_t)(b[0] | (b[1] << 8));
}

static int16_t be16(const uint8_t *b)
{
	return (int16_t)(uint16_t)((b[0] << 8) | b[1]);
}

static void test_defaults(void)
{
	struct sim_params p;
	struct rig r;
	uint8_t b[4];

	sim_params_defaults(&p);
	rig_open(&r, &p);
	CHECK_INT_EQ(rd(&r, ACC, 0x0F), 0x33);
	CHECK_INT_EQ(rd(&r, ACC, 0x20), 0x07);
	CHECK_INT_EQ(rd(&r, ACC, 0x23), 0x00);
	CHECK_INT_EQ(rd(&r, ACC, 0x2F), 0x20);
	CHECK_INT_EQ(rd(&r, MAG, 0x00), 0x10);
	CHECK_INT_EQ(rd(&r, MAG, 0x01), 0x20);
	CHECK_INT_EQ(rd(&r, MAG, 0x02), 0x03);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x0A, b, 3), 0);
	CHECK(b[0] == 'H' && b[1] == '4' && b[2] == '3');
	CHECK_INT_EQ(rd(&r, MAG, 0x4F), 0x00); /* no WHO_AM_I_M on the DLHC */
	CHECK_INT_EQ(bus_read(&r.bus, 0x1D, 0x0F, b, 1), -ENXIO);
	CHECK_INT_EQ(bus_write(&r.bus, 0x6B, 0x00, 1), -ENXIO);
	/* Writes to read-only registers are ignored. */
	wr(&r, ACC, 0x0F, 0x55);
	CHECK_INT_EQ(rd(&r, ACC, 0x0F), 0x33);
	rig_close(&r);

	p.part = SIM_PART_LSM303AGR;
	rig_open(&r, &p);
	CHECK_INT_EQ(rd(&r, ACC, 0x0F), 0x33);
	CHECK_INT_EQ(rd(&r, ACC, 0x20), 0x07);
	CHECK_INT_EQ(rd(&r, ACC, 0x1F), 0x00);
	CHECK_INT_EQ(rd(&r, MAG, 0x4F), 0x40);
	CHECK_INT_EQ(rd(&r, MAG, 0x60), 0x03);
	CHECK_INT_EQ(rd(&r, MAG, 0x61), 0x00);
	CHECK_INT_EQ(rd(&r, MAG, 0x62), 0x00);
	CHECK_INT_EQ(rd(&r, MAG, 0x63), 0xE0);
	CHECK_INT_EQ(rd(&r, MAG, 0x0A), 0x00); /* no IRA on the AGR */
	rig_close(&r);

	p.part = SIM_PART_FOREIGN;
	rig_open(&r, &p);
	CHECK_INT_EQ(rd(&r, ACC, 0x0F), 0x44);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x0A, b, 3), -ENXIO);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x4F, b, 1), -ENXIO);
	rig_close(&r);
}

/* Count the new samples seen in duration_s when polling status every 1 ms and
 * reading the outputs whenever data is ready. */
static int count_samples(struct rig *r, uint8_t addr, uint8_t status_reg, uint8_t ready_mask,
			 uint8_t out_reg, double *t, double duration_s)
{
	int n = 0;
	double end = *t + duration_s;
	uint8_t b[6];

	for (; *t < end - 1e-9; *t += 0.001) {
		sim_lsm303_set_time(r->sim, *t);
		if (rd(r, addr, status_reg) & ready_mask) {
			n++;
			CHECK_INT_EQ(bus_read(&r->bus, addr, out_reg, b, 6), 0);
		}
	}
	return n;
}

static void test_rates(void)
{
	struct sim_params p;
	struct rig r;
	double t = 0.0;

	sim_params_defaults(&p);
	rig_open(&r, &p);
	/* Power-down after reset: nothing. */
	CHECK_INT_EQ(count_samples(&r, ACC, 0x27, 0x08, 0xA8, &t, 0.5), 0);
	CHECK_INT_EQ(count_samples(&r, MAG, 0x09, 0x01, 0x03, &t, 0.5), 0);
	wr(&r, ACC, 0x20, 0x57); /* 100 Hz, all axes */
	CHECK_INT_EQ(count_samples(&r, ACC, 0x27, 0x08, 0xA8, &t, 1.0), 100);
	wr(&r, ACC, 0x20, 0x27); /* 10 Hz */
	CHECK_INT_EQ(count_samples(&r, ACC, 0x27, 0x08, 0xA8, &t, 1.0), 10);
	wr(&r, ACC, 0x20, 0x07); /* power-down */
	CHECK_INT_EQ(count_samples(&r, ACC, 0x27, 0x08, 0xA8, &t, 0.5), 0);
	wr(&r, MAG, 0x00, 0x14); /* DO = 101: 30 Hz */
	wr(&r, MAG, 0x02, 0x00); /* continuous */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x09, 0x01, 0x03, &t, 1.0), 30);
	wr(&r, MAG, 0x00, 0x18); /* 75 Hz */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x09, 0x01, 0x03, &t, 1.0), 75);
	wr(&r, MAG, 0x02, 0x03); /* sleep */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x09, 0x01, 0x03, &t, 0.5), 0);
	/* Single conversion: one sample, then MD reads back sleep. */
	wr(&r, MAG, 0x02, 0x01);
	CHECK_INT_EQ(count_samples(&r, MAG, 0x09, 0x01, 0x03, &t, 0.5), 1);
	CHECK_INT_EQ(rd(&r, MAG, 0x02), 0x03);
	rig_close(&r);

	p.part = SIM_PART_LSM303AGR;
	rig_open(&r, &p);
	t = 0.0;
	CHECK_INT_EQ(count_samples(&r, MAG, 0x67, 0x08, 0xE8, &t, 0.5), 0);
	wr(&r, MAG, 0x60, 0x8C); /* COMP_TEMP_EN, 100 Hz, continuous */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x67, 0x08, 0xE8, &t, 1.0), 100);
	wr(&r, MAG, 0x60, 0x84); /* 20 Hz */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x67, 0x08, 0xE8, &t, 1.0), 20);
	wr(&r, MAG, 0x60, 0x81); /* single */
	CHECK_INT_EQ(count_samples(&r, MAG, 0x67, 0x08, 0xE8, &t, 0.5), 1);
	CHECK_INT_EQ(rd(&r, MAG, 0x60) & 3, 3);
	wr(&r, ACC, 0x20, 0x47); /* 50 Hz */
	CHECK_INT_EQ(count_samples(&r, ACC, 0x27, 0x08, 0xA8, &t, 1.0), 50);
	rig_close(&r);
}

/* Accel scaling in each mode and range: decode by hand, compare with the truth. */
static void check_accel_scale(enum sim_part part, uint8_t ctrl1, uint8_t ctrl4, int shift, double mg_per_lsb)
{
	struct sim_params p;
	struct sim_world_state truth;
	struct rig r;
	uint8_t b[6];

	quiet_params(&p, part);
	rig_open(&r, &p);
	wr(&r, ACC, 0x20, ctrl1);
	wr(&r, ACC, 0x23, ctrl4);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x28 | 0x80, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	for (int i = 0; i < 3; i++) {
		int counts = le16(b + 2 * i) >> shift;
		double a = counts * mg_per_lsb / 1000.0 * G0;

		CHECK_MSG(fabs(a - truth.accel_mps2[i]) <= 0.5 * mg_per_lsb / 1000.0 * G0 + 1e-9,
			  "part %d ctrl1 %02x ctrl4 %02x axis %d: %.5f vs truth %.5f", part, ctrl1, ctrl4, i, a,
			  truth.accel_mps2[i]);
		/* The low bits below the resolution are zero. */
		CHECK_INT_EQ(le16(b + 2 * i) & ((1 << shift) - 1), 0);
	}
	rig_close(&r);
}

static void test_accel_scaling(void)
{
	static const double dlhc[4] = { 1, 2, 4, 12 };
	static const double agr_hr[4] = { 0.98, 1.95, 3.9, 11.72 };
	static const double agr_nm[4] = { 3.9, 7.82, 15.63, 46.9 };
	static const double agr_lp[4] = { 15.63, 31.26, 62.52, 187.58 };

	for (int fs = 0; fs < 4; fs++) {
		uint8_t c4 = (uint8_t)(fs << 4);

		check_accel_scale(SIM_PART_LSM303DLHC, 0x57, c4 | 0x88, 4, dlhc[fs]);
		check_accel_scale(SIM_PART_LSM303DLHC, 0x57, c4, 6, 4 * dlhc[fs]);
		check_accel_scale(SIM_PART_LSM303DLHC, 0x5F, c4, 8, 16 * dlhc[fs]);
		check_accel_scale(SIM_PART_LSM303AGR, 0x57, c4 | 0x88, 4, agr_hr[fs]);
		check_accel_scale(SIM_PART_LSM303AGR, 0x57, c4, 6, agr_nm[fs]);
		check_accel_scale(SIM_PART_LSM303AGR, 0x5F, c4, 8, agr_lp[fs]);
	}
}

static void test_mag_scaling(void)
{
	static const double xy[8] = { 0, 1100, 855, 670, 450, 400, 330, 230 };
	static const double z[8] = { 0, 980, 760, 600, 400, 355, 295, 205 };
	struct sim_params p;
	struct sim_world_state truth;
	struct rig r;
	uint8_t b[6];

	quiet_params(&p, SIM_PART_LSM303DLHC);
	p.hard_iron_ut[0] = 12.0; /* make the axes distinct */
	rig_open(&r, &p);
	wr(&r, MAG, 0x02, 0x00);
	for (int gn = 1; gn < 8; gn++) {
		double got[3];

		wr(&r, MAG, 0x01, (uint8_t)(gn << 5));
		sim_lsm303_set_time(r.sim, gn * 1.0);
		CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 6), 0);
		sim_lsm303_truth(r.sim, &truth);
		/* X, Z, Y, high byte first. */
		got[0] = be16(b + 0) / xy[gn] * 100.0;
		got[2] = be16(b + 2) / z[gn] * 100.0;
		got[1] = be16(b + 4) / xy[gn] * 100.0;
		for (int i = 0; i < 3; i++)
			CHECK_NEAR(got[i], truth.mag_ut[i], 0.5 * 100.0 / (i == 2 ? z[gn] : xy[gn]) + 1e-9);
	}
	rig_close(&r);

	quiet_params(&p, SIM_PART_LSM303AGR);
	p.hard_iron_ut[1] = -7.0;
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	sim_lsm303_set_time(r.sim, 0.3);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	for (int i = 0; i < 3; i++)
		CHECK_NEAR(le16(b + 2 * i) * 0.15, truth.mag_ut[i], 0.5 * 0.15 + 1e-9);
	/* OFFSET_X_REG_M (1.5 mG/LSB) is subtracted from X: 100 LSB = 15 uT. */
	wr(&r, MAG, 0x45, 100);
	wr(&r, MAG, 0x46, 0);
	sim_lsm303_set_time(r.sim, 0.6);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	CHECK_NEAR(le16(b) * 0.15, truth.mag_ut[0] - 15.0, 0.5 * 0.15 + 1e-9);
	rig_close(&r);

	/* The disruptor and the truth latch: truth_of(MAG) is at a 100 Hz grid instant. */
	quiet_params(&p, SIM_PART_LSM303AGR);
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	sim_lsm303_set_time(r.sim, 0.2345);
	sim_lsm303_truth_of(r.sim, MAG, &truth);
	CHECK_NEAR(truth.t_s, 0.23, 1e-9);
	rig_close(&r);
}

static void test_agr_offset_cancellation_and_tempco(void)
{
	struct sim_params p;
	struct sim_world_state truth;
	struct rig r;
	uint8_t b[6];

	quiet_params(&p, SIM_PART_LSM303AGR);
	p.agr_zero_offset_ut[0] = 6.0;
	p.agr_uncomp_tempco_ut_per_c = 0.5;
	p.temperature_c = 35.0; /* 10 C above 25: +5 uT without compensation */
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x0C); /* no temperature compensation, 100 Hz */
	sim_lsm303_set_time(r.sim, 0.1);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	CHECK_NEAR(le16(b) * 0.15 - truth.mag_ut[0], 6.0 + 0.5 * (truth.temperature_c - 25.0), 0.1);
	wr(&r, MAG, 0x60, 0x8C);
	wr(&r, MAG, 0x61, 0x02); /* OFF_CANC */
	sim_lsm303_set_time(r.sim, 0.2);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	CHECK_NEAR(le16(b) * 0.15, truth.mag_ut[0], 0.08);
	rig_close(&r);
}

static void test_saturation(void)
{
	struct sim_params p;
	struct sim_world_state truth;
	struct rig r;
	uint8_t b[6];

	/* DLHC mag: X at 3 gauss on the +-1.3 gauss range reads -4096; Y/Z are fine. */
	quiet_params(&p, SIM_PART_LSM303DLHC);
	p.hard_iron_ut[0] = 300.0;
	rig_open(&r, &p);
	wr(&r, MAG, 0x02, 0x00);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 6), 0);
	CHECK_INT_EQ(be16(b), -4096);
	CHECK(b[0] == 0xF0 && b[1] == 0x00);
	CHECK(be16(b + 2) != -4096 && be16(b + 4) != -4096);
	/* On +-8.1 gauss (GN = 7) it fits. */
	wr(&r, MAG, 0x01, 0xE0);
	sim_lsm303_set_time(r.sim, 1.0);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 6), 0);
	sim_lsm303_truth(r.sim, &truth);
	CHECK_NEAR(be16(b) / 230.0 * 100.0, truth.mag_ut[0], 0.5 * 100.0 / 230.0);
	rig_close(&r);

	/* Accel: 25 m/s^2 forward at t = 0.5 s (2.5 g) clips at +2047 (0x7FF0) on +-2 g
	 * HR, and -25 at t = 1.5 s at -2048 (0x8000). */
	quiet_params(&p, SIM_PART_LSM303DLHC);
	p.pitch_deg = p.roll_deg = 0.0;
	p.linear_accel_mps2 = 25.0;
	rig_open(&r, &p);
	wr(&r, ACC, 0x20, 0x57);
	wr(&r, ACC, 0x23, 0x88);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	CHECK_INT_EQ(le16(b), 0x7FF0);
	sim_lsm303_set_time(r.sim, 1.5);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	CHECK_INT_EQ(le16(b), (int16_t)0x8000);
	CHECK_NEAR((le16(b + 4) >> 4) / 1000.0 * G0, G0, 0.01);
	rig_close(&r);

	/* AGR mag clips at +-32767 (6000 uT = 40000 LSB). */
	quiet_params(&p, SIM_PART_LSM303AGR);
	p.hard_iron_ut[2] = -6000.0;
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	CHECK_INT_EQ(le16(b + 4), -32767);
	rig_close(&r);
}

static void test_autoincrement(void)
{
	struct sim_params p;
	struct rig r;
	uint8_t b[10];

	sim_params_defaults(&p);
	p.pitch_deg = 20.0;
	p.roll_deg = 10.0;
	rig_open(&r, &p);
	wr(&r, ACC, 0x20, 0x57);
	wr(&r, ACC, 0x23, 0x08);
	wr(&r, MAG, 0x02, 0x00);
	wr(&r, MAG, 0x01, 0x40);
	sim_lsm303_set_time(r.sim, 0.5);
	/* Without bit 7 the accel repeats one register. */
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x28, b, 6), 0);
	for (int i = 0; i < 6; i++)
		CHECK_INT_EQ(b[i], sim_lsm303_peek(r.sim, ACC, 0x28));
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x28 | 0x80, b, 6), 0);
	for (int i = 0; i < 6; i++)
		CHECK_INT_EQ(b[i], sim_lsm303_peek(r.sim, ACC, (uint8_t)(0x28 + i)));
	CHECK(b[1] != b[3] || b[3] != b[5]);
	/* Across registers: CTRL_REG1_A.. with bit 7. */
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x20 | 0x80, b, 4), 0);
	CHECK(b[0] == 0x57 && b[1] == 0 && b[2] == 0 && b[3] == 0x08);

	/* DLHC mag: 08 wraps to 03 (8 bytes from 03: X Z Y X). */
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 8), 0);
	for (int i = 0; i < 6; i++)
		CHECK_INT_EQ(b[i], sim_lsm303_peek(r.sim, MAG, (uint8_t)(0x03 + i)));
	CHECK(b[6] == b[0] && b[7] == b[1]);
	/* From >= 0x0C to 0x00: IRB, IRC, CRA, CRB. */
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x0B, b, 4), 0);
	CHECK(b[0] == '4' && b[1] == '3' && b[2] == 0x10 && b[3] == 0x40);
	rig_close(&r);

	p.part = SIM_PART_LSM303AGR;
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	for (int i = 0; i < 6; i++)
		CHECK_INT_EQ(b[i], sim_lsm303_peek(r.sim, MAG, (uint8_t)(0x68 + i)));
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x60 | 0x80, b, 3), 0);
	CHECK(b[0] == 0x8C && b[1] == 0 && b[2] == 0);
	rig_close(&r);
}

static void test_status(void)
{
	struct sim_params p;
	struct sim_world_state t1, t2;
	struct rig r;
	uint8_t b[6];

	sim_params_defaults(&p);
	rig_open(&r, &p);
	wr(&r, ACC, 0x20, 0x57);
	wr(&r, ACC, 0x23, 0x88); /* BDU, HR */
	sim_lsm303_set_time(r.sim, 0.0105);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0x0F);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0x00);
	/* Three samples unread: overrun. */
	sim_lsm303_set_time(r.sim, 0.0405);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0xFF);
	/* Reading only X clears XDA/XOR, not the summary bits. */
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 2), 0);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0xEE);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xAA, b, 4), 0);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0x00);
	/* BDU: after only OUT_X_L, the outputs hold until OUT_X_H is read. */
	sim_lsm303_set_time(r.sim, 0.0505);
	rd(&r, ACC, 0x28);
	sim_lsm303_truth_of(r.sim, ACC, &t1);
	sim_lsm303_set_time(r.sim, 0.0805);
	sim_lsm303_truth_of(r.sim, ACC, &t2);
	CHECK_NEAR(t2.t_s, t1.t_s, 0.0);
	rd(&r, ACC, 0x29);
	sim_lsm303_set_time(r.sim, 0.0906);
	sim_lsm303_truth_of(r.sim, ACC, &t2);
	CHECK_NEAR(t2.t_s, 0.09, 1e-9);

	/* DLHC mag DRDY, LOCK while partly read. */
	wr(&r, MAG, 0x02, 0x00); /* 15 Hz */
	sim_lsm303_set_time(r.sim, 0.2);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x01);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 2), 0);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x03);
	sim_lsm303_truth_of(r.sim, MAG, &t1);
	sim_lsm303_set_time(r.sim, 0.5);
	sim_lsm303_truth_of(r.sim, MAG, &t2);
	CHECK_NEAR(t2.t_s, t1.t_s, 0.0);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x05, b, 4), 0);
	/* Unlocked: the sample due meanwhile latches at the next access (grid from the
	 * MR write at 0.0906 s: 0.0906 + 6/15). */
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x01);
	sim_lsm303_truth_of(r.sim, MAG, &t2);
	CHECK_NEAR(t2.t_s, 0.0906 + 6.0 / 15.0, 1e-9);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 6), 0);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x00);
	sim_lsm303_set_time(r.sim, 0.6);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x01);
	rig_close(&r);

	p.part = SIM_PART_LSM303AGR;
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	sim_lsm303_set_time(r.sim, 0.015);
	CHECK_INT_EQ(rd(&r, MAG, 0x67), 0x0F);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
	CHECK_INT_EQ(rd(&r, MAG, 0x67), 0x00);
	sim_lsm303_set_time(r.sim, 0.035);
	CHECK_INT_EQ(rd(&r, MAG, 0x67), 0xFF);
	rig_close(&r);
}

static void test_temperature(void)
{
	struct sim_params p;
	struct rig r;
	uint8_t h, l;

	sim_params_defaults(&p);
	p.temperature_c = 35.0;
	rig_open(&r, &p);
	wr(&r, MAG, 0x02, 0x00);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(rd(&r, MAG, 0x31), 0x00); /* TEMP_EN off */
	wr(&r, MAG, 0x00, 0x90);
	sim_lsm303_set_time(r.sim, 1.0);
	h = rd(&r, MAG, 0x31);
	l = rd(&r, MAG, 0x32);
	CHECK_NEAR((int16_t)(uint16_t)((h << 8) | l) / 16 / 8.0 + 25.0, 35.0, 0.3);
	CHECK_INT_EQ(l & 0x0F, 0);
	rig_close(&r);

	p.part = SIM_PART_LSM303AGR;
	p.temperature_c = 15.0;
	rig_open(&r, &p);
	wr(&r, ACC, 0x1F, 0xC0);
	wr(&r, ACC, 0x23, 0x80);
	wr(&r, ACC, 0x20, 0x57);
	sim_lsm303_set_time(r.sim, 0.5);
	CHECK_INT_EQ(rd(&r, ACC, 0x07) & 0x04, 0x04);
	l = rd(&r, ACC, 0x0C);
	h = rd(&r, ACC, 0x0D);
	CHECK_NEAR((int8_t)h + 25.0, 15.0, 1.0);
	CHECK_NEAR((int16_t)(uint16_t)((h << 8) | l) / 64 / 4.0 + 25.0, 15.0, 0.3);
	CHECK_INT_EQ(rd(&r, ACC, 0x07) & 0x04, 0);
	rig_close(&r);
}

static void run_sequence(const struct sim_params *p, uint8_t out[40][12])
{
	struct rig r;

	rig_open(&r, p);
	wr(&r, ACC, 0x20, 0x57);
	wr(&r, ACC, 0x23, 0x88);
	wr(&r, MAG, 0x00, 0x18);
	wr(&r, MAG, 0x02, 0x00);
	for (int i = 0; i < 40; i++) {
		sim_lsm303_set_time(r.sim, 0.1 + i * 0.0137);
		CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, out[i], 6), 0);
		CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, out[i] + 6, 6), 0);
	}
	rig_close(&r);
}

static void test_determinism(void)
{
	struct sim_params p;
	uint8_t a[40][12], b[40][12];

	sim_params_defaults(&p);
	p.motion = SIM_MOTION_TUMBLE;
	p.seed = 99;
	run_sequence(&p, a);
	run_sequence(&p, b);
	CHECK(memcmp(a, b, sizeof(a)) == 0);
	p.seed = 100;
	run_sequence(&p, b);
	CHECK(memcmp(a, b, sizeof(a)) != 0);
}

static void test_faults(void)
{
	struct sim_params p;
	struct sim_lsm303_counters c;
	struct rig r;
	uint8_t b[6], before[6];

	sim_params_defaults(&p);
	p.fault = SIM_FAULT_ABSENT;
	p.fault_start_s = 2.0;
	p.fault_duration_s = 1.0;
	rig_open(&r, &p);
	wr(&r, ACC, 0x20, 0x57);
	sim_lsm303_set_time(r.sim, 1.9);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	sim_lsm303_set_time(r.sim, 2.1);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), -ENXIO);
	CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x03, b, 6), -ENXIO);
	CHECK_INT_EQ(bus_write(&r.bus, ACC, 0x20, 0x57), -ENXIO);
	sim_lsm303_set_time(r.sim, 3.0);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	sim_lsm303_counters(r.sim, &c);
	CHECK_INT_EQ(c.faulted, 3);
	CHECK_INT_EQ(c.reads, 4);
	CHECK_INT_EQ(c.writes, 2);

	/* Injected NACK burst, then EIO. */
	sim_lsm303_inject_fault(r.sim, SIM_FAULT_NACK, 0.5);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x0F, b, 1), -EREMOTEIO);
	sim_lsm303_set_time(r.sim, 3.49);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x0F, b, 1), -EREMOTEIO);
	sim_lsm303_set_time(r.sim, 3.5);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0x0F, b, 1), 0);
	sim_lsm303_inject_fault(r.sim, SIM_FAULT_EIO, 0.1);
	CHECK_INT_EQ(bus_write(&r.bus, ACC, 0x20, 0x57), -EIO);

	/* Stuck: outputs freeze and data-ready stays set even when read. */
	sim_lsm303_set_time(r.sim, 4.0);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, before, 6), 0);
	sim_lsm303_set_time(r.sim, 4.1);
	sim_lsm303_inject_fault(r.sim, SIM_FAULT_STUCK, 1.0);
	for (int i = 0; i < 5; i++) {
		sim_lsm303_set_time(r.sim, 4.2 + 0.1 * i);
		CHECK_INT_EQ(rd(&r, ACC, 0x27) & 0x08, 0x08);
		CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	}
	sim_lsm303_set_time(r.sim, 5.2);
	CHECK_INT_EQ(bus_read(&r.bus, ACC, 0xA8, b, 6), 0);
	CHECK(memcmp(b, before, 6) != 0); /* moving again (noise) */

	/* Injected reset: registers back to defaults, no new data until re-init. */
	sim_lsm303_inject_fault(r.sim, SIM_FAULT_RESET, 0.0);
	CHECK_INT_EQ(rd(&r, ACC, 0x20), 0x07);
	sim_lsm303_set_time(r.sim, 6.0);
	CHECK_INT_EQ(rd(&r, ACC, 0x27), 0x00);
	wr(&r, ACC, 0x20, 0x57);
	sim_lsm303_set_time(r.sim, 6.1);
	CHECK_INT_EQ(rd(&r, ACC, 0x27) & 0x08, 0x08);
	rig_close(&r);

	/* Scheduled reset (brown-out at 1 s) even with no transfer inside the window. */
	sim_params_defaults(&p);
	p.fault = SIM_FAULT_RESET;
	p.fault_start_s = 1.0;
	p.fault_duration_s = 0.01;
	rig_open(&r, &p);
	wr(&r, MAG, 0x02, 0x00);
	wr(&r, MAG, 0x01, 0x60);
	sim_lsm303_set_time(r.sim, 0.9);
	CHECK_INT_EQ(rd(&r, MAG, 0x01), 0x60);
	sim_lsm303_set_time(r.sim, 2.0);
	CHECK_INT_EQ(rd(&r, MAG, 0x01), 0x20);
	CHECK_INT_EQ(rd(&r, MAG, 0x02), 0x03);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x00);
	wr(&r, MAG, 0x02, 0x00);
	sim_lsm303_set_time(r.sim, 3.0);
	CHECK_INT_EQ(rd(&r, MAG, 0x09), 0x01);
	CHECK_INT_EQ(rd(&r, MAG, 0x02), 0x00); /* only one reset per schedule */
	rig_close(&r);
}

static void test_noise_through_registers(void)
{
	struct sim_params p;
	struct rig r;
	uint8_t b[6];
	double sum = 0.0, sum2 = 0.0;
	const int n = 2000;

	/* AGR mag at 1.5 mG/LSB resolves the 3 mG (0.3 uT) noise: RMS within 20%. */
	sim_params_defaults(&p);
	p.part = SIM_PART_LSM303AGR;
	rig_open(&r, &p);
	wr(&r, MAG, 0x60, 0x8C);
	for (int i = 1; i <= n; i++) {
		double x;

		sim_lsm303_set_time(r.sim, i * 0.01 + 0.001);
		CHECK_INT_EQ(bus_read(&r.bus, MAG, 0x68, b, 6), 0);
		x = le16(b) * 0.15;
		sum += x;
		sum2 += x * x;
	}
	CHECK_NEAR(sum / n, 20.0, 0.05);
	CHECK_NEAR(sqrt(sum2 / n - (sum / n) * (sum / n)), 0.3, 0.06);
	rig_close(&r);
}

static void test_monotonic_clock(void)
{
	struct sim_params p;
	struct sim_lsm303 *sim;
	struct bus bus;
	struct timespec ts = { 0, 60 * 1000 * 1000 };
	uint8_t s = 0;

	sim_params_defaults(&p);
	sim = sim_lsm303_create(&p, SIM_CLOCK_MONOTONIC);
	sim_lsm303_bus(sim, &bus);
	CHECK(strcmp(bus.name, "sim") == 0);
	CHECK_INT_EQ(bus_write(&bus, ACC, 0x20, 0x57), 0);
	nanosleep(&ts, NULL);
	CHECK_INT_EQ(bus_read(&bus, ACC, 0x27, &s, 1), 0);
	CHECK_INT_EQ(s & 0x08, 0x08);
	CHECK(sim_lsm303_time(sim) >= 0.06);
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

int main(void)
{
	test_defaults();
	test_rates();
	test_accel_scaling();
	test_mag_scaling();
	test_agr_offset_cancellation_and_tempco();
	test_saturation();
	test_autoincrement();
	test_status();
	test_temperature();
	test_determinism();
	test_faults();
	test_noise_through_registers();
	test_monotonic_clock();
	return check_exit();
}
