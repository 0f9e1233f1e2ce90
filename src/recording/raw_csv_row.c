/* raw_csv_row: one data line (raw_csv_row.h). */
#include "raw_csv_row.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/number_parse.h"
#include "raw_csv_field.h"

/* Longest numeric field accepted (a double printed with %.17g is ~24 characters). */
#define RAW_CSV_MAX_FIELD 63

/* Parse one numeric field. Ground-truth and odometry columns may be empty or "nan" (unknown
 * truth, no report on this row). Sensor columns may be empty (NaN here; the row's group is
 * judged whole in sensor_group_present); t must be a finite number. */
static int parse_number(const char *field, size_t flen, int col, const char *name, unsigned long lineno,
			bool convert, double *value, struct error_info *err)
{
	char buf[RAW_CSV_MAX_FIELD + 1];
	bool truth = col >= COL_TRUE_HEADING;
	bool sensor = (col >= COL_AX && col <= COL_AZ) || (col >= COL_MX && col <= COL_MZ);

	if (flen == 0) {
		if (truth || sensor) {
			*value = NAN;
			return 0;
		}
		return error_info_set(err, -EINVAL, "%s:%lu: column %s is empty; every row needs a number there",
				      name, lineno, raw_csv_column_name(col));
	}
	if (flen > RAW_CSV_MAX_FIELD)
		return error_info_set(err, -EINVAL, "%s:%lu: column %s: '%.20s...' is not a number (too long)",
				      name, lineno, raw_csv_column_name(col), field);
	/* the recorder's plain decimals convert exactly without strtod (most of the parse time);
	 * a checking pass (convert false) needs only "a number here", not its value */
	if (number_parse_fast(field, flen, convert ? value : NULL)) {
		if (!convert)
			*value = 0.0;
		return 0;
	}
	memcpy(buf, field, flen);
	buf[flen] = '\0';
	char *end = NULL;
	errno = 0;
	double v = strtod(buf, &end);
	if (end == buf || *end != '\0')
		return error_info_set(err, -EINVAL, "%s:%lu: column %s: '%s' is not a number",
				      name, lineno, raw_csv_column_name(col), buf);
	if (!isfinite(v) || errno == ERANGE) {
		if (truth && isnan(v)) {
			*value = NAN;
			return 0;
		}
		if (!(errno == ERANGE && isfinite(v) && fabs(v) < 1.0)) /* underflow to ~0 is harmless */
			return error_info_set(err, -EINVAL, "%s:%lu: column %s: '%s' is not a finite number",
					      name, lineno, raw_csv_column_name(col), buf);
	}
	*value = v;
	return 0;
}

/* A disruptor cell: 1 (the line was active) or 0. */
static int parse_line_state(const char *field, size_t flen, int k, const struct raw_csv_columns *cols,
			    const char *name, unsigned long lineno, unsigned *lines, struct error_info *err)
{
	if (flen == 1 && (field[0] == '0' || field[0] == '1')) {
		if (field[0] == '1')
			*lines |= 1u << k;
		return 0;
	}
	return error_info_set(err, -EINVAL, "%s:%lu: column %s%s: '%.*s' is not 0 or 1 (the line inactive or "
			      "active)", name, lineno, RAW_CSV_DISRUPTOR_PREFIX, cols->disruptor_names[k],
			      (int)(flen > 20 ? 20 : flen), field);
}

/* Columns whose every plain decimal is a good value (parse_number takes it as is). */
static bool column_plain_number(int col)
{
	switch (col) {
	case COL_T: case COL_AX: case COL_AY: case COL_AZ: case COL_MX: case COL_MY: case COL_MZ:
	case COL_TRUE_HEADING: case COL_TRUE_PITCH: case COL_TRUE_ROLL: case COL_SPEED: case COL_YAW_RATE:
		return true;
	default:
		return false;
	}
}

static int parse_row(const char *s, size_t n, const char *name, unsigned long lineno, const struct raw_csv_header *h,
		     const struct raw_csv_columns *cols, bool convert, double values[COL_KNOWN_COUNT],
		     unsigned *lines, struct error_info *err)
{
	const char *field;
	size_t flen;
	bool more = true;
	size_t column = 0;

	for (;;) {
		/* the recorder's fields, a plain decimal right up to the comma, in one scan: what
		 * next_field, trim and parse_number would make of them, without the three passes */
		int col = column < h->columns ? h->map[column] : COL_IGNORED;
		size_t used = more && column_plain_number(col) ? number_parse_prefix(s, n, convert ? &values[col] : NULL)
							       : 0;
		if (used && (used == n || s[used] == ',')) {
			if (!convert)
				values[col] = 0.0;
			column++;
			more = used < n;
			s += used + more;
			n -= used + more;
			continue;
		}
		if (!raw_csv_field_next(&s, &n, &more, &field, &flen))
			break;
		if (column == h->columns)
			return error_info_set(err, -EINVAL,
					      "%s:%lu: more fields than the header's %zu columns; check for a "
					      "stray comma", name, lineno, h->columns);
		col = h->map[column++];
		if (col == COL_IGNORED)
			continue;
		if (col >= COL_DISRUPTOR_FIRST) {
			int rc = parse_line_state(field, flen, col - COL_DISRUPTOR_FIRST, cols, name, lineno, lines, err);
			if (rc < 0)
				return rc;
			continue;
		}
		int rc = parse_number(field, flen, col, name, lineno, convert, &values[col], err);
		if (rc < 0)
			return rc;
	}
	if (column != h->columns)
		return error_info_set(err, -EINVAL,
				      "%s:%lu: %zu fields but the header has %zu columns; the line is "
				      "truncated or malformed", name, lineno, column, h->columns);
	return 0;
}

/* A sensor read slower than the others leaves its cells empty on the rows between its
 * readings: all three empty is "no reading on this row"; one or two empty is a damaged row. */
static int sensor_group_present(const double *v, int first_col, const char *name, unsigned long lineno,
				bool *present, struct error_info *err)
{
	int empty = isnan(v[0]) + isnan(v[1]) + isnan(v[2]), col = first_col;

	*present = empty == 0;
	if (empty == 0 || empty == 3)
		return 0;
	while (!isnan(v[col - first_col]))
		col++;
	return error_info_set(err, -EINVAL, "%s:%lu: column %s is empty while the other %s columns have "
			      "numbers; a row has all three numbers or none (no reading)", name, lineno,
			      raw_csv_column_name(col), first_col == COL_AX ? "accelerometer" : "magnetometer");
}

int raw_csv_row_read(const char *line, size_t n, const char *name, unsigned long lineno,
		     const struct raw_csv_header *h, const struct raw_csv_columns *columns,
		     struct raw_csv_counts *counts, struct raw_row *row, struct error_info *err)
{
	double values[COL_KNOWN_COUNT];
	for (int i = 0; i < COL_KNOWN_COUNT; i++)
		values[i] = NAN;
	bool accel_here = false, mag_here = false;
	unsigned lines = 0;

	int rc = parse_row(line, n, name, lineno, h, columns, row != NULL, values, &lines, err);
	if (rc == 0 && columns->has_accel)
		rc = sensor_group_present(&values[COL_AX], COL_AX, name, lineno, &accel_here, err);
	if (rc == 0 && columns->has_mag)
		rc = sensor_group_present(&values[COL_MX], COL_MX, name, lineno, &mag_here, err);
	if (rc < 0)
		return rc;
	bool no_accel = columns->has_accel && !accel_here, no_mag = columns->has_mag && !mag_here;
	counts->rows_without_accel += no_accel;
	counts->rows_without_mag += no_mag;
	counts->rows_incomplete += no_accel || no_mag;
	if (!row) {
		counts->rows++;
		return 0;
	}

	struct sample *s = &row->sample;
	memset(s, 0, sizeof(*s));
	s->t_s = columns->has_time ? values[COL_T] : (double)counts->rows / 100.0;
	s->has_accel = accel_here;
	s->has_mag = mag_here;
	for (int i = 0; i < 3; i++) {
		s->accel_mps2[i] = accel_here ? values[COL_AX + i] : 0.0;
		s->mag_ut[i] = mag_here ? values[COL_MX + i] : 0.0;
	}
	row->truth = (struct raw_truth){
		.heading_mag_deg = values[COL_TRUE_HEADING],
		.pitch_deg = values[COL_TRUE_PITCH],
		.roll_deg = values[COL_TRUE_ROLL],
	};
	row->motion = (struct raw_motion){
		.speed_mps = values[COL_SPEED],
		.yaw_rate_dps = values[COL_YAW_RATE],
	};
	row->disruptors = lines;
	counts->rows++;
	return 0;
}
