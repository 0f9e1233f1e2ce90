/* raw_csv_file: a whole raw-sample CSV parsed into memory (raw_csv_file.h).
 *
 * raw_csv_parse is a pure function over a buffer; raw_csv_read_file() only slurps the file
 * and calls it. Memory grows geometrically (amortised O(1) per row) and is capped at
 * RAW_CSV_MAX_ROWS rows. */
#include "headingd/recording/raw_csv_file.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "raw_csv_lines.h"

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

int raw_csv_parse(const char *text, size_t len, const char *name, struct raw_recording *out,
		  struct error_info *err)
{
	struct line_cursor cur = { .text = text, .len = text ? len : 0, .pos = 0, .lineno = 0 };
	struct raw_csv_lines st = { .name = name ? name : "<csv>" };
	size_t capacity = 0;
	const char *line;
	size_t n;
	int rc;

	memset(out, 0, sizeof(*out));
	error_info_clear(err);
	cur.pos = raw_csv_lines_bom_length(cur.text, cur.len);

	while (next_line(&cur, &line, &n)) {
		struct raw_row row;

		rc = raw_csv_lines_consume(&st, line, n, cur.lineno, &row, err);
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
		rc = raw_csv_lines_header_missing(st.name, err);
		goto fail;
	}
	out->rows_without_accel = st.counts.rows_without_accel;
	out->rows_without_mag = st.counts.rows_without_mag;
	return 0;

fail:
	raw_recording_free(out);
	return rc;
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
