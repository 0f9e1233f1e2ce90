/* sim_world / sim_motion / sim_noise: the physics against hand-computed truth, the
 * frames.h heading formula, noise statistics and determinism, trajectory coverage. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "check.h"

#include "headingd/sim/sim_motion.h"
#include "headingd/sim/sim_noise.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"

/* frames.h: East = m x a, North = a x East, heading = atan2(East.x, North.x), with
 * East and North normalised (|North| = |a| |East|, so without it only the quadrant
 * headings come out right). */
static double frames_heading_deg(const double m[3], const double a[3])
{
	double east[3], north[3];

	vec3_cross(m, a, east);
	vec3_cross(a, east, north);
	vec3_normalize(east, east);
	vec3_normalize(north, north);
	return angle_wrap_360_deg(atan2(east[0], north[0]) * DEG_PER_RAD);
}

static void quiet(struct sim_params *p)
{
	sim_params_defaults(p);
	p->mag_noise_ut = 0.0;
	p->accel_noise_mps2 = 0.0;
}

static void test_defaults_and_names(void)
{
	struct sim_params p;
	enum sim_motion m;
	enum sim_part part;
	enum sim_fault f;

	sim_params_defaults(&p);
	CHECK_INT_EQ(p.part, SIM_PART_LSM303DLHC);
	CHECK_INT_EQ(p.motion, SIM_MOTION_STATIC);
	CHECK_INT_EQ(p.seed, 1);
	CHECK_NEAR(p.earth_field_ned_ut[0], 20.0, 0.0);
	CHECK_NEAR(p.earth_field_ned_ut[1], 0.0, 0.0);
	CHECK_NEAR(p.earth_field_ned_ut[2], 45.0, 0.0);
	CHECK_NEAR(p.soft_iron[1][1], 1.0, 0.0);
	CHECK_NEAR(p.soft_iron[0][1], 0.0, 0.0);
	CHECK_NEAR(p.mag_noise_ut, 0.3, 0.0);

	for (int i = SIM_MOTION_STATIC; i <= SIM_MOTION_DRIVE; i++) {
		CHECK_INT_EQ(sim_motion_parse(sim_motion_name((enum sim_motion)i), &m), 0);
		CHECK_INT_EQ(m, i);
	}
	for (int i = SIM_PART_LSM303DLHC; i <= SIM_PART_FOREIGN; i++) {
		CHECK_INT_EQ(sim_part_parse(sim_part_name((enum sim_part)i), &part), 0);
		CHECK_INT_EQ(part, i);
	}
	for (int i = SIM_FAULT_NONE; i <= SIM_FAULT_RESET; i++) {
		CHECK_INT_EQ(sim_fault_parse(sim_fault_name((enum sim_fault)i), &f), 0);
		CHECK_INT_EQ(f, i);
	}
	CHECK(strcmp(sim_part_name(SIM_PART_LSM303AGR), "lsm303agr") == 0);
	CHECK_INT_EQ(sim_part_parse("AGR", &part), 0);
	CHECK_INT_EQ(part, SIM_PART_LSM303AGR);
	CHECK_INT_EQ(sim_motion_parse("wobble", &m), -EINVAL);
	CHECK_INT_EQ(sim_fault_parse(NULL, &f), -EINVAL);
}

static void test_level_north(void)
{
	struct sim_params p;
	struct sim_world_state w;

	quiet(&p);
	sim_world_at(&p, 3.0, &w);
	/* FLU at rest, level: +g up; field (N, E, D) = (20, 0, 45) -> (20, 0, -45). */
	CHECK_NEAR(w.accel_mps2[0], 0.0, 1e-12);
	CHECK_NEAR(w.accel_mps2[1], 0.0, 1e-12);
	CHECK_NEAR(w.accel_mps2[2], STANDARD_GRAVITY_MPS2, 1e-12);
	CHECK_NEAR(w.mag_clean_ut[0], 20.0, 1e-12);
	CHECK_NEAR(w.mag_clean_ut[1], 0.0, 1e-12);
	CHECK_NEAR(w.mag_clean_ut[2], -45.0, 1e-12);
	CHECK_NEAR(w.heading_deg, 0.0, 1e-12);
	CHECK_NEAR(w.temperature_c, 25.0, 0.3);

	/* Heading 90 (facing east), level: north is to the left (+y). */
	p.heading_deg = 90.0;
	sim_world_at(&p, 0.0, &w);
	CHECK_NEAR(w.mag_clean_ut[0], 0.0, 1e-12);
	CHECK_NEAR(w.mag_clean_ut[1], 20.0, 1e-12);
	CHECK_NEAR(w.mag_clean_ut[2], -45.0, 1e-12);

	/* Pitch 30 nose up: a_x = g sin 30; roll 30 right side down: a_y = g sin 30. */
	p.heading_deg = 0.0;
	p.pitch_deg = 30.0;
	sim_world_at(&p, 0.0, &w);
	CHECK_NEAR(w.accel_mps2[0], STANDARD_GRAVITY_MPS2 * 0.5, 1e-12);
	p.pitch_deg = 0.0;
	p.roll_deg = 30.0;
	sim_world_at(&p, 0.0, &w);
	CHECK_NEAR(w.accel_mps2[1], STANDARD_GRAVITY_MPS2 * 0.5, 1e-12);
}

/* The truth must agree with the frames.h formulas at every quadrant and under tilt. */
static void test_frames_formula(void)
{
	static const double tilts[][2] = { { 0, 0 }, { 20, -15 }, { -30, 40 }, { 60, 10 }, { -10, -150 } };
	struct sim_params p;
	struct sim_world_state w;

	quiet(&p);
	for (size_t k = 0; k < sizeof(tilts) / sizeof(tilts[0]); k++) {
		for (double h = 0.0; h < 360.0; h += 45.0) {
			double pitch, roll;

			p.heading_deg = h;
			p.pitch_deg = tilts[k][0];
			p.roll_deg = tilts[k][1];
			sim_world_at(&p, 0.0, &w);
			CHECK_NEAR(angle_diff_deg(frames_heading_deg(w.mag_clean_ut, w.accel_mps2), h), 0.0, 1e-9);
			CHECK_NEAR(angle_diff_deg(w.heading_deg, h), 0.0, 1e-9);
			pitch = asin(w.accel_mps2[0] / vec3_norm(w.accel_mps2)) * DEG_PER_RAD;
			roll = atan2(w.accel_mps2[1], w.accel_mps2[2]) * DEG_PER_RAD;
			CHECK_NEAR(pitch, tilts[k][0], 1e-9);
			CHECK_NEAR(angle_diff_deg(roll, tilts[k][1]), 0.0, 1e-9);
			CHECK_NEAR(w.pitch_deg, tilts[k][0], 1e-9);
			CHECK_NEAR(angle_diff_deg(w.roll_deg, tilts[k][1]), 0.0, 1e-9);
		}
	}

	/* Declination: an east component turns magnetic north; truth is magnetic. */
	p.earth_field_ned_ut[1] = 5.0;
	p.heading_deg = 100.0;
	p.pitch_deg = 10.0;
	p.roll_deg = 5.0;
	sim_world_at(&p, 0.0, &w);
	CHECK_NEAR(w.declination_deg, atan2(5.0, 20.0) * DEG_PER_RAD, 1e-12);
	CHECK_NEAR(w.geo_heading_deg, 100.0, 1e-9);
	CHECK_NEAR(w.heading_deg, 100.0 - atan2(5.0, 20.0) * DEG_PER_RAD, 1e-9);
	CHECK_NEAR(angle_diff_deg(frames_heading_deg(w.mag_clean_ut, w.accel_mps2), w.heading_deg), 0.0, 1e-9);
}

static void test_iron_misalignment_disruptor(void)
{
	struct sim_params p;
	struct sim_world_state w;

	quiet(&p);
	/* m_clean = (20, 0, -45); yaw 90 misalignment maps x -> y: (0, 20, -45);
	 * S = diag(1.1, 0.9, 1) -> (0, 18, -45); + h (5, -3, 2) -> (5, 15, -43). */
	p.misalignment_deg[2] = 90.0;
	p.soft_iron[0][0] = 1.1;
	p.soft_iron[1][1] = 0.9;
	p.hard_iron_ut[0] = 5.0;
	p.hard_iron_ut[1] = -3.0;
	p.hard_iron_ut[2] = 2.0;
	sim_world_at(&p, 0.0, &w);
	CHECK_NEAR(w.mag_ut[0], 5.0, 1e-9);
	CHECK_NEAR(w.mag_ut[1], 15.0, 1e-9);
	CHECK_NEAR(w.mag_ut[2], -43.0, 1e-9);
	CHECK_NEAR(w.mag_clean_ut[0], 20.0, 1e-12);

	/* A hard-iron step (1, 2, -4) at 30 s: absent just before, added from then on. */
	p.hard_iron_step_ut[0] = 1.0;
	p.hard_iron_step_ut[1] = 2.0;
	p.hard_iron_step_ut[2] = -4.0;
	p.hard_iron_step_at_s = 30.0;
	sim_world_at(&p, 29.999, &w);
	CHECK_NEAR(w.mag_ut[0], 5.0, 1e-9);
	CHECK_NEAR(w.mag_ut[2], -43.0, 1e-9);
	sim_world_at(&p, 30.0, &w);
	CHECK_NEAR(w.mag_ut[0], 6.0, 1e-9);
	CHECK_NEAR(w.mag_ut[1], 17.0, 1e-9);
	CHECK_NEAR(w.mag_ut[2], -47.0, 1e-9);
	memset(p.hard_iron_step_ut, 0, sizeof(p.hard_iron_step_ut));

	/* Disruptor: on for the first 30% of each 10 s period. */
	p.disruptor_ut[2] = 100.0;
	p.disruptor_period_s = 10.0;
	p.disruptor_duty = 0.3;
	sim_world_at(&p, 12.0, &w);
	CHECK(w.disruptor_on);
	CHECK_NEAR(w.mag_ut[2], 57.0, 1e-9);
	sim_world_at(&p, 14.0, &w);
	CHECK(!w.disruptor_on);
	CHECK_NEAR(w.mag_ut[2], -43.0, 1e-9);

	/* Linear acceleration (0.5 Hz, peak at t = 0.5 s along x) and vibration. */
	quiet(&p);
	p.linear_accel_mps2 = 2.0;
	sim_world_at(&p, 0.5, &w);
	CHECK_NEAR(w.accel_mps2[0] - w.accel_clean_mps2[0], 2.0, 1e-9);
	p.linear_accel_mps2 = 0.0;
	p.vibration_mps2 = 1.0;
	{
		double peak = 0.0;

		for (int i = 0; i < 400; i++) {
			sim_world_at(&p, i * 0.001, &w);
			peak = fmax(peak, fabs(w.accel_mps2[2] - w.accel_clean_mps2[2]));
		}
		CHECK_NEAR(peak, 1.0, 0.02);
	}
}

static void test_noise(void)
{
	struct sim_params p;
	struct sim_world_state a, b;
	double sum2_m[3] = { 0 }, sum2_a[3] = { 0 }, sum_m = 0.0;
	const int n = 20000;

	sim_params_defaults(&p);
	/* Determinism and independence from call order. */
	sim_world_at(&p, 2.0, &a);
	sim_world_at(&p, 1.0, &b);
	sim_world_at(&p, 2.0, &b);
	CHECK(memcmp(a.mag_ut, b.mag_ut, sizeof(a.mag_ut)) == 0);
	CHECK(memcmp(a.accel_mps2, b.accel_mps2, sizeof(a.accel_mps2)) == 0);
	p.seed = 2;
	sim_world_at(&p, 2.0, &b);
	CHECK(fabs(a.mag_ut[0] - b.mag_ut[0]) > 1e-6);
	CHECK(fabs(a.accel_mps2[2] - b.accel_mps2[2]) > 1e-9);
	CHECK(sim_noise_hash(1, 2, 3) == sim_noise_hash(1, 2, 3));
	CHECK(sim_noise_hash(1, 2, 3) != sim_noise_hash(1, 2, 4));
	CHECK(sim_noise_hash(1, 2, 3) != sim_noise_hash(1, 3, 3));

	/* RMS within 20% of the configured 1-sigma; mean near 0. */
	p.seed = 7;
	for (int i = 0; i < n; i++) {
		sim_world_at(&p, i * 0.01, &a);
		for (int k = 0; k < 3; k++) {
			double dm = a.mag_ut[k] - a.mag_clean_ut[k];
			double da = a.accel_mps2[k] - a.accel_clean_mps2[k];

			sum2_m[k] += dm * dm;
			sum2_a[k] += da * da;
			if (k == 0)
				sum_m += dm;
		}
	}
	for (int k = 0; k < 3; k++) {
		CHECK_NEAR(sqrt(sum2_m[k] / n), p.mag_noise_ut, 0.2 * p.mag_noise_ut);
		CHECK_NEAR(sqrt(sum2_a[k] / n), p.accel_noise_mps2, 0.2 * p.accel_noise_mps2);
	}
	CHECK_NEAR(sum_m / n, 0.0, 5.0 * p.mag_noise_ut / sqrt(n));
}

static void test_spin(void)
{
	struct sim_params p;
	struct sim_world_state w0, w1;

	quiet(&p);
	p.motion = SIM_MOTION_SPIN;
	p.spin_rate_dps = 30.0;
	p.heading_deg = 350.0;
	p.pitch_deg = 5.0;
	for (double t = 0.0; t < 20.0; t += 1.7) {
		sim_world_at(&p, t, &w0);
		sim_world_at(&p, t + 0.1, &w1);
		CHECK_NEAR(angle_diff_deg(w1.heading_deg, w0.heading_deg), 3.0, 1e-9);
		CHECK_NEAR(angle_diff_deg(w0.heading_deg, 350.0 + 30.0 * t), 0.0, 1e-9);
		CHECK_NEAR(w0.pitch_deg, 5.0, 1e-9);
		CHECK(w0.heading_deg >= 0.0 && w0.heading_deg < 360.0);
	}
}

/* 100 equal-area cells: 10 bands of equal z (area is proportional to dz) by 10
 * sectors of azimuth. */
static int sphere_cell(const double v[3])
{
	double u[3] = { 0.0, 0.0, 1.0 };
	int band, sector;

	vec3_normalize(v, u);
	band = (int)((u[2] + 1.0) / 0.2);
	sector = (int)((atan2(u[1], u[0]) + M_PI) / (2.0 * M_PI) * 10.0);
	band = band > 9 ? 9 : band;
	sector = sector > 9 ? 9 : sector;
	return band * 10 + sector;
}

static void test_tumble(void)
{
	struct sim_params p;
	struct sim_world_state w;
	struct sim_trajectory trajectory;
	bool cell[100] = { false }, heading_bin[36] = { false };
	int cells = 0, bins = 0;
	double period;

	quiet(&p);
	p.motion = SIM_MOTION_TUMBLE;
	sim_world_trajectory(&p, &trajectory);
	period = sim_motion_tumble_period_s(&trajectory);
	CHECK(period > 30.0 && period <= 65.0);
	for (double t = 0.0; t < period; t += 0.02) {
		sim_world_at(&p, t, &w);
		CHECK_NEAR(vec3_norm(w.accel_mps2), STANDARD_GRAVITY_MPS2, 1e-9);
		cell[sphere_cell(w.accel_mps2)] = true;
		heading_bin[(int)(w.heading_deg / 10.0) % 36] = true;
	}
	for (int i = 0; i < 100; i++)
		cells += cell[i];
	for (int i = 0; i < 36; i++)
		bins += heading_bin[i];
	CHECK_MSG(cells >= 90, "tumble visited %d of 100 cells", cells);
	CHECK_INT_EQ(bins, 36);

	/* Rate scales the period. */
	p.tumble_rate_dps = 45.0;
	sim_world_trajectory(&p, &trajectory);
	CHECK_NEAR(sim_motion_tumble_period_s(&trajectory), 2.0 * period, 1e-9);
}

static void test_drive(void)
{
	struct sim_params p;
	struct sim_world_state w, prev;
	double max_tilt = 0.0, min_h = 1e9, max_h = -1e9, unwrapped = 0.0, max_rate = 0.0;

	quiet(&p);
	p.motion = SIM_MOTION_DRIVE;
	p.drive_tilt_deg = 4.0;
	sim_world_at(&p, 0.0, &prev);
	for (double t = 0.05; t < 600.0; t += 0.05) {
		double d;

		sim_world_at(&p, t, &w);
		max_tilt = fmax(max_tilt, fmax(fabs(w.pitch_deg), fabs(w.roll_deg)));
		d = angle_diff_deg(w.heading_deg, prev.heading_deg);
		unwrapped += d;
		max_rate = fmax(max_rate, fabs(d) / 0.05);
		min_h = fmin(min_h, unwrapped);
		max_h = fmax(max_h, unwrapped);
		prev = w;
	}
	CHECK(max_tilt <= 4.0 + 1e-9);
	CHECK(max_tilt > 3.0);
	CHECK_MSG(max_h - min_h > 180.0, "heading wandered over %.1f deg", max_h - min_h);
	CHECK(max_rate <= 31.0 + 1e-6);

	/* drive_time_scale 2.5: the same poses 2.5 times sooner. */
	{
		struct sim_params fast = p;
		struct sim_world_state a, b;

		fast.drive_time_scale = 2.5;
		for (double t = 1.0; t < 100.0; t += 7.3) {
			sim_world_at(&p, t, &a);
			sim_world_at(&fast, t / 2.5, &b);
			CHECK_NEAR(angle_diff_deg(a.heading_deg, b.heading_deg), 0.0, 1e-9);
			CHECK_NEAR(a.pitch_deg, b.pitch_deg, 1e-9);
			CHECK_NEAR(a.roll_deg, b.roll_deg, 1e-9);
		}
	}
}

static void test_fault_window(void)
{
	struct sim_params p;

	sim_params_defaults(&p);
	CHECK_INT_EQ(sim_world_fault_at(&p, 1.0), SIM_FAULT_NONE);
	p.fault = SIM_FAULT_NACK;
	p.fault_start_s = 2.0;
	p.fault_duration_s = 0.5;
	CHECK_INT_EQ(sim_world_fault_at(&p, 1.99), SIM_FAULT_NONE);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.0), SIM_FAULT_NACK);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.49), SIM_FAULT_NACK);
	CHECK_INT_EQ(sim_world_fault_at(&p, 2.5), SIM_FAULT_NONE);
}

static bool same_bits(const void *a, const void *b, size_t n)
{
	return memcmp(a, b, n) == 0;
}

/* The members of POSE and TEMPERATURE (sim_world_part) of w are all's, bit for bit */
static bool shared_same(const struct sim_world_state *w, const struct sim_world_state *all)
{
	return same_bits(&w->t_s, &all->t_s, sizeof(double)) &&
	       same_bits(&w->heading_deg, &all->heading_deg, sizeof(double)) &&
	       same_bits(&w->pitch_deg, &all->pitch_deg, sizeof(double)) &&
	       same_bits(&w->roll_deg, &all->roll_deg, sizeof(double)) &&
	       same_bits(&w->geo_heading_deg, &all->geo_heading_deg, sizeof(double)) &&
	       same_bits(&w->declination_deg, &all->declination_deg, sizeof(double)) &&
	       same_bits(&w->temperature_c, &all->temperature_c, sizeof(double));
}

/* A chip's part of the world (what the simulator latches per chip) against the whole: over
 * 2000 instants of each world (a drive with iron, misalignment, a disruptor, linear
 * acceleration and vibration; the default drive; a noise-free level static pose, whose
 * gravity has exact zeros, signed as the whole rotation signs them; a tilted spin; a tumble),
 * every member a part computes is bit for bit sim_world_at's, the others zero; the
 * accelerometer alone (its gravity from the rotation's third row only) too, and
 * sim_world_model_complete fills in its angles and temperature bit for bit. */
static void test_parts(void)
{
	static const double zero3[3] = { 0.0, 0.0, 0.0 };
	unsigned differ = 0, not_zero = 0, incomplete = 0;

	for (int world = 0; world < 5; world++) {
		struct sim_params p;
		struct sim_world_model m;

		sim_params_defaults(&p);
		if (world == 0) {
			p.motion = SIM_MOTION_DRIVE;
			p.hard_iron_ut[0] = 12.0;
			p.soft_iron[0][1] = p.soft_iron[1][0] = 0.05;
			p.misalignment_deg[0] = 1.5;
			p.misalignment_deg[2] = -2.0;
			p.disruptor_period_s = 3.0;
			p.disruptor_duty = 0.3;
			p.disruptor_ut[1] = 8.0;
			p.linear_accel_mps2 = 0.5;
			p.vibration_mps2 = 0.2;
		} else if (world == 1) {
			p.motion = SIM_MOTION_DRIVE;
		} else if (world == 2) {
			p.heading_deg = 30.0;
			p.accel_noise_mps2 = 0.0;
			p.mag_noise_ut = 0.0;
		} else if (world == 3) {
			p.motion = SIM_MOTION_SPIN;
			p.pitch_deg = 3.0;
			p.roll_deg = -2.0;
		} else {
			p.motion = SIM_MOTION_TUMBLE;
		}
		sim_world_model_init(&m, &p);
		for (int i = 0; i < 2000; i++) {
			double t = 0.0123 + i * 0.00731;
			struct sim_world_state all, acc, mag, acc_only, mag_only;

			sim_world_at(&p, t, &all);
			sim_world_parts_at(&p, t, SIM_WORLD_ACCEL | SIM_WORLD_POSE | SIM_WORLD_TEMPERATURE, &acc);
			sim_world_parts_at(&p, t, SIM_WORLD_MAG | SIM_WORLD_POSE | SIM_WORLD_TEMPERATURE, &mag);
			sim_world_model_parts_at(&m, t, SIM_WORLD_ACCEL, &acc_only);
			sim_world_model_parts_at(&m, t, SIM_WORLD_MAG, &mag_only);
			if (!shared_same(&acc, &all) || !shared_same(&mag, &all))
				differ++;
			if (!same_bits(acc.accel_mps2, all.accel_mps2, sizeof(all.accel_mps2)) ||
			    !same_bits(acc.accel_clean_mps2, all.accel_clean_mps2, sizeof(all.accel_clean_mps2)) ||
			    !same_bits(acc_only.accel_mps2, all.accel_mps2, sizeof(all.accel_mps2)) ||
			    !same_bits(acc_only.accel_clean_mps2, all.accel_clean_mps2, sizeof(all.accel_clean_mps2)) ||
			    !same_bits(mag.mag_ut, all.mag_ut, sizeof(all.mag_ut)) ||
			    !same_bits(mag.mag_clean_ut, all.mag_clean_ut, sizeof(all.mag_clean_ut)) ||
			    !same_bits(mag_only.mag_ut, all.mag_ut, sizeof(all.mag_ut)) || mag.disruptor_on != all.disruptor_on)
				differ++;
			if (!same_bits(acc.mag_ut, zero3, sizeof(zero3)) || !same_bits(acc.mag_clean_ut, zero3, sizeof(zero3)) ||
			    acc.disruptor_on || !same_bits(mag.accel_mps2, zero3, sizeof(zero3)) ||
			    !same_bits(mag.accel_clean_mps2, zero3, sizeof(zero3)) || acc_only.heading_deg != 0.0 ||
			    acc_only.pitch_deg != 0.0 || acc_only.temperature_c != 0.0 || mag_only.roll_deg != 0.0)
				not_zero++;
			sim_world_model_complete(&m, SIM_WORLD_ACCEL, &acc_only);
			sim_world_model_complete(&m, SIM_WORLD_MAG, &mag_only);
			if (!shared_same(&acc_only, &all) || !shared_same(&mag_only, &all))
				incomplete++;
		}
	}
	CHECK_INT_EQ(differ, 0);
	CHECK_INT_EQ(not_zero, 0);
	CHECK_INT_EQ(incomplete, 0);
}

int main(void)
{
	test_defaults_and_names();
	test_level_north();
	test_frames_formula();
	test_iron_misalignment_disruptor();
	test_noise();
	test_spin();
	test_tumble();
	test_drive();
	test_fault_window();
	test_parts();
	return check_exit();
}
