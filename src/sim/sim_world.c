/* sim_world: the simulated physical world at time t (see sim_world.h). */
#include "headingd/sim/sim_world.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <string.h>
#include <strings.h>

#include "headingd/sim/sim_noise.h"
#include "headingd/base/vec3.h"

/* Noise channels of sim_noise: one per physical quantity and axis. */
enum {
	NOISE_ACCEL_X = 0,
	NOISE_MAG_X = 3,
	NOISE_TEMPERATURE = 6,
};

#define LINEAR_ACCEL_HZ 0.5
#define VIBRATION_HZ 25.0

void sim_params_defaults(struct sim_params *p)
{
	memset(p, 0, sizeof(*p));
	p->part = SIM_PART_LSM303DLHC;
	p->motion = SIM_MOTION_STATIC;
	p->seed = 1;
	/* A mid-latitude field: 20 uT north, 45 uT down (inclination ~66 deg). */
	p->earth_field_ned_ut[0] = 20.0;
	p->earth_field_ned_ut[2] = 45.0;
	p->spin_rate_dps = 30.0;
	p->tumble_rate_dps = 90.0;
	p->drive_tilt_deg = 5.0;
	p->drive_time_scale = 1.0;
	mat3_identity(p->soft_iron);
	p->mag_noise_ut = 0.3;
	p->accel_noise_mps2 = 0.02;
	p->temperature_c = 25.0;
	p->fault = SIM_FAULT_NONE;
}

/* FRD -> FLU: y and z change sign. */
static void frd_to_flu(const double frd[3], double flu[3])
{
	flu[0] = frd[0];
	flu[1] = -frd[1];
	flu[2] = -frd[2];
}

static uint64_t noise_tick(double t_s)
{
	/* Whole microseconds: samples at the same instant share their noise, samples at
	 * different instants (any ODR up to 1 MHz) get independent noise. */
	return (uint64_t)(int64_t)llround(t_s * 1e6);
}

static bool disruptor_on_at(const struct sim_params *p, double t_s)
{
	double phase;

	if (p->disruptor_period_s <= 0.0 || p->disruptor_duty <= 0.0)
		return false;
	phase = fmod(t_s, p->disruptor_period_s);
	if (phase < 0.0)
		phase += p->disruptor_period_s;
	return phase < p->disruptor_duty * p->disruptor_period_s;
}

void sim_world_trajectory(const struct sim_params *p, struct sim_trajectory *out)
{
	out->motion = p->motion;
	out->heading_deg = p->heading_deg;
	out->pitch_deg = p->pitch_deg;
	out->roll_deg = p->roll_deg;
	out->spin_rate_dps = p->spin_rate_dps;
	out->tumble_rate_dps = p->tumble_rate_dps;
	out->drive_tilt_deg = p->drive_tilt_deg;
	out->drive_time_scale = p->drive_time_scale;
	sim_motion_prepare(out);
}

void sim_world_model_init(struct sim_world_model *m, const struct sim_params *p)
{
	m->p = p;
	sim_world_trajectory(p, &m->trajectory);
	m->declination_deg = atan2(p->earth_field_ned_ut[1], p->earth_field_ned_ut[0]) * DEG_PER_RAD;
	mat3_from_euler_zyx(p->misalignment_deg[0] * RAD_PER_DEG, p->misalignment_deg[1] * RAD_PER_DEG,
			    p->misalignment_deg[2] * RAD_PER_DEG, m->misalignment);
}

/* clean + a manoeuvre term + a vibration term, as the world adds them. Without either
 * (both amplitudes 0, the default) the terms are zeros and the sum is clean itself, except
 * for a clean value of zero, where the zeros' signs decide the sign of the result. */
static double accel_axis(double clean, double linear_amp, double linear_sin_arg, double vib_amp,
			 double vib_sin_arg)
{
	if (linear_amp == 0.0 && vib_amp == 0.0 && clean != 0.0)
		return clean;
	return clean + linear_amp * sin(linear_sin_arg) + vib_amp * sin(vib_sin_arg);
}

/* Gravity in the body (FRD) from the rotation's third row alone: R^T (0, 0, -g) is
 * 0 * R[0][i] + 0 * R[1][i] + R[2][i] * -g, which is the last term exactly unless that term is
 * zero (then the zero products' signs decide the sign of the sum); false then, or for NaN. */
static bool gravity_from_down_row(const double row[3], const double gravity_ned[3], double v[3])
{
	for (int i = 0; i < 3; i++) {
		v[i] = row[i] * gravity_ned[2];
		if (!(fabs(v[i]) > 0.0))
			return false;
	}
	return true;
}

void sim_world_model_parts_at(const struct sim_world_model *m, double t_s, unsigned parts,
			      struct sim_world_state *out)
{
	static const double gravity_ned[3] = { 0.0, 0.0, -STANDARD_GRAVITY_MPS2 };
	const struct sim_params *p = m->p;
	struct sim_pose pose;
	double v[3], m_mis[3], row[3], gravity_frd[3];
	uint64_t tick = noise_tick(t_s);
	/* the accelerometer alone needs only the rotation's third row (no heading) */
	bool rotation = (parts & (SIM_WORLD_MAG | SIM_WORLD_POSE)) != 0, have_gravity = false;

	memset(out, 0, sizeof(*out));
	out->t_s = t_s;
	if ((parts & SIM_WORLD_ACCEL) && !rotation)
		have_gravity = sim_motion_down_row_at(&m->trajectory, t_s, row) == 0 &&
			       gravity_from_down_row(row, gravity_ned, gravity_frd);
	rotation = rotation || ((parts & SIM_WORLD_ACCEL) && !have_gravity);
	if (parts & SIM_WORLD_POSE)
		sim_motion_pose_at(&m->trajectory, t_s, &pose);
	else if (rotation)
		sim_motion_rotation_at(&m->trajectory, t_s, pose.r_ned_from_frd);

	if (parts & SIM_WORLD_POSE) {
		out->declination_deg = m->declination_deg;
		out->geo_heading_deg = angle_wrap_360_deg(pose.heading_rad * DEG_PER_RAD);
		out->heading_deg = angle_wrap_360_deg(out->geo_heading_deg - out->declination_deg);
		out->pitch_deg = pose.pitch_rad * DEG_PER_RAD;
		out->roll_deg = pose.roll_rad * DEG_PER_RAD;
	}

	/* Accelerometer: specific force rotated into the body, then the manoeuvre (mostly
	 * fore-aft), the vibration (mostly vertical) and white noise. */
	if (parts & SIM_WORLD_ACCEL) {
		double w_lin = 2.0 * M_PI * LINEAR_ACCEL_HZ * t_s;
		double w_vib = 2.0 * M_PI * VIBRATION_HZ * t_s;

		if (have_gravity)
			memcpy(v, gravity_frd, sizeof(v));
		else
			mat3_mul_vec_transposed(pose.r_ned_from_frd, gravity_ned, v);
		frd_to_flu(v, out->accel_clean_mps2);
		out->accel_mps2[0] = accel_axis(out->accel_clean_mps2[0], p->linear_accel_mps2, w_lin,
						0.3 * p->vibration_mps2, w_vib);
		out->accel_mps2[1] = accel_axis(out->accel_clean_mps2[1], 0.4 * p->linear_accel_mps2,
						0.7 * w_lin + 1.0, 0.3 * p->vibration_mps2, w_vib + 1.3);
		out->accel_mps2[2] = out->accel_clean_mps2[2];
		if (p->vibration_mps2 != 0.0 || out->accel_mps2[2] == 0.0)
			out->accel_mps2[2] += p->vibration_mps2 * sin(w_vib + 2.1);
		for (int i = 0; i < 3; i++)
			out->accel_mps2[i] += p->accel_noise_mps2 *
					      sim_noise_gaussian(p->seed, tick, (uint32_t)(NOISE_ACCEL_X + i));
	}

	/* Magnetometer: the Earth field in the body (the truth), then the host's iron,
	 * the mag-to-accel misalignment, the disruptor and noise. */
	if (parts & SIM_WORLD_MAG) {
		mat3_mul_vec_transposed(pose.r_ned_from_frd, p->earth_field_ned_ut, v);
		frd_to_flu(v, out->mag_clean_ut);
		mat3_mul_vec(m->misalignment, out->mag_clean_ut, m_mis);
		mat3_mul_vec(p->soft_iron, m_mis, out->mag_ut);
		vec3_add(out->mag_ut, p->hard_iron_ut, out->mag_ut);
		if (t_s >= p->hard_iron_step_at_s)
			vec3_add(out->mag_ut, p->hard_iron_step_ut, out->mag_ut);
		out->disruptor_on = disruptor_on_at(p, t_s);
		if (out->disruptor_on)
			vec3_add(out->mag_ut, p->disruptor_ut, out->mag_ut);
		for (int i = 0; i < 3; i++)
			out->mag_ut[i] += p->mag_noise_ut *
					  sim_noise_gaussian(p->seed, tick, (uint32_t)(NOISE_MAG_X + i));
	}

	/* Temperature: ambient plus a little sensor noise (0.05 C). */
	if (parts & SIM_WORLD_TEMPERATURE)
		out->temperature_c = p->temperature_c + 0.05 * sim_noise_gaussian(p->seed, tick, NOISE_TEMPERATURE);
}

void sim_world_model_complete(const struct sim_world_model *m, unsigned have_parts, struct sim_world_state *st)
{
	unsigned missing = (SIM_WORLD_POSE | SIM_WORLD_TEMPERATURE) & ~have_parts;
	struct sim_world_state more;

	if (!missing)
		return;
	sim_world_model_parts_at(m, st->t_s, missing, &more);
	if (missing & SIM_WORLD_POSE) {
		st->heading_deg = more.heading_deg;
		st->pitch_deg = more.pitch_deg;
		st->roll_deg = more.roll_deg;
		st->geo_heading_deg = more.geo_heading_deg;
		st->declination_deg = more.declination_deg;
	}
	if (missing & SIM_WORLD_TEMPERATURE)
		st->temperature_c = more.temperature_c;
}

void sim_world_parts_at(const struct sim_params *p, double t_s, unsigned parts, struct sim_world_state *out)
{
	struct sim_world_model m;

	sim_world_model_init(&m, p);
	sim_world_model_parts_at(&m, t_s, parts, out);
}

void sim_world_at(const struct sim_params *p, double t_s, struct sim_world_state *out)
{
	sim_world_parts_at(p, t_s, SIM_WORLD_ALL, out);
}

long sim_world_fault_window_at(const struct sim_params *p, double t_s)
{
	double k;

	if (p->fault == SIM_FAULT_NONE || p->fault_duration_s <= 0.0 || t_s < p->fault_start_s)
		return -1;
	if (p->fault_period_s <= 0.0)
		return 0;
	k = floor((t_s - p->fault_start_s) / p->fault_period_s);
	return k > (double)LONG_MAX ? LONG_MAX : (long)k;
}

enum sim_fault sim_world_fault_at(const struct sim_params *p, double t_s)
{
	long k = sim_world_fault_window_at(p, t_s);
	double opened_s;

	if (k < 0)
		return SIM_FAULT_NONE;
	opened_s = p->fault_start_s + (p->fault_period_s > 0.0 ? (double)k * p->fault_period_s : 0.0);
	return t_s < opened_s + p->fault_duration_s ? p->fault : SIM_FAULT_NONE;
}

struct name_entry {
	const char *name;
	int value;
};

static const struct name_entry motion_names[] = {
	{ "static", SIM_MOTION_STATIC },
	{ "spin", SIM_MOTION_SPIN },
	{ "tumble", SIM_MOTION_TUMBLE },
	{ "drive", SIM_MOTION_DRIVE },
	{ NULL, 0 },
};

/* The first entry for a value is its canonical name; later ones are aliases. */
static const struct name_entry part_names[] = {
	{ "lsm303dlhc", SIM_PART_LSM303DLHC },
	{ "lsm303agr", SIM_PART_LSM303AGR },
	{ "foreign", SIM_PART_FOREIGN },
	{ "dlhc", SIM_PART_LSM303DLHC },
	{ "agr", SIM_PART_LSM303AGR },
	{ NULL, 0 },
};

static const struct name_entry fault_names[] = {
	{ "none", SIM_FAULT_NONE },
	{ "nack", SIM_FAULT_NACK },
	{ "absent", SIM_FAULT_ABSENT },
	{ "stuck", SIM_FAULT_STUCK },
	{ "eio", SIM_FAULT_EIO },
	{ "reset", SIM_FAULT_RESET },
	{ NULL, 0 },
};

static const char *name_of(const struct name_entry *table, int value)
{
	for (const struct name_entry *e = table; e->name; e++)
		if (e->value == value)
			return e->name;
	return "unknown";
}

static int name_parse(const struct name_entry *table, const char *name, int *out)
{
	if (!name)
		return -EINVAL;
	for (const struct name_entry *e = table; e->name; e++) {
		if (strcasecmp(e->name, name) == 0) {
			*out = e->value;
			return 0;
		}
	}
	return -EINVAL;
}

const char *sim_motion_name(enum sim_motion m)
{
	return name_of(motion_names, (int)m);
}

int sim_motion_parse(const char *name, enum sim_motion *out)
{
	int v, rc = name_parse(motion_names, name, &v);

	if (rc == 0)
		*out = (enum sim_motion)v;
	return rc;
}

const char *sim_part_name(enum sim_part p)
{
	return name_of(part_names, (int)p);
}

int sim_part_parse(const char *name, enum sim_part *out)
{
	int v, rc = name_parse(part_names, name, &v);

	if (rc == 0)
		*out = (enum sim_part)v;
	return rc;
}

const char *sim_fault_name(enum sim_fault f)
{
	return name_of(fault_names, (int)f);
}

int sim_fault_parse(const char *name, enum sim_fault *out)
{
	int v, rc = name_parse(fault_names, name, &v);

	if (rc == 0)
		*out = (enum sim_fault)v;
	return rc;
}
