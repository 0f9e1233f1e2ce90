/* raw_csv_field: a raw-CSV line split into its comma-separated fields, each trimmed of the
 * spaces and tabs that may pad it (raw_csv.h). Shared by the header and the rows. */
#ifndef HEADINGD_RAW_CSV_FIELD_H
#define HEADINGD_RAW_CSV_FIELD_H

#include <stdbool.h>
#include <stddef.h>

/* Trim spaces/tabs on both sides of [*s, *s + *n). */
void raw_csv_field_trim(const char **s, size_t *n);
/* Split off the next comma-separated field of [*s, *s + *n) into [*field, *field + *field_len),
 * trimmed; *more (true before the first call) turns false after the last field. Returns false
 * when none is left. */
bool raw_csv_field_next(const char **s, size_t *n, bool *more, const char **field, size_t *field_len);

#endif
