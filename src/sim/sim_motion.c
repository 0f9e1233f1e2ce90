/* sim_motion: orientation trajectories (see sim_motion.h). */
#include "headingd/sim/sim_motion.h"

#include <math.h>

#include "headingd/base/vec3.h"

/* TUMBLE rate ratios. 1/K_POLAR = 9 + sqrt(37) ~ 15.08 fast-roll turns per polar
 * sweep: close to 15 so the spiral's turns are ~24 deg apart per pass and the two
 * passes of a period interleave (measured: >= 99 of 100 equal-area cells for any start
 * time and cell-grid azimuth), but irrational so the path never closes on itself.
 * K_YAW is another irrational ratio so the heading is not locked to the roll. */
#define TUMBLE_K_POLAR (1.0 / 15.08276253029822)
#define TUMBLE_K_YAW 0.1545084971874737

struct harmonic {
	double amplitude, freq_hz, phase_rad;
};

/* DRIVE: heading rate in deg/s as a sum of slow turns (amplitudes sum to 31 deg/s). */
static const struct harmonic drive_turn_dps[SIM_MOTION_DRIVE_TURNS] = {
	{ 18.0, 0.013, 0.3 },
	{ 9.0, 0.041, 1.7 },
	{ 4.0, 0.113, 4.1 },
};
/* DRIVE: pitch and roll as fractions of drive_tilt_deg; each set's amplitudes sum to 1,
 * so |pitch|, |roll| <= drive_tilt_deg. Frequencies of terrain bumps and body sway. */
static const struct harmonic drive_pitch[] = {
	{ 0.55, 0.23, 0.4 },
	{ 0.30, 0.71, 2.2 },
	{ 0.15, 1.90, 5.0 },
};
static const struct harmonic drive_roll[] = {
	{ 0.50, 0.17, 1.1 },
	{ 0.35, 0.53, 3.3 },
	{ 0.15, 2.30, 0.7 },
};

#define N_HARMONICS 3

static double harmonic_sum(const struct harmonic *h, double t_s)
{
	double s = 0.0;

	for (int i = 0; i < N_HARMONICS; i++)
		s += h[i].amplitude * sin(2.0 * M_PI * h[i].freq_hz * t_s + h[i].phase_rad);
	return s;
}

/* Integral from 0 to t of harmonic_sum (closed form, so the heading is exact at any t
 * without integrating step by step); cos_phase[i] = cos(h[i].phase_rad). */
static double harmonic_integral(const struct harmonic *h, const double *cos_phase, double t_s)
{
	double s = 0.0;

	for (int i = 0; i < N_HARMONICS; i++) {
		double w = 2.0 * M_PI * h[i].freq_hz;

		s += h[i].amplitude / w * (cos_phase[i] - cos(w * t_s + h[i].phase_rad));
	}
	return s;
}

void sim_motion_prepare(struct sim_trajectory *p)
{
	for (int i = 0; i < SIM_MOTION_DRIVE_TURNS; i++)
		p->drive_turn_cos_phase[i] = cos(drive_turn_dps[i].phase_rad);
}

static void rot_z(double a_rad, double m[3][3])
{
	mat3_from_euler_zyx(0.0, 0.0, a_rad, m);
}

static void rot_y(double a_rad, double m[3][3])
{
	mat3_from_euler_zyx(0.0, a_rad, 0.0, m);
}

static void pose_from_matrix(struct sim_pose *out)
{
	double (*r)[3] = out->r_ned_from_frd;
	double s = -r[2][0];

	if (s > 1.0)
		s = 1.0;
	if (s < -1.0)
		s = -1.0;
	out->pitch_rad = asin(s);
	out->roll_rad = atan2(r[2][1], r[2][2]);
	out->heading_rad = atan2(r[1][0], r[0][0]);
}

/* The third row of mat3_from_euler_zyx(roll, pitch, any yaw): the same expressions, so the
 * same bits, without the yaw's sine and cosine. */
static void down_row_from_euler(double pitch_rad, double roll_rad, double row[3])
{
	double cr = cos(roll_rad), sr = sin(roll_rad);
	double cp = cos(pitch_rad), sp = sin(pitch_rad);

	row[0] = -sp;
	row[1] = cp * sr;
	row[2] = cp * cr;
}

/* DRIVE's tilts at t_s (sim_motion_rotation_at and sim_motion_down_row_at share them) */
static void drive_tilts(const struct sim_trajectory *p, double t_s, double *pitch_rad, double *roll_rad)
{
	double tilt = p->drive_tilt_deg * RAD_PER_DEG;
	double t = p->drive_time_scale * t_s;

	*pitch_rad = tilt * harmonic_sum(drive_pitch, t);
	*roll_rad = tilt * harmonic_sum(drive_roll, t);
}

double sim_motion_tumble_period_s(const struct sim_trajectory *p)
{
	double w = fabs(p->tumble_rate_dps);

	if (w <= 0.0)
		return INFINITY;
	return 360.0 / (TUMBLE_K_POLAR * w);
}

void sim_motion_rotation_at(const struct sim_trajectory *p, double t_s, double r_ned_from_frd[3][3])
{
	double h0 = p->heading_deg * RAD_PER_DEG;
	double pitch0 = p->pitch_deg * RAD_PER_DEG;
	double roll0 = p->roll_deg * RAD_PER_DEG;

	switch (p->motion) {
	case SIM_MOTION_SPIN:
		mat3_from_euler_zyx(roll0, pitch0, h0 + p->spin_rate_dps * RAD_PER_DEG * t_s, r_ned_from_frd);
		break;
	case SIM_MOTION_TUMBLE: {
		double w = p->tumble_rate_dps * RAD_PER_DEG * t_s;
		double a[3][3], b[3][3], c[3][3];

		rot_z(h0 + TUMBLE_K_YAW * w, a);
		rot_y(TUMBLE_K_POLAR * w, b);
		rot_z(w, c);
		mat3_mul(a, b, r_ned_from_frd);
		mat3_mul(r_ned_from_frd, c, r_ned_from_frd);
		break;
	}
	case SIM_MOTION_DRIVE: {
		double t = p->drive_time_scale * t_s, pitch, roll;
		double heading = h0 + harmonic_integral(drive_turn_dps, p->drive_turn_cos_phase, t) * RAD_PER_DEG;

		drive_tilts(p, t_s, &pitch, &roll);
		mat3_from_euler_zyx(roll, pitch, heading, r_ned_from_frd);
		break;
	}
	case SIM_MOTION_STATIC:
	default:
		mat3_from_euler_zyx(roll0, pitch0, h0, r_ned_from_frd);
		break;
	}
}

int sim_motion_down_row_at(const struct sim_trajectory *p, double t_s, double row[3])
{
	double pitch, roll;

	switch (p->motion) {
	case SIM_MOTION_SPIN:
	case SIM_MOTION_STATIC:
		down_row_from_euler(p->pitch_deg * RAD_PER_DEG, p->roll_deg * RAD_PER_DEG, row);
		return 0;
	case SIM_MOTION_DRIVE:
		drive_tilts(p, t_s, &pitch, &roll);
		down_row_from_euler(pitch, roll, row);
		return 0;
	default:
		return -1;  /* TUMBLE: the row is the whole product's */
	}
}

void sim_motion_pose_at(const struct sim_trajectory *p, double t_s, struct sim_pose *out)
{
	sim_motion_rotation_at(p, t_s, out->r_ned_from_frd);
	/* The angles re-derived from the matrix, so that they are always in canonical ranges. */
	pose_from_matrix(out);
}
