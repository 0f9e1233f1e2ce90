/* number_parse: plain decimals to doubles exactly (include/headingd/base/number_parse.h).
 *
 * The classic fast path of correctly rounded decimal conversion: a decimal d * 10^k with an
 * integer d <= 2^53 and |k| <= 22 has both d and 10^|k| exactly representable, so
 * d * 10^k (or d / 10^-k) is a single correctly rounded operation, the nearest double, which
 * is what strtod gives too. Everything outside that is left to strtod. */
#include "headingd/base/number_parse.h"

#include <stdint.h>

static const double pow10_exact[23] = {
	1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
	1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

#define MANTISSA_EXACT_MAX (1ull << 53)

/* A run of digits: where it ends, and the value so far. */
struct digit_run {
	const char *end;
	uint64_t value;
};

/* Digits from p on (to at most end, and at most 20 of them) appended to value (leading zeros
 * count, and leave it at 0). Index and value stay in locals: through pointers, every char
 * read (which may alias any store) kept them in memory. */
static inline struct digit_run digits_read(const char *p, const char *end, uint64_t value)
{
	const char *limit = end - p > 20 ? p + 20 : end;

	while (p < limit && (unsigned)(*p - '0') < 10u) {
		value = value * 10u + (uint64_t)(*p - '0');
		p++;
	}
	return (struct digit_run){ p, value };
}

size_t number_parse_prefix(const char *s, size_t n, double *out)
{
	const char *p = s, *end = s + n;
	bool negative = false;
	int scale = 0;         /* decimal exponent of the last digit */

	if (p < end && (*p == '-' || *p == '+'))
		negative = *p++ == '-';
	struct digit_run run = digits_read(p, end, 0);
	long digits = run.end - p;
	p = run.end;
	if (p < end && *p == '.') {
		run = digits_read(p + 1, end, run.value);
		scale = -(int)(run.end - (p + 1));
		digits -= scale;
		p = run.end;
	}
	/* 19 digits always fit in 64 bits; more (leading zeros or not) are strtod's business */
	if (digits == 0 || digits > 19)
		return 0;
	uint64_t d = run.value;
	if (p < end && (*p == 'e' || *p == 'E')) {
		bool exp_negative = false;

		p++;
		if (p < end && (*p == '-' || *p == '+'))
			exp_negative = *p++ == '-';
		struct digit_run e = digits_read(p, end, 0);
		if (e.end == p || e.end - p > 4)
			return 0;
		scale += exp_negative ? -(int)e.value : (int)e.value;
		p = e.end;
	}
	if (d > MANTISSA_EXACT_MAX || (d != 0 && (scale < -22 || scale > 22)))
		return 0;
	if (out) {
		double v = (double)d;
		if (d != 0)
			v = scale < 0 ? v / pow10_exact[-scale] : v * pow10_exact[scale];
		*out = negative ? -v : v;
	}
	return (size_t)(p - s);
}

bool number_parse_fast(const char *s, size_t n, double *out)
{
	return n > 0 && number_parse_prefix(s, n, out) == n;
}
