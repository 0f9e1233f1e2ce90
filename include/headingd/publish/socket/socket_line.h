/* socket_line: the HEADING and RAW lines the daemon sends every sample, once per sample for
 * all watchers and polls: written straight into a buffer allocated on the first call and
 * reused (no jansson, no printf of doubles, no allocation per sample).
 *
 * The members, their order and meaning are socket_protocol_build_heading's and _build_raw's
 * (socket_protocol.h); the reals are fixed-point, times (t, age) to 6 decimals (1 us), the
 * rest (angles, field, RAW's accel, mag, temp and truth) to 9 (number_format_fixed, rounded
 * as printf rounds), non-finite ones null; utime, reject_mask and saturated integers. The
 * HEADING and the RAW of one sample carry the same "t" text, so a client can pair them by
 * it. Pure: no I/O, no globals. */
#ifndef HEADINGD_SOCKET_LINE_H
#define HEADINGD_SOCKET_LINE_H

#include <stddef.h>
#include <stdint.h>

#include "headingd/base/sample.h"
#include "headingd/engine/heading.h"

struct socket_line {
	char *text;              /* the line with its '\n', NUL-terminated */
	size_t len, cap;
};

/* Zero-initialised is ready. Return 0 with line->text/len set, or -ENOMEM. */
int socket_line_heading_format(struct socket_line *line, const struct heading_output *h, int64_t utime_us);
/* line_names/line_count: the configured [disruptors] lines (plain identifiers), whose states
 * (bit i of lines) the RAW line carries as "disruptors" (none when line_count is 0). */
int socket_line_raw_format(struct socket_line *line, const struct sample *s, const struct raw_truth *truth,
			   const char *const *line_names, size_t line_count, unsigned lines);
void socket_line_free(struct socket_line *line);

#endif
