/* raw_csv_header: the header line (raw_csv_header.h). */
#include "raw_csv_header.h"

#include <errno.h>
#include <string.h>

#include "raw_csv_field.h"

static const char *const column_names[COL_KNOWN_COUNT] = {
	"t", "ax", "ay", "az", "mx", "my", "mz", "true_heading_mag", "true_pitch", "true_roll",
	"speed_mps", "yaw_rate_dps",
};

const char *raw_csv_column_name(int col)
{
	return column_names[col];
}

static int column_lookup(const char *s, size_t n)
{
	for (int i = 0; i < COL_KNOWN_COUNT; i++)
		if (strlen(column_names[i]) == n && memcmp(column_names[i], s, n) == 0)
			return i;
	return COL_IGNORED;
}

int raw_csv_header_parse(const char *s, size_t n, const char *name, unsigned long lineno,
			 struct raw_csv_header *h, struct raw_csv_columns *out, struct error_info *err)
{
	const char *field;
	size_t flen;
	bool more = true;

	memset(h, 0, sizeof(*h));
	out->disruptor_count = 0;
	while (raw_csv_field_next(&s, &n, &more, &field, &flen)) {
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
