/* raw_csv_field: splitting a line into fields (raw_csv_field.h). */
#include "raw_csv_field.h"

#include <string.h>

static bool is_blank_char(char c)
{
	return c == ' ' || c == '\t';
}

void raw_csv_field_trim(const char **s, size_t *n)
{
	while (*n > 0 && is_blank_char(**s)) {
		(*s)++;
		(*n)--;
	}
	while (*n > 0 && is_blank_char((*s)[*n - 1]))
		(*n)--;
}

bool raw_csv_field_next(const char **s, size_t *n, bool *more, const char **field, size_t *field_len)
{
	if (!*more)
		return false;
	const char *comma = memchr(*s, ',', *n);
	size_t len = comma ? (size_t)(comma - *s) : *n;
	*field = *s;
	*field_len = len;
	raw_csv_field_trim(field, field_len);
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
