/* sim_lsm303: register-level simulation of an LSM303DLHC / LSM303AGR behind the bus
 * interface (see sim_lsm303.h; register maps in sim_lsm303_regs.c). */
#include "headingd/sim/sim_lsm303.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/sim/sim_fault_schedule.h"
#include "headingd/sim/sim_lsm303_regs.h"

#define ADDR_ACCEL 0x19
#define ADDR_MAG 0x1E

/* One sampled device (accelerometer or magnetometer) with its register file. New
 * samples appear on a grid t0 + k / odr, restarted whenever the rate or mode changes. */
struct sim_dev {
	bool present;
	bool is_mag;
	struct sim_reg_map map;
	uint8_t regs[SIM_REG_COUNT];

	double odr_hz;       /* 0: not sampling */
	double t0_s;         /* grid origin */
	int64_t last_k;      /* grid index of the latched sample */
	bool single_pending; /* magnetometer single-conversion mode */
	double single_at_s;

	bool have_sample;
	struct sim_world_state truth; /* world at the latched sample */
	unsigned truth_parts;         /* what of it the latch worked out (sim_world_part bits) */
	/* The truth of the outputs last read over the bus: a later access may latch a newer
	 * sample before the caller asks, and the caller wants the truth of what it read. */
	bool have_read;
	struct sim_world_state truth_read;
	unsigned truth_read_parts;
	unsigned read_mask;           /* output bytes read since the latch (bit per byte) */
};

struct sim_lsm303 {
	struct sim_params p;
	struct sim_world_model world; /* of p */
	enum sim_clock clock;
	struct timespec start;
	double t_virtual_s;

	struct sim_dev accel, mag;

	struct sim_fault_schedule faults;
	struct sim_lsm303_counters counters;
};

/* ---- time ---- */

static double now_s(const struct sim_lsm303 *sim)
{
	struct timespec ts;

	if (sim->clock == SIM_CLOCK_VIRTUAL)
		return sim->t_virtual_s;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)(ts.tv_sec - sim->start.tv_sec) + (double)(ts.tv_nsec - sim->start.tv_nsec) * 1e-9;
}

static void dev_reset(struct sim_dev *d)
{
	memcpy(d->regs, d->map.reset, sizeof(d->regs));
	d->odr_hz = 0.0;
	d->t0_s = 0.0;
	d->last_k = 0;
	d->single_pending = false;
	d->read_mask = 0;
	/* The latched truth stays: the output registers are zero now, have_sample marks that. */
	d->have_sample = false;
}

/* ---- sampling configuration from the control registers ---- */

static enum sim_part part_of(const struct sim_lsm303 *sim)
{
	return sim->p.part;
}

/* Rate at which the device produces samples in continuous operation (0: off), and
 * whether a single conversion was requested. */
static double dev_rate_hz(const struct sim_lsm303 *sim, const struct sim_dev *d, bool *single)
{
	enum sim_part part = part_of(sim);
	unsigned md;

	*single = false;
	if (part == SIM_PART_FOREIGN)
		return 0.0;
	if (!d->is_mag)
		return sim_lsm303_regs_accel_odr_hz(d->regs[SIM_REG_CTRL_REG1_A]);
	if (part == SIM_PART_LSM303DLHC) {
		md = d->regs[SIM_REG_MR_REG_M] & 3;      /* DLHC Table 80 */
		*single = md == 1;
		return md == 0 ? sim_lsm303_regs_mag_odr_hz(part, d->regs[SIM_REG_CRA_REG_M]) : 0.0;
	}
	md = d->regs[SIM_REG_CFG_REG_A_M] & 3;           /* AGR Table 94 */
	*single = md == 1;
	return md == 0 ? sim_lsm303_regs_mag_odr_hz(part, d->regs[SIM_REG_CFG_REG_A_M]) : 0.0;
}

/* After a control write: restart the sample grid if the rate changed, arm a single
 * conversion (it completes one sample period later). */
static void dev_reconfigure(struct sim_lsm303 *sim, struct sim_dev *d, double t_s)
{
	bool single;
	double rate = dev_rate_hz(sim, d, &single);

	if (rate != d->odr_hz) {
		d->odr_hz = rate;
		d->t0_s = t_s;
		d->last_k = 0;
	}
	if (single && !d->single_pending) {
		double odr = d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC
				     ? sim_lsm303_regs_mag_odr_hz(part_of(sim), d->regs[SIM_REG_CRA_REG_M])
				     : sim_lsm303_regs_mag_odr_hz(part_of(sim), d->regs[SIM_REG_CFG_REG_A_M]);
		d->single_pending = true;
		d->single_at_s = t_s + 1.0 / odr;
	}
}

/* ---- sample latching ---- */

/* Output byte index 0..5 of a register, or -1 when it is not an output. */
static int output_index(const struct sim_lsm303 *sim, const struct sim_dev *d, uint8_t reg)
{
	uint8_t first = !d->is_mag ? SIM_REG_OUT_X_L_A
			: part_of(sim) == SIM_PART_LSM303DLHC ? SIM_REG_OUT_X_H_M : SIM_REG_OUTX_L_REG_M;

	if (part_of(sim) == SIM_PART_FOREIGN || reg < first || reg > first + 5)
		return -1;
	return reg - first;
}

/* Output registers held (not updated) because a read is half done: BDU (accel
 * CTRL_REG4_A bit 7, AGR CFG_REG_C_M bit 4) holds while only one byte of an axis was
 * read; the DLHC magnetometer always locks while some but not all six were read. */
static bool dev_output_held(const struct sim_lsm303 *sim, const struct sim_dev *d)
{
	bool bdu;

	if (d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC)
		return d->read_mask != 0 && d->read_mask != 0x3F;
	bdu = d->is_mag ? (d->regs[SIM_REG_CFG_REG_C_M] & 0x10) != 0 : (d->regs[SIM_REG_CTRL_REG4_A] & 0x80) != 0;
	if (!bdu)
		return false;
	for (int i = 0; i < 3; i++) {
		unsigned pair = (d->read_mask >> (2 * i)) & 3;

		if (pair == 1 || pair == 2)
			return true;
	}
	return false;
}

static bool dev_data_ready(const struct sim_lsm303 *sim, const struct sim_dev *d)
{
	if (!d->is_mag)
		return (d->regs[SIM_REG_STATUS_REG_A] & 0x07) != 0;
	if (part_of(sim) == SIM_PART_LSM303DLHC)
		return (d->regs[SIM_REG_SR_REG_M] & 0x01) != 0;
	return (d->regs[SIM_REG_STATUS_REG_M] & 0x07) != 0;
}

/* Whether the chip's output registers encode the temperature (sim_lsm303_regs' encoders): the
 * DLHC magnetometer with TEMP_EN (CRA_REG_M bit 7), the AGR accelerometer with TEMP_EN = 11
 * (TEMP_CFG_REG_A), the AGR magnetometer's drift without COMP_TEMP_EN (CFG_REG_A_M bit 7). */
static bool dev_encodes_temperature(const struct sim_lsm303 *sim, const struct sim_dev *d)
{
	if (!d->is_mag)
		return part_of(sim) == SIM_PART_LSM303AGR && (d->regs[SIM_REG_TEMP_CFG_REG_A] & 0xC0) == 0xC0;
	if (part_of(sim) == SIM_PART_LSM303DLHC)
		return (d->regs[SIM_REG_CRA_REG_M] & 0x80) != 0;
	return !(d->regs[SIM_REG_CFG_REG_A_M] & 0x80);
}

static void dev_latch(struct sim_lsm303 *sim, struct sim_dev *d, double t_sample_s, bool overrun)
{
	/* Only this chip's quantities: the other chip samples at its own instants. The truth
	 * angles (an asin and two atan2 more, and for the accelerometer the heading's
	 * trigonometry) and a temperature the registers do not show are worked out when the truth
	 * is asked for (truth_complete): the daemon asks only for a raw watcher. */
	d->truth_parts = d->is_mag ? SIM_WORLD_MAG : SIM_WORLD_ACCEL;
	if (dev_encodes_temperature(sim, d))
		d->truth_parts |= SIM_WORLD_TEMPERATURE;
	sim_world_model_parts_at(&sim->world, t_sample_s, d->truth_parts, &d->truth);
	d->have_sample = true;
	d->read_mask = 0;
	if (!d->is_mag)
		sim_lsm303_regs_encode_accel(part_of(sim), d->regs, &d->truth, overrun);
	else if (part_of(sim) == SIM_PART_LSM303DLHC)
		sim_lsm303_regs_encode_dlhc_mag(d->regs, &d->truth);
	else
		sim_lsm303_regs_encode_agr_mag(&sim->p, d->regs, &d->truth, overrun);
}

static void dev_advance(struct sim_lsm303 *sim, struct sim_dev *d, double t_s)
{
	int64_t k;

	if (!d->present)
		return;
	if (d->single_pending && t_s >= d->single_at_s && !dev_output_held(sim, d)) {
		d->single_pending = false;
		dev_latch(sim, d, d->single_at_s, dev_data_ready(sim, d));
		/* After the conversion the part returns to idle (MD = 11), as the AGR
		 * datasheet states for single mode (Table 94); the DLHC is taken to do the same. */
		if (part_of(sim) == SIM_PART_LSM303DLHC)
			d->regs[SIM_REG_MR_REG_M] |= 0x03;
		else
			d->regs[SIM_REG_CFG_REG_A_M] |= 0x03;
		return;
	}
	if (d->odr_hz <= 0.0)
		return;
	/* The small epsilon makes a read exactly on a grid instant see that sample despite
	 * rounding in (t - t0) * odr. */
	k = (int64_t)floor((t_s - d->t0_s) * d->odr_hz + 1e-9);
	if (k <= d->last_k || dev_output_held(sim, d))
		return;
	dev_latch(sim, d, d->t0_s + (double)k / d->odr_hz, dev_data_ready(sim, d) || k > d->last_k + 1);
	d->last_k = k;
}

/* Bring the simulation to t: a scheduled brown-out resets the registers once per window,
 * on the first tick at or after the window opened (even if no transfer fell inside it);
 * stuck outputs do not advance. */
static void sim_tick(struct sim_lsm303 *sim, double t_s, enum sim_fault fault)
{
	if (sim_fault_schedule_reset_due(&sim->faults, &sim->p, t_s)) {
		dev_reset(&sim->accel);
		dev_reset(&sim->mag);
	}
	if (fault == SIM_FAULT_STUCK)
		return;
	dev_advance(sim, &sim->accel, t_s);
	dev_advance(sim, &sim->mag, t_s);
}

/* ---- bus transfers ---- */

static struct sim_dev *dev_at(struct sim_lsm303 *sim, uint8_t addr)
{
	struct sim_dev *d = addr == ADDR_ACCEL ? &sim->accel : addr == ADDR_MAG ? &sim->mag : NULL;

	return d && d->present ? d : NULL;
}

static int fault_errno(enum sim_fault fault)
{
	switch (fault) {
	case SIM_FAULT_NACK:
		return -EREMOTEIO;
	case SIM_FAULT_ABSENT:
		return -ENXIO;
	case SIM_FAULT_EIO:
		return -EIO;
	default:
		return 0;
	}
}

/* Reading outputs clears their status: accel STATUS_REG_A and AGR STATUS_REG_M per
 * axis once both bytes of the axis were read (the summary bits when no axis is left);
 * DLHC SR_REG_M DRDY once all six were read, LOCK while only some were. */
static void dev_note_output_read(struct sim_lsm303 *sim, struct sim_dev *d, int idx)
{
	uint8_t status_reg;

	/* The truth changes only at a latch, which clears read_mask: the first output read
	 * since then takes it, the others would copy the same bytes again. */
	if (d->have_sample && d->read_mask == 0) {
		d->truth_read = d->truth;
		d->truth_read_parts = d->truth_parts;
		d->have_read = true;
	}
	d->read_mask |= 1u << idx;
	if (d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC) {
		if (d->read_mask == 0x3F)
			d->regs[SIM_REG_SR_REG_M] = 0x00;
		else
			d->regs[SIM_REG_SR_REG_M] |= 0x02;
		return;
	}
	status_reg = d->is_mag ? SIM_REG_STATUS_REG_M : SIM_REG_STATUS_REG_A;
	if (((d->read_mask >> (idx & ~1)) & 3) == 3) {
		uint8_t s = d->regs[status_reg] & (uint8_t)~((1u << (idx / 2)) | (0x10u << (idx / 2)));

		if (!(s & 0x07))
			s &= (uint8_t)~0x08;
		if (!(s & 0x70))
			s &= (uint8_t)~0x80;
		d->regs[status_reg] = s;
	}
}

static uint8_t dev_read_byte(struct sim_lsm303 *sim, struct sim_dev *d, unsigned reg, bool stuck)
{
	int idx;
	uint8_t v;

	if (reg >= SIM_REG_COUNT || d->map.kind[reg] == SIM_REG_ABSENT)
		return 0; /* DLHC 5.1.3: "any attempt to read an invalid address returns 0" */
	v = d->regs[reg];
	if (stuck) {
		/* A stuck part: its status says new data every time, its outputs never change
		 * (the failure a driver cannot see in the status bits; only the values tell). */
		if (d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC && reg == SIM_REG_SR_REG_M)
			return (uint8_t)((v & ~0x02u) | 0x01u);
		if (reg == (d->is_mag ? SIM_REG_STATUS_REG_M : SIM_REG_STATUS_REG_A))
			return (uint8_t)(v | 0x0Fu);
		return v;
	}
	idx = output_index(sim, d, (uint8_t)reg);
	if (idx >= 0)
		dev_note_output_read(sim, d, idx);
	else if (!d->is_mag && reg == SIM_REG_OUT_TEMP_H_A && part_of(sim) == SIM_PART_LSM303AGR)
		d->regs[SIM_REG_STATUS_REG_AUX_A] = 0;
	return v;
}

/* The next register of a multi-byte read. Accel: only with SUB bit 7 set (DLHC 5.1.1,
 * AGR 6.1.1), else the same register repeats. DLHC mag (5.1.3): 08 -> 03, >= 12 -> 00,
 * else +1. AGR mag: always increments (the kernel's st_magn reads it without bit 7;
 * with bit 7 set it increments too, so a driver may set it either way). */
static unsigned next_reg(const struct sim_lsm303 *sim, const struct sim_dev *d, unsigned reg, bool autoinc)
{
	if (!d->is_mag)
		return autoinc ? (reg + 1) & 0x7F : reg;
	if (part_of(sim) == SIM_PART_LSM303DLHC)
		return reg == 0x08 ? 0x03 : reg >= 0x0C ? 0x00 : reg + 1;
	return (reg + 1) & 0x7F;
}

static int sim_bus_read(void *ctx, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len)
{
	struct sim_lsm303 *sim = ctx;
	double t = now_s(sim);
	enum sim_fault fault;
	struct sim_dev *d;
	unsigned r;
	bool dlhc_mag;

	sim_fault_schedule_note_transfer(&sim->faults, &sim->p, t);
	fault = sim_fault_schedule_fault_at(&sim->faults, &sim->p, t);
	sim->counters.reads++;
	if (fault_errno(fault)) {
		sim->counters.faulted++;
		return fault_errno(fault);
	}
	d = dev_at(sim, addr);
	if (!d)
		return -ENXIO;
	sim_tick(sim, t, fault);
	dlhc_mag = d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC;
	r = dlhc_mag ? reg : reg & 0x7Fu;
	for (size_t i = 0; i < len; i++) {
		buf[i] = dev_read_byte(sim, d, r, fault == SIM_FAULT_STUCK);
		r = next_reg(sim, d, r, (reg & 0x80) != 0);
	}
	return 0;
}

static int sim_bus_write(void *ctx, uint8_t addr, uint8_t reg, uint8_t value)
{
	struct sim_lsm303 *sim = ctx;
	double t = now_s(sim);
	enum sim_fault fault;
	struct sim_dev *d;
	bool single;
	unsigned r;
	uint8_t v;

	sim_fault_schedule_note_transfer(&sim->faults, &sim->p, t);
	fault = sim_fault_schedule_fault_at(&sim->faults, &sim->p, t);
	sim->counters.writes++;
	if (fault_errno(fault)) {
		sim->counters.faulted++;
		return fault_errno(fault);
	}
	d = dev_at(sim, addr);
	if (!d)
		return -ENXIO;
	sim_tick(sim, t, fault);
	r = d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC ? reg : reg & 0x7Fu;
	/* Writes to read-only or reserved registers are ignored (DLHC 5.1.3). */
	if (r >= SIM_REG_COUNT || d->map.kind[r] != SIM_REG_RW)
		return 0;
	v = value & d->map.write_mask[r];
	if (!d->is_mag && r == SIM_REG_CTRL_REG5_A)
		v &= (uint8_t)~0x80; /* BOOT reloads trimming and clears itself; user registers stay */
	if (d->is_mag && part_of(sim) == SIM_PART_LSM303AGR && r == SIM_REG_CFG_REG_A_M) {
		if (v & 0x20) { /* SOFT_RST: configuration and user registers to defaults */
			dev_reset(d);
			return 0;
		}
		v &= (uint8_t)~0x40; /* REBOOT clears itself */
	}
	d->regs[r] = v;
	if (d->is_mag && part_of(sim) == SIM_PART_LSM303DLHC && r <= SIM_REG_MR_REG_M) {
		/* A configuration change releases the output lock (as on the HMC5883-style
		 * interface the DLHC magnetometer shares). */
		d->read_mask = 0;
		d->regs[SIM_REG_SR_REG_M] &= (uint8_t)~0x02;
	}
	dev_rate_hz(sim, d, &single);
	if (!single)
		d->single_pending = false;
	dev_reconfigure(sim, d, t);
	return 0;
}

static const struct bus_ops sim_bus_ops = {
	.read = sim_bus_read,
	.write = sim_bus_write,
	.close = NULL,
};

/* ---- public API ---- */

struct sim_lsm303 *sim_lsm303_create(const struct sim_params *params, enum sim_clock clock)
{
	struct sim_lsm303 *sim = calloc(1, sizeof(*sim));

	if (!sim)
		return NULL;
	sim->p = *params;
	sim_world_model_init(&sim->world, &sim->p);
	sim->clock = clock;
	sim_fault_schedule_init(&sim->faults, params);
	clock_gettime(CLOCK_MONOTONIC, &sim->start);
	sim->accel.present = sim_lsm303_regs_map(params->part, false, &sim->accel.map);
	sim->mag.is_mag = true;
	sim->mag.present = sim_lsm303_regs_map(params->part, true, &sim->mag.map);
	dev_reset(&sim->accel);
	dev_reset(&sim->mag);
	return sim;
}

void sim_lsm303_destroy(struct sim_lsm303 *sim)
{
	free(sim);
}

void sim_lsm303_bus(struct sim_lsm303 *sim, struct bus *bus)
{
	memset(bus, 0, sizeof(*bus));
	bus->ops = &sim_bus_ops;
	bus->ctx = sim;
	strcpy(bus->name, "sim");
}

void sim_lsm303_set_time(struct sim_lsm303 *sim, double t_s)
{
	if (sim->clock != SIM_CLOCK_VIRTUAL || t_s < sim->t_virtual_s)
		return;
	sim->t_virtual_s = t_s;
	sim_tick(sim, t_s, sim_fault_schedule_fault_at(&sim->faults, &sim->p, t_s));
}

double sim_lsm303_time(const struct sim_lsm303 *sim)
{
	return now_s(sim);
}

/* A latched truth with what its latch left out (dev_latch) filled in */
static void truth_complete(const struct sim_lsm303 *sim, const struct sim_world_state *truth, unsigned parts,
			   struct sim_world_state *out)
{
	*out = *truth;
	sim_world_model_complete(&sim->world, parts, out);
}

void sim_lsm303_truth_of(const struct sim_lsm303 *sim, uint8_t addr, struct sim_world_state *out)
{
	const struct sim_dev *d = addr == ADDR_ACCEL ? &sim->accel : addr == ADDR_MAG ? &sim->mag : NULL;

	if (d && d->have_sample)
		truth_complete(sim, &d->truth, d->truth_parts, out);
	else
		sim_world_model_parts_at(&sim->world, now_s(sim), SIM_WORLD_ALL, out);
}

void sim_lsm303_truth_read(const struct sim_lsm303 *sim, uint8_t addr, struct sim_world_state *out)
{
	const struct sim_dev *d = addr == ADDR_ACCEL ? &sim->accel : addr == ADDR_MAG ? &sim->mag : NULL;

	if (d && d->have_read)
		truth_complete(sim, &d->truth_read, d->truth_read_parts, out);
	else
		sim_lsm303_truth_of(sim, addr, out);
}

void sim_lsm303_truth(const struct sim_lsm303 *sim, struct sim_world_state *out)
{
	struct sim_world_state a;

	sim_lsm303_truth_of(sim, ADDR_MAG, out);
	sim_lsm303_truth_of(sim, ADDR_ACCEL, &a);
	memcpy(out->accel_mps2, a.accel_mps2, sizeof(a.accel_mps2));
	memcpy(out->accel_clean_mps2, a.accel_clean_mps2, sizeof(a.accel_clean_mps2));
	if (a.t_s > out->t_s) {
		out->t_s = a.t_s;
		out->heading_deg = a.heading_deg;
		out->geo_heading_deg = a.geo_heading_deg;
		out->pitch_deg = a.pitch_deg;
		out->roll_deg = a.roll_deg;
	}
}

uint8_t sim_lsm303_peek(const struct sim_lsm303 *sim, uint8_t addr, uint8_t reg)
{
	const struct sim_dev *d = addr == ADDR_ACCEL ? &sim->accel : addr == ADDR_MAG ? &sim->mag : NULL;

	if (!d || !d->present || reg >= SIM_REG_COUNT)
		return 0;
	return d->regs[reg];
}

void sim_lsm303_inject_fault(struct sim_lsm303 *sim, enum sim_fault fault, double duration_s)
{
	double t = now_s(sim);

	if (fault == SIM_FAULT_RESET) {
		dev_reset(&sim->accel);
		dev_reset(&sim->mag);
	}
	sim_fault_schedule_inject(&sim->faults, fault, t, duration_s);
}

void sim_lsm303_set_params(struct sim_lsm303 *sim, const struct sim_params *params)
{
	double t = now_s(sim);
	enum sim_part part = sim->p.part;

	/* the truths latched so far are of the old world: what they left out, from it too */
	for (int i = 0; i < 2; i++) {
		struct sim_dev *d = i ? &sim->mag : &sim->accel;

		if (d->have_sample)
			sim_world_model_complete(&sim->world, d->truth_parts, &d->truth);
		if (d->have_read)
			sim_world_model_complete(&sim->world, d->truth_read_parts, &d->truth_read);
		d->truth_parts |= SIM_WORLD_POSE | SIM_WORLD_TEMPERATURE;
		d->truth_read_parts |= SIM_WORLD_POSE | SIM_WORLD_TEMPERATURE;
	}
	sim->p = *params;
	/* The register maps belong to the part that was created. */
	sim->p.part = part;
	sim_world_model_init(&sim->world, &sim->p);
	/* A brown-out scheduled in the past is not replayed (the transfer count and the
	 * schedule's origin carry over). */
	sim_fault_schedule_set_params(&sim->faults, &sim->p, t);
}

void sim_lsm303_counters(const struct sim_lsm303 *sim, struct sim_lsm303_counters *out)
{
	*out = sim->counters;
}
