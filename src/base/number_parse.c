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

/* Digits from s[*i] on into *d: how many (leading zeros count, and leave *d at 0). */
static int digits_read(const char *s, size_t n, size_t *i, uint64_t *d)
{
	size_t start = *i;
	uint64_t v = *d;

	while (*i < n && (unsigned)(s[*i] - '0') < 10u && *i - start < 20) {
		v = v * 10u + (uint64_t)(s[*i] - '0');
		(*i)++;
	}
	*d = v;
	return (int)(*i - start);
}

bool number_parse_fast(const char *s, size_t n, double *out)
{
	size_t i = 0;
	bool negative = false;
	uint64_t d = 0;
	int scale = 0;         /* decimal exponent of d's last digit */

	if (i < n && (s[i] == '-' || s[i] == '+'))
		negative = s[i++] == '-';
	int int_digits = digits_read(s, n, &i, &d), frac_digits = 0;
	if (i < n && s[i] == '.') {
		i++;
		frac_digits = digits_read(s, n, &i, &d);
		scale = -frac_digits;
	}
	/* 19 digits always fit in 64 bits; more (leading zeros or not) are strtod's business */
	if (int_digits + frac_digits == 0 || int_digits + frac_digits > 19)
		return false;
	if (i < n && (s[i] == 'e' || s[i] == 'E')) {
		bool exp_negative = false;
		uint64_t e = 0;

		i++;
		if (i < n && (s[i] == '-' || s[i] == '+'))
			exp_negative = s[i++] == '-';
		int exp_digits = digits_read(s, n, &i, &e);
		if (exp_digits == 0 || exp_digits > 4)
			return false;
		scale += exp_negative ? -(int)e : (int)e;
	}
	if (i != n || d > MANTISSA_EXACT_MAX || (d != 0 && (scale < -22 || scale > 22)))
		return false;
	if (!out)   /* only asked whether it converts */
		return true;
	double v = (double)d;
	if (d != 0)
		v = scale < 0 ? v / pow10_exact[-scale] : v * pow10_exact[scale];
	*out = negative ? -v : v;
	return true;
}
