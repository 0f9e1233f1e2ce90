/* gate_noise: the noise this sensor shows at this site, learnt online, so that the gates
 * fire on deviations the noise cannot explain and not on the noise itself.
 *
 * The noise is the scatter from one fresh magnetometer reading to the next of |m| and of the
 * dip: var(x[k] - x[k-1]) = 2 sigma^2 for white noise, while what moves them slowly (a
 * manoeuvre tilting the apparent vertical at 0.5 Hz, a robot driving into a building's field)
 * hardly shows from one sample to the next. So a disturbance that lasts does not teach the
 * gates to tolerate it (a scatter about the slow averages did: it took a 2 m/s^2 manoeuvre
 * for noise and let 88 % of its moved samples through, bench_gates). At datasheet noise
 * (0.3 uT) |m| scatters by 0.6 % of a 51 uT field but 1.2 % of a 25 uT one, twice that on
 * a noisier board; a fixed 4 % / 2 deg fires on noise alone at 25 uT (issue 12).
 * A reading the driver repeats (the magnetometer's ODR below the poll rate) is not fresh and
 * is skipped: its difference of 0 is no measurement of the noise.
 *
 * The heading noise follows from the dip noise: noise across the field moves the dip by
 * sigma/|B| and the heading by sigma/H = sigma/(|B| cos I); tilt noise moves the dip by
 * itself and the heading by tan(I) times itself. So sigma_heading <= sigma_dip / cos(I),
 * which the rate gate's allowance uses.
 *
 * Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_GATE_NOISE_H
#define HEADINGD_GATE_NOISE_H

#include <stdbool.h>

/* The estimate is used after this much data; before it the gates use their configured
 * tolerances alone. */
#define GATE_NOISE_WARMUP_S 1.0
/* ... or this many pairs of fresh readings, whichever comes first */
#define GATE_NOISE_WARMUP_PAIRS 25

struct gate_noise {
	bool have;
	double var_field_ut2;    /* half the mean square of |m|'s change between fresh readings */
	double var_dip_deg2;     /* the same of the dip */
	double weight_s;         /* data so far, capped at the time constant */
	unsigned long pairs;     /* pairs of fresh readings so far */
	double last_t_s;
	bool have_previous;      /* the last fresh reading, when it was usable */
	double previous_field_ut, previous_dip_deg;
};

void gate_noise_reset(struct gate_noise *n);

/* One fresh magnetometer reading: its |m| and dip, and whether it is usable (trusted: no gate
 * fired, no hold-off). A pair of consecutive usable readings less than 0.1 s apart adds its
 * difference to an exponential mean square with time constant time_constant_s (a cumulative
 * one until that much data). Non-finite values count as unusable. */
void gate_noise_update(struct gate_noise *n, double time_constant_s, double t_s, double field_ut, double dip_deg,
		       bool usable);

/* Whether the estimate is ready (GATE_NOISE_WARMUP_S of data); the 1-sigma values. */
bool gate_noise_sigma(const struct gate_noise *n, double *field_sigma_ut, double *dip_sigma_deg);

/* Whether the estimate is ready from GATE_NOISE_WARMUP_PAIRS pairs but not yet from
 * GATE_NOISE_WARMUP_S of data. */
bool gate_noise_provisional(const struct gate_noise *n);

/* Near the poles the horizontal field, and with it the heading, is lost anyway: wherever a
 * heading effect divides by cos(inclination), the gates take the inclination no steeper. */
#define GATE_NOISE_MAX_INCLINATION_DEG 80.0

/* sigma_dip / cos(inclination), the inclination taken no steeper than 80 deg (near the
 * poles the horizontal field, and with it the heading, is lost anyway). NaN in, NaN out. */
double gate_noise_heading_sigma_deg(double dip_sigma_deg, double inclination_deg);

#endif
