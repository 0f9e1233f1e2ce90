/* socket_line: the HEADING and RAW lines written directly, fixed-point
 * (include/headingd/publish/socket/socket_line.h). */
#include "headingd/publish/socket/socket_line.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/number_format.h"
#include "headingd/publish/socket/socket_protocol.h"

/* The fixed decimals, as `replay` prints them (README, beside the socket commands): times
 * (t, age) to 1 us, the other reals to 1e-9 (deg, uT, m/s^2, C). */
#define SOCKET_TIME_DECIMALS 6
#define SOCKET_ANGLE_DECIMALS 9

/* The longest HEADING or RAW line without disruptor lines: 12 reals at number_format's
 * largest size, two integers at 20 digits with sign, all reject names, the keys and
 * punctuation (under 300 bytes; 512 leaves room). Allocated once, on a line's first use. */
static size_t line_base_capacity(void)
{
	size_t cap = 512 + 12 * NUMBER_FORMAT_FIXED_SIZE + 2 * 24;

	for (unsigned bit = 0; bit < HEADING_REJECT_COUNT; bit++)
		cap += strlen(heading_reject_name(bit)) + 3; /* quotes and comma */
	return cap;
}

static int line_reserve(struct socket_line *line)
{
	size_t cap;

	if (line->text)
		return 0;  /* not worked out again per sample: 12 names' strlen */
	cap = line_base_capacity();
	line->text = malloc(cap);
	if (!line->text)
		return -ENOMEM;
	line->cap = cap;
	return 0;
}

static char *put_text(char *p, const char *text)
{
	size_t n = strlen(text);

	memcpy(p, text, n);
	return p + n;
}

/* A real fixed-point to decimals (README "the Unix socket"), or null when not finite. */
static char *put_real(char *p, double v, int decimals)
{
	if (!isfinite(v))
		return put_text(p, "null");
	return p + number_format_fixed(v, decimals, p);
}

/* An integer as JSON writes it: number_format with no decimals is exact below 2^53 (every
 * int64 the daemon sends: microseconds since 1970 and a reject mask), snprintf beyond. */
static char *put_integer(char *p, int64_t v)
{
	if (v > -(INT64_C(1) << 53) && v < (INT64_C(1) << 53))
		return p + number_format_fixed((double)v, 0, p);
	return p + snprintf(p, 24, "%" PRId64, v);
}

int socket_line_heading_format(struct socket_line *line, const struct heading_output *h, int64_t utime_us)
{
	char *p;

	if (line_reserve(line) < 0)
		return -ENOMEM;
	/* The members and their order are socket_protocol_build_heading's. */
	p = put_text(line->text, "{\"class\":\"HEADING\",\"t\":");
	p = put_real(p, h->t_s, SOCKET_TIME_DECIMALS);
	if (utime_us != 0) {
		p = put_text(p, ",\"utime\":");
		p = put_integer(p, utime_us);
	}
	for (size_t i = 0; i < SOCKET_HEADING_REAL_COUNT; i++) {
		*p++ = ',';
		*p++ = '"';
		p = put_text(p, socket_protocol_heading_real_key(i));
		*p++ = '"';
		*p++ = ':';
		p = put_real(p, socket_protocol_heading_real(h, i), SOCKET_ANGLE_DECIMALS);
	}
	p = put_text(p, h->valid ? ",\"valid\":true,\"reject\":[" : ",\"valid\":false,\"reject\":[");
	for (unsigned bit = 0, first = 1; bit < HEADING_REJECT_COUNT; bit++) {
		if (!(h->reject & (1u << bit)))
			continue;
		if (!first)
			*p++ = ',';
		first = 0;
		/* the gate names are plain identifiers: nothing to escape */
		*p++ = '"';
		p = put_text(p, heading_reject_name(bit));
		*p++ = '"';
	}
	p = put_text(p, "],\"reject_mask\":");
	p = put_integer(p, (int64_t)h->reject);
	p = put_text(p, ",\"age\":");
	p = put_real(p, h->age_s, SOCKET_TIME_DECIMALS);
	p = put_text(p, h->declination_flagged ? ",\"declination_flagged\":true}\n"
					       : ",\"declination_flagged\":false}\n");
	*p = '\0';
	line->len = (size_t)(p - line->text);
	return 0;
}

/* Room for the RAW line's disruptor member: ,"disruptors":{"NAME":0,...} */
static int line_reserve_lines(struct socket_line *line, const char *const *names, size_t count)
{
	size_t need = line_base_capacity();
	char *grown;

	for (size_t i = 0; i < count && i < 32; i++)
		need += strlen(names[i]) + 6; /* quotes, colon, digit, comma */
	need += count ? 20 : 0;
	if (need <= line->cap)
		return 0;
	/* grown once: the names are the configured lines, the same on every sample */
	grown = realloc(line->text, need);
	if (!grown)
		return -ENOMEM;
	line->text = grown;
	line->cap = need;
	return 0;
}

int socket_line_raw_format(struct socket_line *line, const struct sample *s, const struct raw_truth *truth,
			   const char *const *line_names, size_t line_count, unsigned lines)
{
	static const char *const axis_keys[3][2] = { { ",\"ax\":", ",\"mx\":" }, { ",\"ay\":", ",\"my\":" },
						     { ",\"az\":", ",\"mz\":" } };
	char *p;

	if (line_reserve(line) < 0 || line_reserve_lines(line, line_names, line_count) < 0)
		return -ENOMEM;
	/* The members and their order are socket_protocol_build_raw's, then
	 * socket_protocol_raw_add_lines'. */
	p = put_text(line->text, "{\"class\":\"RAW\",\"t\":");
	p = put_real(p, s->t_s, SOCKET_TIME_DECIMALS);
	for (int i = 0; i < 3; i++) {
		p = put_text(p, axis_keys[i][0]);
		p = put_real(p, s->has_accel ? s->accel_mps2[i] : NAN, SOCKET_ANGLE_DECIMALS);
		p = put_text(p, axis_keys[i][1]);
		p = put_real(p, s->has_mag ? s->mag_ut[i] : NAN, SOCKET_ANGLE_DECIMALS);
	}
	p = put_text(p, ",\"saturated\":");
	p = put_integer(p, (int64_t)s->saturated);
	if (s->has_temperature) {
		p = put_text(p, ",\"temp\":");
		p = put_real(p, s->temperature_c, SOCKET_ANGLE_DECIMALS);
	}
	if (truth) {
		p = put_text(p, ",\"true_heading_mag\":");
		p = put_real(p, truth->heading_mag_deg, SOCKET_ANGLE_DECIMALS);
		p = put_text(p, ",\"true_pitch\":");
		p = put_real(p, truth->pitch_deg, SOCKET_ANGLE_DECIMALS);
		p = put_text(p, ",\"true_roll\":");
		p = put_real(p, truth->roll_deg, SOCKET_ANGLE_DECIMALS);
	}
	if (line_count) {
		/* the line names are plain identifiers (config.c): nothing to escape */
		p = put_text(p, ",\"disruptors\":{");
		for (size_t i = 0; i < line_count && i < 32; i++) {
			p = put_text(p, i ? ",\"" : "\"");
			p = put_text(p, line_names[i]);
			p = put_text(p, (lines >> i) & 1u ? "\":1" : "\":0");
		}
		p = put_text(p, "}");
	}
	p = put_text(p, "}\n");
	*p = '\0';
	line->len = (size_t)(p - line->text);
	return 0;
}

void socket_line_free(struct socket_line *line)
{
	free(line->text);
	memset(line, 0, sizeof(*line));
}
