/* test_replay_output: replay's lines against their ground truth. For results with random
 * values (and NaN where a value may not exist), every number in the JSON line and the CSV
 * line is exactly the text printf("%.*f") gives at the documented decimals (t, age: 6;
 * angles, field: 9), NaN is null (JSON) or an empty cell (CSV), keys come in the documented
 * order, reject lists the gate names, and jansson reads the JSON back to the value within
 * half a unit of the last decimal. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "check.h"
#include "headingd/cli/replay_output.h"

static const char *const keys[] = { "t", "heading_mag", "heading_true", "heading_grid", "declination",
				     "convergence", "pitch", "roll", "field", "dip", "valid", "reject", "age",
				     "declination_flagged", "true_heading_mag", "true_pitch", "true_roll" };
enum { KEY_COUNT = sizeof(keys) / sizeof(keys[0]) };

static double uniform(double lo, double hi)
{
	return lo + (hi - lo) * ((double)rand() / (double)RAND_MAX);
}

static double maybe_nan(double v)
{
	return rand() % 5 == 0 ? NAN : v;
}

/* The values of out and truth in key order (valid, reject, declination_flagged: unused). */
static void values_of(const struct heading_output *o, const struct raw_truth *t, double v[KEY_COUNT], int dec[KEY_COUNT])
{
	const double nums[KEY_COUNT] = { o->t_s, o->heading_mag_deg, o->heading_true_deg, o->heading_grid_deg,
					 o->declination_deg, o->convergence_deg, o->pitch_deg, o->roll_deg, o->field_ut,
					 o->dip_deg, 0, 0, o->age_s, 0, t->heading_mag_deg, t->pitch_deg, t->roll_deg };
	for (int i = 0; i < KEY_COUNT; i++) {
		v[i] = nums[i];
		dec[i] = (i == 0 || i == 12) ? 6 : 9;
	}
}

static void test_random(void)
{
	static char line[REPLAY_OUTPUT_LINE_MAX];
	unsigned long bad_json = 0, bad_csv = 0;

	srand(14);
	for (int n = 0; n < 20000; n++) {
		struct heading_output o = {
			.t_s = uniform(0, 2e9), .heading_mag_deg = maybe_nan(uniform(0, 360)),
			.heading_true_deg = maybe_nan(uniform(0, 360)), .heading_grid_deg = maybe_nan(uniform(0, 360)),
			.declination_deg = maybe_nan(uniform(-30, 30)), .convergence_deg = maybe_nan(uniform(-3, 3)),
			.pitch_deg = uniform(-90, 90), .roll_deg = uniform(-180, 180), .field_ut = uniform(0, 200),
			.dip_deg = uniform(-90, 90), .valid = rand() & 1, .reject = (unsigned)rand() & 0x7ffu,
			.age_s = rand() % 3 ? uniform(0, 100) : -1.0, .declination_flagged = rand() & 1,
		};
		struct raw_truth t = { maybe_nan(uniform(0, 360)), uniform(-90, 90), uniform(-180, 180) };
		bool with_truth = n % 2;
		double v[KEY_COUNT];
		int dec[KEY_COUNT];
		values_of(&o, &t, v, dec);
		int nkeys = with_truth ? KEY_COUNT : KEY_COUNT - 3;

		/* JSON: the text of each number is printf's, and jansson reads it back */
		size_t len = replay_output_line(REPLAY_FORMAT_JSON, &o, with_truth ? &t : NULL, line);
		CHECK(len == strlen(line) && line[len - 1] == '\n');
		json_error_t jerr;
		json_t *obj = json_loads(line, 0, &jerr);
		if (!obj) {
			bad_json++;
			continue;
		}
		const char *pos = line;
		for (int k = 0; k < nkeys; k++) {
			char want[NUMBER_FORMAT_FIXED_SIZE + 64], num[NUMBER_FORMAT_FIXED_SIZE];
			json_t *val = json_object_get(obj, keys[k]);
			if (k == 10 || k == 13) {
				bool b = k == 10 ? o.valid : o.declination_flagged;
				bad_json += !(b ? json_is_true(val) : json_is_false(val));
				continue;
			}
			if (k == 11) {
				size_t count = 0;
				for (unsigned bit = 0; bit < HEADING_REJECT_COUNT; bit++)
					if (o.reject & (1u << bit))
						bad_json += strcmp(json_string_value(json_array_get(val, count++)) ?: "",
								   heading_reject_name(bit)) != 0;
				bad_json += json_array_size(val) != count;
				continue;
			}
			if (isnan(v[k])) {
				snprintf(want, sizeof(want), "\"%s\":null", keys[k]);
				bad_json += !json_is_null(val);
			} else {
				snprintf(num, sizeof(num), "%.*f", dec[k], v[k]);
				snprintf(want, sizeof(want), "\"%s\":%s", keys[k], num);
				bad_json += !(fabs(json_number_value(val) - v[k]) <= 0.5 * pow(10, -dec[k]) * (1 + 1e-6) +
					      fabs(v[k]) * 1e-15);
			}
			/* in order: each key's text comes after the previous one */
			const char *at = strstr(pos, want);
			bad_json += at == NULL;
			if (at)
				pos = at;
		}
		bad_json += json_object_size(obj) != (size_t)nkeys;
		json_decref(obj);

		/* CSV: the same texts, cell by cell */
		len = replay_output_line(REPLAY_FORMAT_CSV, &o, with_truth ? &t : NULL, line);
		CHECK(len == strlen(line) && line[len - 1] == '\n');
		line[len - 1] = '\0';
		char *cell = line;
		for (int k = 0; k < nkeys; k++) {
			char *comma = strchr(cell, ',');
			char want[NUMBER_FORMAT_FIXED_SIZE + 64] = "";
			if (comma)
				*comma = '\0';
			else if (k != nkeys - 1)
				bad_csv++;
			if (k == 10 || k == 13) {
				snprintf(want, sizeof(want), "%s", (k == 10 ? o.valid : o.declination_flagged) ? "true" : "false");
			} else if (k == 11) {
				for (unsigned bit = 0; bit < HEADING_REJECT_COUNT; bit++)
					if (o.reject & (1u << bit))
						snprintf(want + strlen(want), sizeof(want) - strlen(want), "%s%s",
							 want[0] ? "|" : "", heading_reject_name(bit));
			} else if (!isnan(v[k])) {
				snprintf(want, sizeof(want), "%.*f", dec[k], v[k]);
			}
			bad_csv += strcmp(cell, want) != 0;
			if (!comma)
				break;
			cell = comma + 1;
		}
	}
	CHECK_MSG(bad_json == 0, "%lu JSON fields differ", bad_json);
	CHECK_MSG(bad_csv == 0, "%lu CSV cells differ", bad_csv);
}

static void test_header(void)
{
	static char buf[REPLAY_OUTPUT_LINE_MAX];
	char want[1024] = "";

	for (int k = 0; k < KEY_COUNT; k++)
		snprintf(want + strlen(want), sizeof(want) - strlen(want), "%s%s", k ? "," : "", keys[k]);
	strcat(want, "\n");
	CHECK_INT_EQ(replay_output_header(REPLAY_FORMAT_CSV, true, buf), strlen(want));
	CHECK_MSG(!strcmp(buf, want), "header '%s'", buf);
	CHECK_INT_EQ(replay_output_header(REPLAY_FORMAT_JSON, true, buf), 0);

	enum replay_format f;
	CHECK(replay_format_parse("csv", &f) == 0 && f == REPLAY_FORMAT_CSV);
	CHECK(replay_format_parse("json", &f) == 0 && f == REPLAY_FORMAT_JSON);
	CHECK(replay_format_parse("xml", &f) < 0);
}

int main(void)
{
	test_random();
	test_header();
	return check_exit();
}
