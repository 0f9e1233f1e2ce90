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

static bool is_digit(char c)
{
	return c >= '0' && c <= '9';
}

bool number_parse_fast(const char *s, size_t n, double *out)
{
	size_t i = 0;
	bool negative = false;
	uint64_t d = 0;
	int digits = 0;        /* significant digits in d (after leading zeros) */
	int scale = 0;         /* decimal exponent of d's last digit */
	bool any = false;

	if (i < n && (s[i] == '-' || s[i] == '+'))
		negative = s[i++] == '-';
	for (; i < n && is_digit(s[i]); i++) {
		any = true;
		if (d == 0 && s[i] == '0')
			continue;
		if (++digits > 19)
			return false;
		d = d * 10u + (uint64_t)(s[i] - '0');
	}
	if (i < n && s[i] == '.') {
		for (i++; i < n && is_digit(s[i]); i++) {
			any = true;
			scale--;
			if (d == 0 && s[i] == '0')
				continue;
			if (++digits > 19)
				return false;
			d = d * 10u + (uint64_t)(s[i] - '0');
		}
	}
	if (!any)
		return false;
	if (i < n && (s[i] == 'e' || s[i] == 'E')) {
		bool exp_negative = false;
		int e = 0, exp_digits = 0;

		i++;
		if (i < n && (s[i] == '-' || s[i] == '+'))
			exp_negative = s[i++] == '-';
		for (; i < n && is_digit(s[i]); i++) {
			if (++exp_digits > 4)
				return false;
			e = e * 10 + (s[i] - '0');
		}
		if (exp_digits == 0)
			return false;
		scale += exp_negative ? -e : e;
	}
	if (i != n || d > MANTISSA_EXACT_MAX)
		return false;
	double v = (double)d;
	if (d != 0) {
		if (scale < -22 || scale > 22)
			return false;
		v = scale < 0 ? v / pow10_exact[-scale] : v * pow10_exact[scale];
	}
	*out = negative ? -v : v;
	return true;
}
