/* raw_csv_reader: the raw-sample CSV (raw_csv.h) read a row at a time, for files of any
 * length (`replay`, `fit` over a long recording). The rows and messages are raw_csv_parse's
 * (raw_csv_file.h): both share the per-line parsing. */
#ifndef HEADINGD_RAW_CSV_READER_H
#define HEADINGD_RAW_CSV_READER_H

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"

/* Streaming: memory is RAW_CSV_STREAM_BUFFER whatever the file's length; a line longer than
 * that is an error. */
#define RAW_CSV_STREAM_BUFFER (1 << 20)
struct raw_csv_reader;

/* Open path and read through its header (comments before it skipped). 0 with *out set, or a
 * negative errno with err naming the cause (as raw_csv_parse's messages). */
int raw_csv_reader_open(const char *path, struct raw_csv_reader **out, struct error_info *err);
const struct raw_csv_columns *raw_csv_reader_columns(const struct raw_csv_reader *r);
/* The next data row: 1 with *row filled, 0 at the end of the file, or a negative errno with
 * err naming FILE:LINE. */
int raw_csv_reader_next(struct raw_csv_reader *r, struct raw_row *row, struct error_info *err);
/* Read the rest of the file checking every line as next() would, without building rows
 * (cheaper: numbers are checked, not converted): 0 when all are good, or next()'s error. */
int raw_csv_reader_check(struct raw_csv_reader *r, struct error_info *err);
const struct raw_csv_counts *raw_csv_reader_counts(const struct raw_csv_reader *r);
void raw_csv_reader_close(struct raw_csv_reader *r);

#endif
