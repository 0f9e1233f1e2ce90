/* bench_calibration: calibration accuracy benchmark over the simulator (not a timed test).
 *
 * For each scenario a 10k-sample tumble is generated with sim_world_at (datasheet-level
 * noise, the scenario's hard/soft iron and misalignment) and calibrated with minmax,
 * ellipsoid and ellipsoid+align. Each calibration is then evaluated on 36 headings x tilts
 * of 0, 15 and 30 deg (pitch and roll in 4 directions) with 1 s (50 samples) per pose:
 * heading = atan2(East.x, North.x), East = m x a, North = a x East (frames.h), against the
 * simulator's true heading. "systematic" is the 1-s mean error per pose; "noise floor" is
 * the per-sample spread about that mean, what the sensor noise alone allows.
 * Targets (issue 3): ellipsoid systematic p95 <= 0.3 deg, max <= 0.5 deg; fit <= 20 ms. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/calib/calib_fit.h"
#include "headingd/engine/calib_model.h"
#include "headingd/sim/sim_world.h"
#include "headingd/base/vec3.h"

enum { FIT_SAMPLES = 10000, POSE_SAMPLES = 50, MAX_POSES = 36 * 9 };

struct scenario {
	const char *name;
	double hard_iron_ut[3];
	double soft_gains[3];
	double soft_rot_deg[3];
	double misalignment_deg[3];
};

static const struct scenario scenarios[] = {
	{"clean", {0, 0, 0}, {1, 1, 1}, {0, 0, 0}, {0, 0, 0}},
	{"hard 80uT", {80, -55, 40}, {1, 1, 1}, {0, 0, 0}, {0, 0, 0}},
	{"hard+soft15% rot", {80, -55, 40}, {1.15, 0.87, 1.05}, {30, -20, 50}, {0, 0, 0}},
	{"hard+soft+mis0.5", {80, -55, 40}, {1.15, 0.87, 1.05}, {30, -20, 50}, {0.3, -0.25, 0.3}},
};

static void set_scenario(struct sim_params *p, const struct scenario *s)
{
	double r[3][3];

	sim_params_defaults(p);
	memcpy(p->hard_iron_ut, s->hard_iron_ut, sizeof(p->hard_iron_ut));
	memcpy(p->misalignment_deg, s->misalignment_deg, sizeof(p->misalignment_deg));
	mat3_from_euler_zyx(s->soft_rot_deg[0] * RAD_PER_DEG, s->soft_rot_deg[1] * RAD_PER_DEG,
			    s->soft_rot_deg[2] * RAD_PER_DEG, r);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			p->soft_iron[i][j] = 0.0;
			for (int k = 0; k < 3; k++)
				p->soft_iron[i][j] += r[i][k] * s->soft_gains[k] * r[j][k];
		}
}

static double heading_deg(const double m[3], const double a[3])
{
	double east[3], north[3];

	vec3_cross(m, a, east);
	vec3_cross(a, east, north);
	/* |North| = |a| |East|: compare unit vectors, not raw components. */
	vec3_normalize(east, east);
	vec3_normalize(north, north);
	return angle_wrap_360_deg(atan2(east[0], north[0]) * DEG_PER_RAD);
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

struct stats {
	double rms, p95, max;
};

static struct stats stats_of(double *abs_err, size_t n)
{
	struct stats s = {0, 0, 0};

	for (size_t i = 0; i < n; i++)
		s.rms += abs_err[i] * abs_err[i];
	s.rms = sqrt(s.rms / (double)n);
	qsort(abs_err, n, sizeof(double), compare_double);
	s.p95 = abs_err[(size_t)ceil(0.95 * (double)n) - 1];
	s.max = abs_err[n - 1];
	return s;
}

/* Evaluate cal over the pose grid: systematic (per-pose mean) stats, per-sample RMS, floor. */
static void evaluate(const struct sim_params *base, const struct calibration *cal, struct stats *sys,
		     double *sample_rms, double *floor_deg)
{
	static double pose_err[MAX_POSES];
	size_t poses = 0;
	double sum2 = 0.0, jitter2 = 0.0;
	size_t count = 0;
	const double tilts[3] = {0.0, 15.0, 30.0};

	for (int h = 0; h < 36; h++) {
		for (int t = 0; t < 3; t++) {
			for (int d = 0; d < (t == 0 ? 1 : 4); d++) {
				struct sim_params p = *base;
				double errs[POSE_SAMPLES], mean = 0.0, dir = d * M_PI / 2.0 + M_PI / 4.0;

				p.motion = SIM_MOTION_STATIC;
				p.heading_deg = h * 10.0 + 3.0;
				p.pitch_deg = tilts[t] * cos(dir);
				p.roll_deg = tilts[t] * sin(dir);
				p.seed = base->seed + 1000u + (uint64_t)poses;
				for (int i = 0; i < POSE_SAMPLES; i++) {
					struct sim_world_state st;
					double m[3], a[3];

					sim_world_at(&p, i * 0.02, &st);
					calibration_apply_mag(cal, st.mag_ut, m);
					calibration_apply_accel(cal, st.accel_mps2, a);
					errs[i] = angle_diff_deg(heading_deg(m, a), st.heading_deg);
					mean += errs[i] / POSE_SAMPLES;
				}
				for (int i = 0; i < POSE_SAMPLES; i++) {
					sum2 += errs[i] * errs[i];
					jitter2 += (errs[i] - mean) * (errs[i] - mean);
					count++;
				}
				pose_err[poses++] = fabs(mean);
			}
		}
	}
	*sys = stats_of(pose_err, poses);
	*sample_rms = sqrt(sum2 / (double)count);
	*floor_deg = sqrt(jitter2 / (double)count);
}

static double now_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

int main(void)
{
	static double mag[FIT_SAMPLES][3], acc[FIT_SAMPLES][3], corr[FIT_SAMPLES][3];
	const char *methods[3] = {"minmax", "ellipsoid", "ellipsoid+align"};
	bool pass = true;

	printf("%-18s %-16s %8s %8s %8s %10s %10s %9s %8s\n", "scenario", "method", "sys_rms", "sys_p95", "sys_max",
	       "sample_rms", "noise_flr", "fit_ms", "align");
	for (size_t s = 0; s < sizeof(scenarios) / sizeof(scenarios[0]); s++) {
		struct sim_params p;
		double field = 0.0;

		set_scenario(&p, &scenarios[s]);
		p.motion = SIM_MOTION_TUMBLE;
		p.tumble_rate_dps = 30.0;
		field = vec3_norm(p.earth_field_ned_ut);
		for (int i = 0; i < FIT_SAMPLES; i++) {
			struct sim_world_state st;

			sim_world_at(&p, i * 0.02, &st);
			memcpy(mag[i], st.mag_ut, sizeof(mag[i]));
			memcpy(acc[i], st.accel_mps2, sizeof(acc[i]));
		}
		for (int m = 0; m < 3; m++) {
			struct calib_fit_options opt;
			struct calib_fit_result fit;
			struct calib_alignment al;
			struct calib_align_options aopt;
			struct calibration cal;
			struct error_info err;
			struct stats sys;
			double t0, t1, sample_rms, floor_deg, align_deg = 0.0;
			int rc;

			calib_fit_options_defaults(&opt);
			opt.expected_field = field;
			t0 = now_ms();
			rc = m == 0 ? calib_fit_minmax((const double (*)[3])mag, FIT_SAMPLES, &opt, &fit, &err)
				    : calib_fit_ellipsoid((const double (*)[3])mag, FIT_SAMPLES, &opt, &fit, &err);
			t1 = now_ms();
			if (rc) {
				printf("%-18s %-16s fit failed: %s\n", scenarios[s].name, methods[m], err.text);
				pass = false;
				continue;
			}
			calibration_identity(&cal);
			cal.has_mag = true;
			cal.mag = fit.model;
			cal.field_reference_ut = fit.field_reference;
			if (m == 2) {
				for (int i = 0; i < FIT_SAMPLES; i++)
					calib_model_apply(&cal.mag, mag[i], corr[i]);
				calib_align_options_defaults(&aopt);
				if (calib_align_estimate((const double (*)[3])corr, (const double (*)[3])acc, FIT_SAMPLES,
							 &aopt, &al, &err) == 0) {
					/* the estimator says whether its rotation is worth applying */
					if (al.apply) {
						memcpy(cal.mag_alignment, al.matrix, sizeof(al.matrix));
						align_deg = al.angle_deg;
					} else {
						printf("  alignment: %s\n", al.verdict);
					}
				} else {
					printf("  alignment failed: %s\n", err.text);
				}
				t1 = now_ms();
			}
			evaluate(&p, &cal, &sys, &sample_rms, &floor_deg);
			printf("%-18s %-16s %8.3f %8.3f %8.3f %10.3f %10.3f %9.2f %8.3f\n", scenarios[s].name, methods[m],
			       sys.rms, sys.p95, sys.max, sample_rms, floor_deg, t1 - t0, align_deg);
			if (m == 2 && (sys.p95 > 0.3 || sys.max > 0.5))
				pass = false;
			if (m >= 1 && t1 - t0 > 20.0)
				pass = false;
		}
	}
	printf("targets (ellipsoid+align: systematic p95 <= 0.3 deg, max <= 0.5 deg; fit <= 20 ms): %s\n",
	       pass ? "MET" : "NOT MET");
	return pass ? 0 : 1;
}
