/* raw_csv_header: the header line of a raw-sample CSV (raw_csv.h), the first line that is
 * neither blank nor a comment: which file column holds which known column, and the column
 * groups it names. */
#ifndef HEADINGD_RAW_CSV_HEADER_H
#define HEADINGD_RAW_CSV_HEADER_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"

/* Indices of the columns the format knows; everything else in a header is ignored. */
enum raw_column {
	COL_T,
	COL_AX, COL_AY, COL_AZ,
	COL_MX, COL_MY, COL_MZ,
	COL_TRUE_HEADING, COL_TRUE_PITCH, COL_TRUE_ROLL,
	COL_SPEED, COL_YAW_RATE,
	COL_KNOWN_COUNT,
	COL_IGNORED = -1,
	COL_DISRUPTOR_FIRST = 1000,   /* + k: the k-th disruptor_NAME column */
};

/* Columns in a header beyond this are refused: no real recording is that wide, and it
 * bounds the per-row column map. */
#define RAW_CSV_MAX_COLUMNS 64

struct raw_csv_header {
	int map[RAW_CSV_MAX_COLUMNS];   /* file column -> enum raw_column or COL_IGNORED */
	size_t columns;
	bool present[COL_KNOWN_COUNT];
};

/* The name of known column col ("t", "ax", ...), as the header writes it. */
const char *raw_csv_column_name(int col);
/* Read header line [s, s + n) (name and lineno for messages) into *h and the column groups
 * into *out. 0, or -EINVAL with err naming name:lineno and what is wrong. */
int raw_csv_header_parse(const char *s, size_t n, const char *name, unsigned long lineno,
			 struct raw_csv_header *h, struct raw_csv_columns *out, struct error_info *err);

#endif
