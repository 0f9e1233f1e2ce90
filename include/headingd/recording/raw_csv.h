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
 *
 * This header is the format's types; the code is in files named for their part:
 *   raw_csv_file.h    a whole text or file parsed into a struct raw_recording (pure parsing
 *                     over a string, for fuzzing; the file reader is a thin shell over it)
 *   raw_csv_reader.h  the same rows one at a time from a fixed buffer, for files of any length
 *   raw_csv_write.h   the header line and the rows, as `record` writes them
 * Both readers share the per-line parsing (src/recording/raw_csv_lines.c: the header,
 * raw_csv_header.c, then the rows, raw_csv_row.c), so a line means the same to each. */
#ifndef HEADINGD_RAW_CSV_H
#define HEADINGD_RAW_CSV_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/sample.h"

#define RAW_CSV_DISRUPTORS_MAX 8
#define RAW_CSV_DISRUPTOR_NAME_MAX 64
#define RAW_CSV_DISRUPTOR_PREFIX "disruptor_"

struct raw_motion {
	double speed_mps, yaw_rate_dps;  /* NaN speed: no report on this row */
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

#endif
