/* raw_csv: parse and write the raw-sample CSV format (include/headingd/recording/raw_csv.h).
 *
 * The parser is a pure function over a buffer so that it can be fuzzed and tested without
 * files; raw_csv_read_file() only slurps the file and calls it. Memory grows geometrically
 * (amortised O(1) per row) and is capped at RAW_CSV_MAX_ROWS rows, so a runaway input fails
 * with a clear message instead of exhausting the machine. */
#include "headingd/recording/raw_csv.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "headingd/base/number_parse.h"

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

static const char *const column_names[COL_KNOWN_COUNT] = {
	"t", "ax", "ay", "az", "mx", "my", "mz", "true_heading_mag", "true_pitch", "true_roll",
	"speed_mps", "yaw_rate_dps",
};

/* Columns in a header beyond this are refused: no real recording is that wide, and it
 * bounds the per-row column map. */
#define RAW_CSV_MAX_COLUMNS 64
/* Longest numeric field accepted (a double printed with %.17g is ~24 characters). */
#define RAW_CSV_MAX_FIELD 63

struct line_cursor {
	const char *text;
	size_t len;
	size_t pos;
	unsigned long lineno;
};

/* Next line without its terminator (LF, CRLF or a lone trailing CR); false at end of text. */
static bool next_line(struct line_cursor *cur, const char **start, size_t *length)
{
	if (cur->pos >= cur->len)
		return false;
	const char *s = cur->text + cur->pos;
	const char *nl = memchr(s, '\n', cur->len - cur->pos);
	size_t n = nl ? (size_t)(nl - s) : cur->len - cur->pos;
	cur->pos += n + (nl ? 1 : 0);
	cur->lineno++;
	if (n > 0 && s[n - 1] == '\r')
		n--;
	*start = s;
	*length = n;
	return true;
}

static bool is_blank_char(char c)
{
	return c == ' ' || c == '\t';
}

/* Trim spaces/tabs on both sides of [*s, *s + *n). */
static void trim(const char **s, size_t *n)
{
	while (*n > 0 && is_blank_char(**s)) {
		(*s)++;
		(*n)--;
	}
	while (*n > 0 && is_blank_char((*s)[*n - 1]))
		(*n)--;
}

/* A comment or blank line carries no data. */
static bool line_is_skippable(const char *s, size_t n)
{
	trim(&s, &n);
	return n == 0 || s[0] == '#';
}

/* Split off the next comma-separated field of [*s, *s + *n); returns false when none is left. */
static bool next_field(const char **s, size_t *n, bool *more, const char **field, size_t *field_len)
{
	if (!*more)
		return false;
	const char *comma = memchr(*s, ',', *n);
	size_t len = comma ? (size_t)(comma - *s) : *n;
	*field = *s;
	*field_len = len;
	trim(field, field_len);
	if (comma) {
		*s += len + 1;
		*n -= len + 1;
	} else {
		*s += len;
		*n = 0;
		*more = false;
	}
	return true;
}

static int column_lookup(const char *s, size_t n)
{
	for (int i = 0; i < COL_KNOWN_COUNT; i++)
		if (strlen(column_names[i]) == n && memcmp(column_names[i], s, n) == 0)
			return i;
	return COL_IGNORED;
}

struct header {
	int map[RAW_CSV_MAX_COLUMNS];   /* file column -> enum raw_column or COL_IGNORED */
	size_t columns;
	bool present[COL_KNOWN_COUNT];
};

static int parse_header(const char *s, size_t n, const char *name, unsigned long lineno,
			struct header *h, struct raw_csv_columns *out, struct error_info *err)
{
	const char *field;
	size_t flen;
	bool more = true;

	memset(h, 0, sizeof(*h));
	out->disruptor_count = 0;
	while (next_field(&s, &n, &more, &field, &flen)) {
		if (h->columns == RAW_CSV_MAX_COLUMNS)
			return error_info_set(err, -EINVAL,
					      "%s:%lu: header has more than %d columns: is this a raw-sample CSV "
					      "(t,ax,ay,az,mx,my,mz)?", name, lineno, RAW_CSV_MAX_COLUMNS);
		int col = column_lookup(field, flen);
		size_t prefix = strlen(RAW_CSV_DISRUPTOR_PREFIX);
		if (col == COL_IGNORED && flen > prefix && !memcmp(field, RAW_CSV_DISRUPTOR_PREFIX, prefix)) {
			size_t k = out->disruptor_count;

			if (flen - prefix >= RAW_CSV_DISRUPTOR_NAME_MAX)
				return error_info_set(err, -EINVAL, "%s:%lu: column '%.*s': a disruptor name has at "
						      "most %d characters", name, lineno, (int)flen, field,
						      RAW_CSV_DISRUPTOR_NAME_MAX - 1);
			for (size_t j = 0; j < k; j++)
				if (strlen(out->disruptor_names[j]) == flen - prefix &&
				    !memcmp(out->disruptor_names[j], field + prefix, flen - prefix))
					return error_info_set(err, -EINVAL, "%s:%lu: column '%.*s' appears twice in "
							      "the header; remove one", name, lineno, (int)flen, field);
			if (k == RAW_CSV_DISRUPTORS_MAX)
				return error_info_set(err, -EINVAL, "%s:%lu: more than %d disruptor_ columns (as many "
						      "as [disruptors] lines); drop some", name, lineno,
						      RAW_CSV_DISRUPTORS_MAX);
			memcpy(out->disruptor_names[k], field + prefix, flen - prefix);
			out->disruptor_names[k][flen - prefix] = '\0';
			out->disruptor_count++;
			col = COL_DISRUPTOR_FIRST + (int)k;
		} else if (col != COL_IGNORED) {
			if (h->present[col])
				return error_info_set(err, -EINVAL,
						      "%s:%lu: column '%s' appears twice in the header; "
						      "remove one", name, lineno, column_names[col]);
			h->present[col] = true;
		}
		h->map[h->columns++] = col;
	}

	int accel = h->present[COL_AX] + h->present[COL_AY] + h->present[COL_AZ];
	int mag = h->present[COL_MX] + h->present[COL_MY] + h->present[COL_MZ];
	if (accel != 0 && accel != 3)
		return error_info_set(err, -EINVAL,
				      "%s:%lu: header has only some of ax, ay, az: give all three "
				      "accelerometer columns or none", name, lineno);
	if (mag != 0 && mag != 3)
		return error_info_set(err, -EINVAL,
				      "%s:%lu: header has only some of mx, my, mz: give all three "
				      "magnetometer columns or none", name, lineno);
	if (accel == 0 && mag == 0)
		return error_info_set(err, -EINVAL,
				      "%s:%lu: header names neither ax,ay,az nor mx,my,mz: the first "
				      "non-comment line must name the columns (e.g. t,ax,ay,az,mx,my,mz)",
				      name, lineno);
	out->has_time = h->present[COL_T];
	out->has_accel = accel == 3;
	out->has_mag = mag == 3;
	out->has_truth = h->present[COL_TRUE_HEADING] || h->present[COL_TRUE_PITCH] ||
			 h->present[COL_TRUE_ROLL];
	out->has_motion = h->present[COL_SPEED];
	return 0;
}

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
				      name, lineno, column_names[col]);
	}
	if (flen > RAW_CSV_MAX_FIELD)
		return error_info_set(err, -EINVAL, "%s:%lu: column %s: '%.20s...' is not a number (too long)",
				      name, lineno, column_names[col], field);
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
				      name, lineno, column_names[col], buf);
	if (!isfinite(v) || errno == ERANGE) {
		if (truth && isnan(v)) {
			*value = NAN;
			return 0;
		}
		if (!(errno == ERANGE && isfinite(v) && fabs(v) < 1.0)) /* underflow to ~0 is harmless */
			return error_info_set(err, -EINVAL, "%s:%lu: column %s: '%s' is not a finite number",
					      name, lineno, column_names[col], buf);
	}
	*value = v;
	return 0;
}

static int grow(struct raw_recording *out, size_t *capacity, struct error_info *err, const char *name)
{
	size_t cap = *capacity ? *capacity * 2 : 1024;
	if (cap > RAW_CSV_MAX_ROWS)
		cap = RAW_CSV_MAX_ROWS;
	struct sample *s = realloc(out->samples, cap * sizeof(*s));
	if (!s)
		return error_info_set(err, -ENOMEM, "%s: out of memory after %zu rows", name, out->count);
	out->samples = s;
	if (out->has_truth) {
		struct raw_truth *t = realloc(out->truth, cap * sizeof(*t));
		if (!t)
			return error_info_set(err, -ENOMEM, "%s: out of memory after %zu rows", name, out->count);
		out->truth = t;
	}
	if (out->has_motion) {
		struct raw_motion *m = realloc(out->motion, cap * sizeof(*m));
		if (!m)
			return error_info_set(err, -ENOMEM, "%s: out of memory after %zu rows", name, out->count);
		out->motion = m;
	}
	*capacity = cap;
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

static int parse_row(const char *s, size_t n, const char *name, unsigned long lineno, const struct header *h,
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
		if (!next_field(&s, &n, &more, &field, &flen))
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
			      column_names[col], first_col == COL_AX ? "accelerometer" : "magnetometer");
}

/* What the line-by-line parse knows: the header, and the rows so far. Shared by the
 * whole-text parser and the streaming reader, so that a line means the same to both. */
struct csv_state {
	const char *name;
	struct header h;
	bool have_header;
	struct raw_csv_columns columns;
	struct raw_csv_counts counts;
};

/* One line (without its terminator): 0 when it carries no row (comment, blank, the header),
 * 1 with the row in *row (row NULL: only checked and counted), or a negative errno with err
 * naming the line. */
static int line_consume(struct csv_state *st, const char *line, size_t n, unsigned long lineno, struct raw_row *row,
			struct error_info *err)
{
	if (line_is_skippable(line, n))
		return 0;
	if (memchr(line, '\0', n))
		return error_info_set(err, -EINVAL, "%s:%lu: NUL byte in the line: this is not a text CSV", st->name,
				      lineno);
	if (!st->have_header) {
		int rc = parse_header(line, n, st->name, lineno, &st->h, &st->columns, err);
		st->have_header = rc == 0;
		return rc;
	}
	double values[COL_KNOWN_COUNT];
	for (int i = 0; i < COL_KNOWN_COUNT; i++)
		values[i] = NAN;
	bool accel_here = false, mag_here = false;
	unsigned lines = 0;

	int rc = parse_row(line, n, st->name, lineno, &st->h, &st->columns, row != NULL, values, &lines, err);
	if (rc == 0 && st->columns.has_accel)
		rc = sensor_group_present(&values[COL_AX], COL_AX, st->name, lineno, &accel_here, err);
	if (rc == 0 && st->columns.has_mag)
		rc = sensor_group_present(&values[COL_MX], COL_MX, st->name, lineno, &mag_here, err);
	if (rc < 0)
		return rc;
	bool no_accel = st->columns.has_accel && !accel_here, no_mag = st->columns.has_mag && !mag_here;
	st->counts.rows_without_accel += no_accel;
	st->counts.rows_without_mag += no_mag;
	st->counts.rows_incomplete += no_accel || no_mag;
	if (!row) {
		st->counts.rows++;
		return 1;
	}

	struct sample *s = &row->sample;
	memset(s, 0, sizeof(*s));
	s->t_s = st->columns.has_time ? values[COL_T] : (double)st->counts.rows / 100.0;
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
	st->counts.rows++;
	return 1;
}

static int header_missing(const char *name, struct error_info *err)
{
	return error_info_set(err, -EINVAL,
			      "%s: no header line: a raw CSV starts (after '#' comments) with a line "
			      "naming its columns, e.g. t,ax,ay,az,mx,my,mz", name);
}

/* A UTF-8 byte-order mark (spreadsheet exports) would otherwise hide the first column name. */
static size_t bom_length(const char *text, size_t len)
{
	return len >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3) ? 3 : 0;
}

int raw_csv_parse(const char *text, size_t len, const char *name, struct raw_recording *out,
		  struct error_info *err)
{
	struct line_cursor cur = { .text = text, .len = text ? len : 0, .pos = 0, .lineno = 0 };
	struct csv_state st = { .name = name ? name : "<csv>" };
	size_t capacity = 0;
	const char *line;
	size_t n;
	int rc;

	memset(out, 0, sizeof(*out));
	error_info_clear(err);
	cur.pos = bom_length(cur.text, cur.len);

	while (next_line(&cur, &line, &n)) {
		struct raw_row row;

		rc = line_consume(&st, line, n, cur.lineno, &row, err);
		if (rc < 0)
			goto fail;
		if (rc == 0) {
			if (st.have_header) {
				out->has_time = st.columns.has_time;
				out->has_accel = st.columns.has_accel;
				out->has_mag = st.columns.has_mag;
				out->has_truth = st.columns.has_truth;
				out->has_motion = st.columns.has_motion;
			}
			continue;
		}
		if (out->count == capacity) {
			if (capacity == RAW_CSV_MAX_ROWS) {
				rc = error_info_set(err, -EFBIG,
						    "%s:%lu: more than %d rows; split the recording into "
						    "smaller files", st.name, cur.lineno, RAW_CSV_MAX_ROWS);
				goto fail;
			}
			rc = grow(out, &capacity, err, st.name);
			if (rc < 0)
				goto fail;
		}
		out->samples[out->count] = row.sample;
		if (out->has_truth)
			out->truth[out->count] = row.truth;
		if (out->has_motion)
			out->motion[out->count] = row.motion;
		out->count++;
	}
	if (!st.have_header) {
		rc = header_missing(st.name, err);
		goto fail;
	}
	out->rows_without_accel = st.counts.rows_without_accel;
	out->rows_without_mag = st.counts.rows_without_mag;
	return 0;

fail:
	raw_recording_free(out);
	return rc;
}

/* The streaming reader: a fixed buffer of whole lines refilled from the file. */
struct raw_csv_reader {
	FILE *f;
	char *name;
	char *buf;
	size_t start, end;       /* unconsumed bytes are buf[start, end) */
	bool eof, started;
	bool checking;           /* raw_csv_reader_check: rows are read and thrown away */
	unsigned long lineno;
	struct csv_state st;
};

/* The next line of the file into *line (valid until the next call): 1, 0 at its end, or a
 * negative errno (a read error, a line that does not fit the buffer). */
static int reader_line(struct raw_csv_reader *r, const char **line, size_t *n, struct error_info *err)
{
	for (;;) {
		char *s = r->buf + r->start;
		char *nl = memchr(s, '\n', r->end - r->start);

		if (nl || (r->eof && r->end > r->start)) {
			size_t len = nl ? (size_t)(nl - s) : r->end - r->start;
			r->start += len + (nl ? 1 : 0);
			r->lineno++;
			if (len > 0 && s[len - 1] == '\r')
				len--;
			*line = s;
			*n = len;
			return 1;
		}
		if (r->eof)
			return 0;
		if (r->start == 0 && r->end == RAW_CSV_STREAM_BUFFER)
			return error_info_set(err, -EINVAL, "%s:%lu: line longer than %d bytes: is this a "
					      "raw-sample CSV?", r->name, r->lineno + 1, RAW_CSV_STREAM_BUFFER);
		memmove(r->buf, s, r->end - r->start);
		r->end -= r->start;
		r->start = 0;
		size_t got = fread(r->buf + r->end, 1, RAW_CSV_STREAM_BUFFER - r->end, r->f);
		r->end += got;
		if (got == 0) {
			if (ferror(r->f))
				return error_info_set(err, -EIO, "error reading %s; check the file system", r->name);
			r->eof = true;
		}
		if (!r->started && (r->end >= 3 || r->eof)) {   /* nothing consumed yet */
			r->started = true;
			r->start = bom_length(r->buf, r->end);
		}
	}
}

int raw_csv_reader_next(struct raw_csv_reader *r, struct raw_row *row, struct error_info *err)
{
	const char *line = NULL;
	size_t n = 0;
	int rc;

	while ((rc = reader_line(r, &line, &n, err)) == 1) {
		rc = line_consume(&r->st, line, n, r->lineno, row, err);
		if (rc != 0)
			return rc;
		if (r->st.have_header && !row && !r->checking)
			return 0;   /* open: stop after the header */
	}
	if (rc == 0 && !r->st.have_header)
		return header_missing(r->name, err);
	return rc;
}

int raw_csv_reader_open(const char *path, struct raw_csv_reader **out, struct error_info *err)
{
	struct raw_csv_reader *r = calloc(1, sizeof(*r));
	int rc;

	*out = NULL;
	error_info_clear(err);
	if (!r || !(r->buf = malloc(RAW_CSV_STREAM_BUFFER)) || !(r->name = strdup(path))) {
		rc = error_info_set(err, -ENOMEM, "out of memory opening %s", path);
		goto fail;
	}
	r->st.name = r->name;
	r->f = fopen(path, "rb");
	if (!r->f) {
		rc = -errno;
		error_info_set(err, rc, "cannot open %s: %s; check the path and permissions", path, strerror(-rc));
		goto fail;
	}
	rc = raw_csv_reader_next(r, NULL, err);
	if (rc < 0)
		goto fail;
	*out = r;
	return 0;
fail:
	raw_csv_reader_close(r);
	return rc;
}

int raw_csv_reader_check(struct raw_csv_reader *r, struct error_info *err)
{
	int rc;

	r->checking = true;
	while ((rc = raw_csv_reader_next(r, NULL, err)) == 1)
		;
	r->checking = false;
	return rc;
}

const struct raw_csv_columns *raw_csv_reader_columns(const struct raw_csv_reader *r)
{
	return &r->st.columns;
}

const struct raw_csv_counts *raw_csv_reader_counts(const struct raw_csv_reader *r)
{
	return &r->st.counts;
}

void raw_csv_reader_close(struct raw_csv_reader *r)
{
	if (!r)
		return;
	if (r->f)
		fclose(r->f);
	free(r->buf);
	free(r->name);
	free(r);
}

int raw_csv_read_file(const char *path, struct raw_recording *out, struct error_info *err)
{
	return raw_csv_read_file_max(path, RAW_CSV_MAX_FILE_BYTES, out, err);
}

int raw_csv_read_file_max(const char *path, size_t max_bytes, struct raw_recording *out, struct error_info *err)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	size_t len = 0, cap = 0, hint = 65536;
	/* max_bytes of data, one more byte to see a file that is longer than it said, and a NUL */
	size_t limit = max_bytes + 2;
	int rc;

	memset(out, 0, sizeof(*out));
	if (!f) {
		rc = -errno;
		return error_info_set(err, rc, "cannot open %s: %s; check the path and permissions", path,
				      strerror(-rc));
	}
	struct stat st;
	if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
		/* too large is known from its size: refuse before reading a byte */
		if ((uintmax_t)st.st_size > max_bytes) {
			rc = error_info_set(err, -EFBIG, "%s is larger than %zu bytes; split the recording", path,
					    max_bytes);
			goto out;
		}
		hint = (size_t)st.st_size + 2; /* +1 for the probe read that sees EOF */
	}
	for (;;) {
		if (len + 1 >= cap) {
			size_t ncap = cap ? cap * 2 : hint;
			if (ncap > limit) {
				if (cap >= limit) {
					rc = error_info_set(err, -EFBIG, "%s is larger than %zu bytes; split "
							    "the recording", path, max_bytes);
					goto out;
				}
				ncap = limit;
			}
			char *nbuf = realloc(buf, ncap);
			if (!nbuf) {
				rc = error_info_set(err, -ENOMEM, "%s: out of memory reading the file", path);
				goto out;
			}
			buf = nbuf;
			cap = ncap;
		}
		size_t got = fread(buf + len, 1, cap - len - 1, f);
		len += got;
		if (got == 0)
			break;
	}
	if (ferror(f)) {
		rc = error_info_set(err, -EIO, "error reading %s; check the file system", path);
		goto out;
	}
	if (len > max_bytes) {
		rc = error_info_set(err, -EFBIG, "%s is larger than %zu bytes; split the recording", path, max_bytes);
		goto out;
	}
	rc = raw_csv_parse(buf, len, path, out, err);
out:
	free(buf);
	fclose(f);
	return rc;
}

size_t raw_recording_rows_incomplete(const struct raw_recording *rec)
{
	size_t n = 0;

	for (size_t i = 0; i < rec->count; i++)
		n += (rec->has_accel && !rec->samples[i].has_accel) || (rec->has_mag && !rec->samples[i].has_mag);
	return n;
}

void raw_recording_free(struct raw_recording *rec)
{
	if (!rec)
		return;
	free(rec->samples);
	free(rec->truth);
	free(rec->motion);
	memset(rec, 0, sizeof(*rec));
}

int raw_csv_write_header_lines(FILE *out, bool with_truth, const char *const *names, size_t count)
{
	if (fprintf(out, "t,ax,ay,az,mx,my,mz%s", with_truth ? ",true_heading_mag,true_pitch,true_roll" : "") < 0)
		return -EIO;
	for (size_t i = 0; i < count && i < RAW_CSV_DISRUPTORS_MAX; i++)
		if (fprintf(out, "," RAW_CSV_DISRUPTOR_PREFIX "%s", names[i]) < 0)
			return -EIO;
	return fputc('\n', out) == EOF ? -EIO : 0;
}

int raw_csv_write_header(FILE *out, bool with_truth)
{
	return raw_csv_write_header_lines(out, with_truth, NULL, 0);
}

/* %.9g keeps a value to ~1e-9 relative, far below sensor resolution, so replaying a recording
 * reproduces the daemon's headings. Unknown truth is written as "nan", which the parser reads
 * back as unknown. */
int raw_csv_write_row_lines(FILE *out, const struct sample *s, const struct raw_truth *truth, unsigned lines,
			    size_t count)
{
	int n = fprintf(out, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", s->t_s, s->accel_mps2[0], s->accel_mps2[1],
			s->accel_mps2[2], s->mag_ut[0], s->mag_ut[1], s->mag_ut[2]);
	if (n >= 0 && truth)
		n = fprintf(out, ",%.6f,%.6f,%.6f", truth->heading_mag_deg, truth->pitch_deg, truth->roll_deg);
	for (size_t i = 0; n >= 0 && i < count && i < RAW_CSV_DISRUPTORS_MAX; i++)
		n = fputs((lines >> i) & 1u ? ",1" : ",0", out) == EOF ? -1 : n;
	if (n >= 0)
		n = fputc('\n', out) == EOF ? -1 : n;
	return n < 0 ? -EIO : 0;
}

int raw_csv_write_row(FILE *out, const struct sample *s, const struct raw_truth *truth)
{
	return raw_csv_write_row_lines(out, s, truth, 0, 0);
}
