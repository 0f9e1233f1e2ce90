/* raw_csv_file: a whole raw-sample CSV (raw_csv.h) parsed into memory, for `fit`, the
 * benches and the tests.
 *
 * The parser is a pure function over a string, so it can be fuzzed and tested without
 * files; the file reader only slurps the file and calls it. Memory grows geometrically
 * (amortised O(1) per row) and is bounded by the limits below, so a runaway input fails
 * with a clear message instead of exhausting the machine. For files of any length the
 * streaming reader (raw_csv_reader.h) gives the same rows one at a time. */
#ifndef HEADINGD_RAW_CSV_FILE_H
#define HEADINGD_RAW_CSV_FILE_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"
#include "headingd/recording/raw_csv.h"

/* Bounds: at 100 Hz, 10 million rows are ~28 hours of recording (~1 GB of samples). */
#define RAW_CSV_MAX_ROWS 10000000
#define RAW_CSV_MAX_FILE_BYTES (1024ul * 1024ul * 1024ul)

struct raw_recording {
	struct sample *samples;     /* count entries; has_accel/has_mag per the columns present */
	size_t count;
	bool has_time, has_accel, has_mag;  /* the column groups in the header */
	size_t rows_without_accel;  /* rows whose ax,ay,az cells are all empty (no reading) */
	size_t rows_without_mag;    /* rows whose mx,my,mz cells are all empty */
	bool has_truth;
	struct raw_truth *truth;    /* count entries when has_truth, else NULL */
	bool has_motion;            /* a speed_mps column */
	struct raw_motion *motion;  /* count entries when has_motion, else NULL */
};


/* Parse a whole CSV text (len bytes, need not be NUL-terminated). name is used in messages.
 * Returns 0 or -EINVAL with err naming name:line and what was wrong. Rows without a t column
 * get t = row index / 100 (and has_time false). */
int raw_csv_parse(const char *text, size_t len, const char *name, struct raw_recording *out,
		  struct error_info *err);
/* Read and parse a file of at most RAW_CSV_MAX_FILE_BYTES (exactly that is allowed): a
 * regular file larger than that is refused (-EFBIG) from its size, before it is read. */
int raw_csv_read_file(const char *path, struct raw_recording *out, struct error_info *err);
/* The same with another bound (tests: the boundary without a 1 GiB file). */
int raw_csv_read_file_max(const char *path, size_t max_bytes, struct raw_recording *out, struct error_info *err);
void raw_recording_free(struct raw_recording *rec);
/* Rows lacking a reading of a sensor whose columns the file has (either or both). */
size_t raw_recording_rows_incomplete(const struct raw_recording *rec);

#endif
