/* bench_gates: how well the gates separate disturbed from clean samples on simulated
 * drive data (a table, not a test).
 *
 * For each scenario the simulator runs twice with the same seed: once with the
 * disturbance (disruptor pulses, linear acceleration, vibration) and once without. The
 * noise is keyed by seed and time, so both runs see identical noise, and the difference
 * of the two ungated tilt headings (same accel low-pass as the engine) is what the
 * disturbance alone does to the heading. A sample "needs catching" when that exceeds
 * 2 deg; it is "caught" when the engine marks it invalid. False rejections are invalid
 * samples in the clean run. Targets (issue 3): catch >= 99 %, false rejections <= 1 %. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "headingd/heading_engine.h"
#include "headingd/sim_world.h"
#include "headingd/tilt.h"
#include "headingd/vec3.h"

#define BENCH_RATE_HZ 100.0
#define BENCH_DURATION_S 120.0
#define BENCH_THRESHOLD_DEG 2.0

struct scenario {
	const char *name;
	double disruptor_ut[3];
	double disruptor_period_s, disruptor_duty;
	bool flag_disruptor;      /* the daemon knows (GPIO line) */
	double linear_accel_mps2;
	double vibration_mps2;
};

struct result {
	long samples, need, caught, clean_rejected, clean_total, over_rejected, undisturbed;
	double worst_missed_deg;
};

static void sample_from_world(const struct sim_world_state *w, struct sample *s)
{
	memset(s, 0, sizeof(*s));
	s->t_s = w->t_s;
	s->has_accel = s->has_mag = true;
	memcpy(s->accel_mps2, w->accel_mps2, sizeof(s->accel_mps2));
	memcpy(s->mag_ut, w->mag_ut, sizeof(s->mag_ut));
}

static void run(const struct scenario *sc, const struct heading_engine_config *cfg, struct result *r)
{
	struct sim_params dist, clean;
	struct heading_reference ref;
	struct heading_engine e_dist, e_clean;
	struct heading_filter_lowpass lp_dist, lp_clean;
	long n = (long)(BENCH_DURATION_S * BENCH_RATE_HZ);

	memset(r, 0, sizeof(*r));
	sim_params_defaults(&clean);
	clean.motion = SIM_MOTION_DRIVE;
	clean.seed = 7;
	dist = clean;
	memcpy(dist.disruptor_ut, sc->disruptor_ut, sizeof(dist.disruptor_ut));
	dist.disruptor_period_s = sc->disruptor_period_s;
	dist.disruptor_duty = sc->disruptor_duty;
	dist.linear_accel_mps2 = sc->linear_accel_mps2;
	dist.vibration_mps2 = sc->vibration_mps2;

	memset(&ref, 0, sizeof(ref));
	ref.has_location = true;
	ref.total_field_ut = vec3_norm(clean.earth_field_ned_ut);
	ref.inclination_deg = atan2(clean.earth_field_ned_ut[2],
				    hypot(clean.earth_field_ned_ut[0], clean.earth_field_ned_ut[1])) * DEG_PER_RAD;
	heading_engine_init(&e_dist, cfg, NULL, &ref);
	heading_engine_init(&e_clean, cfg, NULL, &ref);
	heading_filter_lowpass_reset(&lp_dist);
	heading_filter_lowpass_reset(&lp_clean);

	for (long i = 0; i < n; i++) {
		double t = i / BENCH_RATE_HZ, a_d[3], a_c[3];
		struct sim_world_state wd, wc;
		struct sample sd, scl;
		struct heading_output od, oc;
		struct tilt_solution td, tc;
		double effect;

		sim_world_at(&dist, t, &wd);
		sim_world_at(&clean, t, &wc);
		sample_from_world(&wd, &sd);
		sample_from_world(&wc, &scl);
		heading_engine_step(&e_dist, &sd, sc->flag_disruptor && wd.disruptor_on, &od);
		heading_engine_step(&e_clean, &scl, false, &oc);

		/* what the disturbance does to the (ungated) heading the engine would compute */
		heading_filter_lowpass_step(&lp_dist, cfg->accel_lowpass_hz, 1.0, t, wd.accel_mps2, a_d);
		heading_filter_lowpass_step(&lp_clean, cfg->accel_lowpass_hz, 1.0, t, wc.accel_mps2, a_c);
		if (tilt_compensate(wd.mag_ut, a_d, &td) != 0 || tilt_compensate(wc.mag_ut, a_c, &tc) != 0)
			continue;
		effect = fabs(angle_diff_deg(td.heading_deg, tc.heading_deg));

		r->samples++;
		r->clean_total++;
		r->clean_rejected += !oc.valid;
		if (effect > BENCH_THRESHOLD_DEG) {
			r->need++;
			if (!od.valid)
				r->caught++;
			else if (effect > r->worst_missed_deg)
				r->worst_missed_deg = effect;
		} else {
			r->undisturbed++;
			r->over_rejected += !od.valid;
		}
	}
}

static void print_row(const char *config, const struct scenario *sc, const struct result *r)
{
	char caught[32];

	if (r->need)
		snprintf(caught, sizeof(caught), "%6.2f %%", 100.0 * (double)r->caught / (double)r->need);
	else
		snprintf(caught, sizeof(caught), "%8s", "-");
	printf("%-9s %-34s %7ld %7ld %s %10.1f %8.2f %% %9.2f %%\n", config, sc->name, r->samples, r->need, caught,
	       r->worst_missed_deg, 100.0 * (double)r->clean_rejected / (double)r->clean_total,
	       r->undisturbed ? 100.0 * (double)r->over_rejected / (double)r->undisturbed : 0.0);
}

int main(void)
{
	static const struct scenario scenarios[] = {
		{"clean drive", {0, 0, 0}, 0, 0, false, 0.0, 0.0},
		{"disruptor 20 uT pulses, flagged", {12.0, -14.0, 8.0}, 5.0, 0.2, true, 0.0, 0.0},
		{"disruptor 20 uT pulses, unflagged", {12.0, -14.0, 8.0}, 5.0, 0.2, false, 0.0, 0.0},
		{"disruptor 5 uT pulses, unflagged", {3.0, -3.5, 2.0}, 5.0, 0.2, false, 0.0, 0.0},
		{"linear accel 0.5 m/s^2 (0.5 Hz)", {0, 0, 0}, 0, 0, false, 0.5, 0.0},
		{"linear accel 2 m/s^2 (0.5 Hz)", {0, 0, 0}, 0, 0, false, 2.0, 0.0},
		{"vibration 2 m/s^2 (25 Hz)", {0, 0, 0}, 0, 0, false, 0.0, 2.0},
		{"mixed: flagged pulses + 2 m/s^2 + vib", {12.0, -14.0, 8.0}, 5.0, 0.2, true, 2.0, 1.0},
	};
	struct heading_engine_config def, tight;

	heading_engine_config_defaults(&def);
	tight = def;
	/* a ground robot: |a| noise after the low-pass is ~0.01 m/s^2, so 0.1 is still 10 sigma */
	tight.gates.gravity_tolerance_mps2 = 0.1;
	tight.gates.field_tolerance_pct = 5.0;
	tight.gates.dip_tolerance_deg = 2.0;

	printf("bench_gates: simulated drive, %.0f s at %.0f Hz, noise 0.3 uT / 0.02 m/s^2, threshold %.1f deg\n",
	       BENCH_DURATION_S, BENCH_RATE_HZ, BENCH_THRESHOLD_DEG);
	printf("default = field 15 %%, dip 5 deg, gravity 0.6 m/s^2; tight = field 5 %%, dip 2 deg, gravity 0.1 m/s^2\n");
	printf("targets: caught >= 99 %% of samples moved > 2 deg, false rejections (clean twin run) <= 1 %%\n\n");
	printf("%-9s %-34s %7s %7s %8s %10s %10s %11s\n", "config", "scenario", "samples", ">2deg", "caught",
	       "worst miss", "false rej", "over-rej");
	for (int c = 0; c < 2; c++)
		for (unsigned i = 0; i < sizeof(scenarios) / sizeof(scenarios[0]); i++) {
			struct result r;

			run(&scenarios[i], c ? &tight : &def, &r);
			print_row(c ? "tight" : "default", &scenarios[i], &r);
		}
	printf("\nover-rej: disturbed-run samples rejected although the disturbance moved them <= 2 deg "
	       "(includes the hold-off after each event).\n");
	return 0;
}
