/* raw_csv: the raw-sample recording format shared by `record`, `fit` and `replay`.
 *
 * `#` lines are comments; the first other line is a header naming columns. Known columns:
 * t (s), ax, ay, az (m/s^2, specific force), mx, my, mz (uT); optional ground truth from the
 * simulator: true_heading_mag, true_pitch, true_roll (deg); optional odometry (motion.h):
 * speed_mps, yaw_rate_dps (a report on the rows where speed_mps is a number; `replay` hands
 * it to the engine before that row's sample); optional [disruptors] lines: a column
 * disruptor_NAME per line (at most RAW_CSV_DISRUPTORS_MAX, in header order), 1 on the rows where
 * the line was active and 0 where not (nothing else), which `replay` hands to the engine as the
 * daemon does with its GPIO lines (engine/disruptor_model.h: the fields are learnt offline).
 * Unknown columns are ignored.
 * Any of the column groups may be absent (mag-only files have just mx,my,mz), but a group is
 * all three columns or none, and a file needs accel or mag. Blank lines are skipped, CRLF line
 * ends are accepted, fields may be padded with spaces. Ground-truth and odometry fields may be
 * empty or "nan" (unknown). A sensor read slower than the rest leaves its three cells empty on
 * rows without a reading: that row's sample has has_mag (or has_accel) false and is counted
 * in rows_without_mag (_accel); one or two empty cells of a group are an error. Every other
 * known field must be a finite number. A bad line is an error
 * "FILE:LINE: what is wrong" (e.g. "run.csv:7: column mx: 'abc' is not a number").
 * Pure parsing over a string is available for fuzzing; the file reader is a thin shell over it.
 * Memory grows geometrically and is bounded by the limits below. The streaming reader
 * (raw_csv_reader_*) gives the same rows one at a time from a fixed buffer, for files of any
 * length; both share the per-line parsing, so a line means the same to each. */
#ifndef HEADINGD_RAW_CSV_H
#define HEADINGD_RAW_CSV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"

/* Bounds: at 100 Hz, 10 million rows are ~28 hours of recording (~1 GB of samples). */
#define RAW_CSV_MAX_ROWS 10000000
#define RAW_CSV_MAX_FILE_BYTES (1024ul * 1024ul * 1024ul)
#define RAW_CSV_DISRUPTORS_MAX 8
#define RAW_CSV_DISRUPTOR_NAME_MAX 64
#define RAW_CSV_DISRUPTOR_PREFIX "disruptor_"

struct raw_motion {
	double speed_mps, yaw_rate_dps;  /* NaN speed: no report on this row */
};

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

/* The column groups a header names. */
struct raw_csv_columns {
	bool has_time, has_accel, has_mag;
	bool has_truth;   /* any of true_heading_mag, true_pitch, true_roll */
	bool has_motion;  /* a speed_mps column */
	size_t disruptor_count;   /* disruptor_NAME columns, in header order */
	char disruptor_names[RAW_CSV_DISRUPTORS_MAX][RAW_CSV_DISRUPTOR_NAME_MAX];  /* NAME */
};

/* Rows read so far, and those lacking a reading (their group's cells empty). */
struct raw_csv_counts {
	size_t rows;
	size_t rows_without_accel, rows_without_mag;
	size_t rows_incomplete;   /* lacking either */
};

/* One data row: the sample, and the truth and odometry (NaN when the columns are absent
 * or the cells empty), and the disruptor lines (bit i = the i-th disruptor column is 1).
 * The whole-text parser (raw_csv_parse) checks the disruptor cells but keeps no lines:
 * only the streaming reader's rows carry them. */
struct raw_row {
	struct sample sample;
	struct raw_truth truth;
	struct raw_motion motion;
	unsigned disruptors;
};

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
