/* raw_csv_row: one data line of a raw-sample CSV (raw_csv.h) read against its header: the
 * sample, truth, odometry and disruptor lines, every field checked. */
#ifndef HEADINGD_RAW_CSV_ROW_H
#define HEADINGD_RAW_CSV_ROW_H

#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"
#include "raw_csv_header.h"

/* Read data line [line, line + n) (name and lineno for messages) into *row, or with row NULL
 * only check it (numbers are checked, not converted), and count it in *counts (a row
 * without a t column gets t = counts->rows / 100). 0, or -EINVAL with err naming
 * name:lineno and the field. */
int raw_csv_row_read(const char *line, size_t n, const char *name, unsigned long lineno,
		     const struct raw_csv_header *h, const struct raw_csv_columns *columns,
		     struct raw_csv_counts *counts, struct raw_row *row, struct error_info *err);

#endif
