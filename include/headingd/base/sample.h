/* sample: one synchronised reading of both sensors, in SI units, sensor frame.
 *
 * Units: accel in m/s^2 of specific force (+9.81 on the up axis at rest), mag in
 * microtesla, time in seconds. Raw counts are kept for probe output and debugging. */
#ifndef HEADINGD_SAMPLE_H
#define HEADINGD_SAMPLE_H

#include <stdbool.h>
#include <stdint.h>

/* Bits of sample.saturated: which axes clipped (never pass those on as a reading). */
enum sample_saturation {
	SAMPLE_SAT_ACCEL_X = 1u << 0,
	SAMPLE_SAT_ACCEL_Y = 1u << 1,
	SAMPLE_SAT_ACCEL_Z = 1u << 2,
	SAMPLE_SAT_MAG_X = 1u << 3,
	SAMPLE_SAT_MAG_Y = 1u << 4,
	SAMPLE_SAT_MAG_Z = 1u << 5,
};
#define SAMPLE_SAT_ACCEL_ANY (SAMPLE_SAT_ACCEL_X | SAMPLE_SAT_ACCEL_Y | SAMPLE_SAT_ACCEL_Z)
#define SAMPLE_SAT_MAG_ANY (SAMPLE_SAT_MAG_X | SAMPLE_SAT_MAG_Y | SAMPLE_SAT_MAG_Z)

struct sample {
	double t_s;              /* monotonic time of the read (or the file's t column) */
	double accel_mps2[3];    /* x, y, z */
	double mag_ut[3];        /* x, y, z */
	int16_t accel_raw[3];    /* right-justified counts as the part reports them */
	int16_t mag_raw[3];      /* x, y, z counts (reordered from the part's output order) */
	bool has_accel;
	bool has_mag;
	bool has_temperature;
	double temperature_c;    /* valid when has_temperature */
	unsigned saturated;      /* enum sample_saturation bits */
};

/* The simulator's ground truth for one sample (raw CSV columns true_heading_mag, true_pitch,
 * true_roll; the socket's RAW objects), degrees. */
struct raw_truth {
	double heading_mag_deg, pitch_deg, roll_deg;
};

#endif
