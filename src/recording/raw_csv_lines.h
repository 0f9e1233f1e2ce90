/* raw_csv_lines: what each line of a raw-sample CSV (raw_csv.h) is, in file order: blank or a
 * comment (nothing), the header (the first other line), or a data row. Shared by the
 * whole-text parser (raw_csv_file.c) and the streaming reader (raw_csv_reader.c), so that a
 * line means the same to both. */
#ifndef HEADINGD_RAW_CSV_LINES_H
#define HEADINGD_RAW_CSV_LINES_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"
#include "raw_csv_header.h"

/* What the line-by-line parse knows: the header, and the rows so far. Zero-initialised with
 * name set (for messages) is ready. */
struct raw_csv_lines {
	const char *name;
	struct raw_csv_header h;
	bool have_header;
	struct raw_csv_columns columns;
	struct raw_csv_counts counts;
};

/* One line (without its terminator): 0 when it carries no row (comment, blank, the header),
 * 1 with the row in *row (row NULL: only checked and counted), or a negative errno with err
 * naming the line. */
int raw_csv_lines_consume(struct raw_csv_lines *st, const char *line, size_t n, unsigned long lineno,
			  struct raw_row *row, struct error_info *err);
/* The error for a text that ended before its header: -EINVAL, err naming name. */
int raw_csv_lines_header_missing(const char *name, struct error_info *err);
/* Bytes of a UTF-8 byte-order mark at the start of text (0 or 3), to be passed over. */
size_t raw_csv_lines_bom_length(const char *text, size_t len);

#endif
