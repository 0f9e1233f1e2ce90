/* raw_csv_write: the raw-sample CSV (raw_csv.h) as `record` writes it. */
#ifndef HEADINGD_RAW_CSV_WRITE_H
#define HEADINGD_RAW_CSV_WRITE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "headingd/base/sample.h"
#include "headingd/recording/raw_csv.h"

/* Writer: header line (t,ax,ay,az,mx,my,mz plus the truth columns when with_truth), then one
 * row per sample (all seven values; pass truth non-NULL exactly when the header had truth).
 * Return 0 or -EIO. */
int raw_csv_write_header(FILE *out, bool with_truth);
int raw_csv_write_row(FILE *out, const struct sample *s, const struct raw_truth *truth);
/* The same with disruptor_NAME columns after them, one per name (count at most
 * RAW_CSV_DISRUPTORS_MAX), and on each row the lines (bit i = names[i] active) as 0/1. */
int raw_csv_write_header_lines(FILE *out, bool with_truth, const char *const *names, size_t count);
int raw_csv_write_row_lines(FILE *out, const struct sample *s, const struct raw_truth *truth, unsigned lines,
			    size_t count);

#endif
