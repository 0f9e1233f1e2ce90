/* raw_csv_reader: the raw-sample CSV a row at a time (raw_csv_reader.h). */
#include "headingd/recording/raw_csv_reader.h"

#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "raw_csv_lines.h"

/* The streaming reader: a fixed buffer of whole lines refilled from the file. */
struct raw_csv_reader {
	FILE *f;
	char *name;
	char *buf;
	size_t start, end;       /* unconsumed bytes are buf[start, end) */
	bool eof, started;
	bool checking;           /* raw_csv_reader_check: rows are read and thrown away */
	unsigned long lineno;
	struct raw_csv_lines st;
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
			r->start = raw_csv_lines_bom_length(r->buf, r->end);
		}
	}
}

int raw_csv_reader_next(struct raw_csv_reader *r, struct raw_row *row, struct error_info *err)
{
	const char *line = NULL;
	size_t n = 0;
	int rc;

	while ((rc = reader_line(r, &line, &n, err)) == 1) {
		rc = raw_csv_lines_consume(&r->st, line, n, r->lineno, row, err);
		if (rc != 0)
			return rc;
		if (r->st.have_header && !row && !r->checking)
			return 0;   /* open: stop after the header */
	}
	if (rc == 0 && !r->st.have_header)
		return raw_csv_lines_header_missing(r->name, err);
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
