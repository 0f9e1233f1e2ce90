/* bench_disruptors: a flagged motor learnt and subtracted instead of held (issue 15 items
 * 4c and 4d; a table, not a test).
 *
 * The drive of tests/unit/disruptor_drive.h (register-level simulator through the driver, a
 * motor adding 8 uT while on 30 % of the time, its [disruptors] line read at the poll) at
 * three sites, both parts, datasheet noise and twice that, at 50 / 100 / 400 Hz:
 *
 *   before   [disruptors] learn = off: the line holds the heading (as before issue 15)
 *   learnt   learn = on: when the model was learnt (s of driving), its worst-direction
 *            1-sigma (uT), the error of the learnt field (uT); from 60 s on: valid share of all samples and of those with the
 *            line on, the RMS error against the truth with the line on and off, and how many
 *            valid samples were more than 2 deg off (line on)
 *   second   from 100 s a second motor (6 uT across the first) on the same line: starting with
 *            a switch-on ("edge") or in the middle of an on period ("mid"): seconds from the
 *            change to the first held sample and to the model's drop, and the valid samples
 *            published more than 2 deg off in between
 *
 * --iron: the board has hard and soft iron (bench_availability's) and the engine its exact
 * calibration, so the motor's field is seen through the soft-iron correction.
 *
 * usage: bench_disruptors [--rate HZ] [--site 51|42|25] [--part dlhc|agr] [--noise 1|2] [--iron] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_sites.h"
#include "../../tests/unit/disruptor_drive.h"


static const double second_ut[3] = { -3.0, -2.2, 4.7 };  /* 6 uT, about 90 deg from the first */

static double pct(long a, long b)
{
	return b ? 100.0 * (double)a / (double)b : NAN;
}

int main(int argc, char **argv)
{
	static const double rates[] = { 50.0, 100.0, 400.0 };
	double only_rate = 0.0, only_noise = 0.0;
	bool iron = false;
	const char *only_site = NULL, *only_part = NULL;

	for (int i = 1; i < argc; i += 2) {
		if (!strcmp(argv[i], "--iron")) {
			iron = true;
			i--;
		} else if (i + 1 == argc) {
			fprintf(stderr, "bench_disruptors: %s needs a value\n", argv[i]);
			return 2;
		} else if (!strcmp(argv[i], "--rate"))
			only_rate = atof(argv[i + 1]);
		else if (!strcmp(argv[i], "--site"))
			only_site = argv[i + 1];
		else if (!strcmp(argv[i], "--part"))
			only_part = argv[i + 1];
		else if (!strcmp(argv[i], "--noise"))
			only_noise = atof(argv[i + 1]);
		else {
			fprintf(stderr, "usage: bench_disruptors [--rate HZ] [--site 51|42|25] [--part dlhc|agr] "
					"[--noise 1|2] [--iron]\n");
			return 2;
		}
	}
	printf("%-7s %-4s %-5s %4s | %7s | %7s %6s %6s | %7s %7s %6s %6s %11s | %11s %11s %4s | %11s %11s %4s\n",
	       "site", "part", "noise", "Hz", "before", "learnt", "sigma", "d err", "valid", "on val", "rmsOn",
	       "rmsOff", ">2 on/off", "edge hold", "edge drop", "bad", "mid hold", "mid drop", "bad");
	for (size_t si = 0; si < BENCH_FIELD_SITE_COUNT; si++) {
		if (only_site && strncmp(bench_field_sites[si].name, only_site, strlen(only_site)))
			continue;
		for (int part = 0; part < 2; part++) {
			if (only_part && strcmp(only_part, part ? "agr" : "dlhc"))
				continue;
			for (double noise = 1.0; noise <= 2.0; noise += 1.0) {
				if (only_noise > 0.0 && noise != only_noise)
					continue;
				for (size_t ri = 0; ri < sizeof(rates) / sizeof(rates[0]); ri++) {
					struct disruptor_drive_cell c = { bench_field_sites[si].field_ut, bench_field_sites[si].inclination_deg,
									  part ? SIM_PART_LSM303AGR : SIM_PART_LSM303DLHC,
									  noise, rates[ri], iron };
					struct disruptor_drive_plan plan = { false, 120.0, 60.0, -1.0, { 0, 0, 0 }, 5 };
					struct disruptor_drive_result before, after, edge, mid;
					double derr[3];

					if (only_rate > 0.0 && rates[ri] != only_rate)
						continue;
					if (disruptor_drive_run(&c, &plan, &before) < 0)
						return 1;
					plan.learn = true;
					disruptor_drive_run(&c, &plan, &after);
					plan.duration_s = 110.0;
					plan.change_at_s = 100.0;
					memcpy(plan.second_ut, second_ut, sizeof(second_ut));
					disruptor_drive_run(&c, &plan, &edge);
					plan.change_at_s = 100.75;
					disruptor_drive_run(&c, &plan, &mid);
					/* the field the engine sees: through the calibration's W = S^-1 */
					double expected[3], w[3][3];

					memcpy(expected, DISRUPTOR_DRIVE_MOTOR_UT, sizeof(expected));
					if (iron && mat3_invert(DISRUPTOR_DRIVE_SOFT, w) == 0)
						mat3_mul_vec(w, DISRUPTOR_DRIVE_MOTOR_UT, expected);
					vec3_sub(after.learnt_field_ut, expected, derr);
					printf("%-7s %-4s %4.1fx %4.0f | %6.1f%% | %6.1fs %6.3f %6.3f | %6.2f%% %6.2f%% %6.2f %6.2f "
					       "%5.1f/%4.1f%% | %10.2fs %10.2fs %4ld | %10.2fs %10.2fs %4ld\n",
					       bench_field_sites[si].name, part ? "AGR" : "DLHC", noise, rates[ri],
					       pct(before.valid, before.counted), after.learnt_at_s, after.learnt_sigma_ut,
					       vec3_norm(derr), pct(after.valid, after.counted),
					       pct(after.on_valid, after.on_counted), after.rms_on_deg, after.rms_off_deg,
					       pct(after.on_wrong, after.on_valid), pct(after.off_wrong, after.valid - after.on_valid), edge.held_at_s - 100.0, edge.dropped_at_s - 100.0,
					       edge.changed_valid_wrong, mid.held_at_s - 100.75, mid.dropped_at_s - 100.75,
					       mid.changed_valid_wrong);
				}
			}
		}
	}
	return 0;
}
