/* raw_csv_lines: each line of the file in turn (raw_csv_lines.h). */
#include "raw_csv_lines.h"

#include <errno.h>
#include <string.h>

#include "raw_csv_row.h"

/* A comment or blank line carries no data: nothing but the blanks that may pad a field
 * (raw_csv_field.c) before its end or a '#'. */
static bool line_is_skippable(const char *s, size_t n)
{
	size_t i = 0;

	while (i < n && (s[i] == ' ' || s[i] == '\t'))
		i++;
	return i == n || s[i] == '#';
}

int raw_csv_lines_consume(struct raw_csv_lines *st, const char *line, size_t n, unsigned long lineno,
			  struct raw_row *row, struct error_info *err)
{
	if (line_is_skippable(line, n))
		return 0;
	if (memchr(line, '\0', n))
		return error_info_set(err, -EINVAL, "%s:%lu: NUL byte in the line: this is not a text CSV", st->name,
				      lineno);
	if (!st->have_header) {
		int rc = raw_csv_header_parse(line, n, st->name, lineno, &st->h, &st->columns, err);
		st->have_header = rc == 0;
		return rc;
	}
	int rc = raw_csv_row_read(line, n, st->name, lineno, &st->h, &st->columns, &st->counts, row, err);
	return rc < 0 ? rc : 1;
}

int raw_csv_lines_header_missing(const char *name, struct error_info *err)
{
	return error_info_set(err, -EINVAL,
			      "%s: no header line: a raw CSV starts (after '#' comments) with a line "
			      "naming its columns, e.g. t,ax,ay,az,mx,my,mz", name);
}

/* A UTF-8 byte-order mark (spreadsheet exports) would otherwise hide the first column name. */
size_t raw_csv_lines_bom_length(const char *text, size_t len)
{
	return len >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3) ? 3 : 0;
}
