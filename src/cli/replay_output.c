/* replay_output: `headingd replay` lines (include/headingd/cli/replay_output.h).
 *
 * Written by hand rather than through jansson: building and dumping a JSON object per
 * sample, with printf of every double, was most of replay's time. The keys and gate names
 * are plain ASCII known here, so nothing needs escaping. */
#include "headingd/cli/replay_output.h"

#include <errno.h>
#include <math.h>
#include <string.h>

struct line {
	char *buf;
	size_t len;
	enum replay_format format;
	bool first;
};

static void put_n(struct line *l, const char *s, size_t n)
{
	memcpy(l->buf + l->len, s, n);
	l->len += n;
}

static void put(struct line *l, const char *s)
{
	put_n(l, s, strlen(s));
}

/* The separator and, in JSON, the key (its length known: KEY passes a literal's). */
static void key_n(struct line *l, const char *name, size_t n)
{
	if (!l->first)
		l->buf[l->len++] = ',';
	l->first = false;
	if (l->format == REPLAY_FORMAT_JSON) {
		l->buf[l->len] = '"';
		memcpy(l->buf + l->len + 1, name, n);
		memcpy(l->buf + l->len + 1 + n, "\":", 2);
		l->len += n + 3;
	}
}
#define KEY(name) name, sizeof(name) - 1

static void number(struct line *l, const char *name, size_t name_len, double v, int decimals)
{
	key_n(l, name, name_len);
	if (isfinite(v))
		l->len += number_format_fixed(v, decimals, l->buf + l->len);
	else if (l->format == REPLAY_FORMAT_JSON)
		put_n(l, "null", 4);
}

static void boolean(struct line *l, const char *name, size_t name_len, bool v)
{
	key_n(l, name, name_len);
	if (v)
		put_n(l, "true", 4);
	else
		put_n(l, "false", 5);
}

static void reject_list(struct line *l, unsigned reject)
{
	bool json = l->format == REPLAY_FORMAT_JSON, any = false;

	key_n(l, KEY("reject"));
	if (json)
		l->buf[l->len++] = '[';
	for (unsigned bit = 0; bit < HEADING_REJECT_COUNT; bit++) {
		if (!(reject & (1u << bit)))
			continue;
		if (any)
			l->buf[l->len++] = json ? ',' : '|';
		any = true;
		if (json)
			l->buf[l->len++] = '"';
		put(l, heading_reject_name(bit));
		if (json)
			l->buf[l->len++] = '"';
	}
	if (json)
		l->buf[l->len++] = ']';
}

int replay_format_parse(const char *name, enum replay_format *out)
{
	if (!strcmp(name, "json"))
		*out = REPLAY_FORMAT_JSON;
	else if (!strcmp(name, "csv"))
		*out = REPLAY_FORMAT_CSV;
	else
		return -EINVAL;
	return 0;
}

size_t replay_output_header(enum replay_format format, bool with_truth, char *buf)
{
	const char *text = "";

	if (format == REPLAY_FORMAT_CSV)
		text = with_truth ? "t,heading_mag,heading_true,heading_grid,declination,convergence,pitch,roll,field,"
				    "dip,valid,reject,age,declination_flagged,true_heading_mag,true_pitch,true_roll\n"
				  : "t,heading_mag,heading_true,heading_grid,declination,convergence,pitch,roll,field,"
				    "dip,valid,reject,age,declination_flagged\n";
	size_t n = strlen(text);
	memcpy(buf, text, n + 1);
	return n;
}

size_t replay_output_line(enum replay_format format, const struct heading_output *out,
			  const struct raw_truth *truth, char *buf)
{
	struct line l = { .buf = buf, .len = 0, .format = format, .first = true };

	if (format == REPLAY_FORMAT_JSON)
		buf[l.len++] = '{';
	number(&l, KEY("t"), out->t_s, REPLAY_OUTPUT_TIME_DECIMALS);
	number(&l, KEY("heading_mag"), out->heading_mag_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("heading_true"), out->heading_true_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("heading_grid"), out->heading_grid_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("declination"), out->declination_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("convergence"), out->convergence_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("pitch"), out->pitch_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("roll"), out->roll_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	number(&l, KEY("field"), out->field_ut, REPLAY_OUTPUT_FIELD_DECIMALS);
	number(&l, KEY("dip"), out->dip_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	boolean(&l, KEY("valid"), out->valid);
	reject_list(&l, out->reject);
	number(&l, KEY("age"), out->age_s, REPLAY_OUTPUT_TIME_DECIMALS);
	boolean(&l, KEY("declination_flagged"), out->declination_flagged);
	if (truth) {
		number(&l, KEY("true_heading_mag"), truth->heading_mag_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
		number(&l, KEY("true_pitch"), truth->pitch_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
		number(&l, KEY("true_roll"), truth->roll_deg, REPLAY_OUTPUT_ANGLE_DECIMALS);
	}
	if (format == REPLAY_FORMAT_JSON)
		buf[l.len++] = '}';
	buf[l.len++] = '\n';
	buf[l.len] = '\0';
	return l.len;
}
