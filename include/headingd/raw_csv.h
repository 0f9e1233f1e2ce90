/* raw_csv: the raw-sample recording format shared by `record`, `fit` and `replay`.
 *
 * `#` lines are comments; the first other line is a header naming columns. Known columns:
 * t (s), ax, ay, az (m/s^2, specific force), mx, my, mz (uT); optional ground truth from the
 * simulator: true_heading_mag, true_pitch, true_roll (deg). Unknown columns are ignored.
 * A bad line is an error naming its line number. Pure parsing over a string is available
 * for fuzzing; the file reader is a thin shell over it. */
#ifndef HEADINGD_RAW_CSV_H
#define HEADINGD_RAW_CSV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "headingd/error_info.h"
#include "headingd/sample.h"

struct raw_truth {
	double heading_mag_deg, pitch_deg, roll_deg;
};

struct raw_recording {
	struct sample *samples;     /* count entries; has_accel/has_mag per the columns present */
	size_t count;
	bool has_time, has_accel, has_mag;
	bool has_truth;
	struct raw_truth *truth;    /* count entries when has_truth, else NULL */
};

/* Parse a whole CSV text (len bytes, need not be NUL-terminated). name is used in messages.
 * Returns 0 or -EINVAL with err naming name:line and what was wrong. Rows without a t column
 * get t = row index / 100 (and has_time false). */
int raw_csv_parse(const char *text, size_t len, const char *name, struct raw_recording *out,
		  struct error_info *err);
int raw_csv_read_file(const char *path, struct raw_recording *out, struct error_info *err);
void raw_recording_free(struct raw_recording *rec);

/* Writer: header line (with truth columns when with_truth), then one row per sample. */
int raw_csv_write_header(FILE *out, bool with_truth);
int raw_csv_write_row(FILE *out, const struct sample *s, const struct raw_truth *truth);

#endif
