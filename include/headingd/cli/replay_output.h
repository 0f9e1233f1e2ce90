/* replay_output: one `headingd replay` result as a line of text, JSON (the default) or CSV.
 *
 * The fields, in this order: t, heading_mag, heading_true, heading_grid, declination,
 * convergence, pitch, roll, field, dip, valid, reject, age, declination_flagged, and
 * true_heading_mag, true_pitch, true_roll when the recording has ground truth.
 * Numbers are fixed-point with a stated number of decimals, rounded as printf("%.*f"):
 *   t and age (s): 6 decimals (1 us, the resolution of the recordings' times);
 *   angles (deg) and field (uT): 9 decimals, so the text agrees with the doubles of the LCM
 *   log `replay --output` writes (heading_t) to 1e-9.
 * A value that does not exist (NaN) is null in JSON and an empty cell in CSV; valid and
 * declination_flagged are true/false; reject is an array of gate names in JSON and the names
 * joined by '|' (empty when none) in CSV. Pure: formats into the caller's buffer, allocates
 * nothing. */
#ifndef HEADINGD_CLI_REPLAY_OUTPUT_H
#define HEADINGD_CLI_REPLAY_OUTPUT_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/number_format.h"
#include "headingd/base/sample.h"
#include "headingd/engine/heading.h"

enum replay_format {
	REPLAY_FORMAT_JSON,
	REPLAY_FORMAT_CSV,
};

#define REPLAY_OUTPUT_TIME_DECIMALS 6
#define REPLAY_OUTPUT_ANGLE_DECIMALS 9
#define REPLAY_OUTPUT_FIELD_DECIMALS 9

/* Room for any line (17 numbers at their widest, the keys and every gate name), with the
 * newline and the NUL. */
#define REPLAY_OUTPUT_LINE_MAX (17 * NUMBER_FORMAT_FIXED_SIZE + 1024)

/* "json" or "csv" into *out: 0, or -EINVAL for another name. */
int replay_format_parse(const char *name, enum replay_format *out);

/* The CSV header line (with its newline) into buf (REPLAY_OUTPUT_LINE_MAX bytes); JSON has
 * none (""). Returns the length. */
size_t replay_output_header(enum replay_format format, bool with_truth, char *buf);

/* One result (truth NULL when the recording has none) as a line ending in '\n' into buf
 * (REPLAY_OUTPUT_LINE_MAX bytes). Returns the length. */
size_t replay_output_line(enum replay_format format, const struct heading_output *out,
			  const struct raw_truth *truth, char *buf);

#endif
