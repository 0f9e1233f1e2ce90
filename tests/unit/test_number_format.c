/* test_number_format: number_format_fixed against glibc's printf("%.*f"), the ground truth
 * it promises to reproduce character for character: random doubles over every binade that
 * the fast path handles and beyond it (large values go to the fallback), both signs, every
 * precision 0..17; values on and next to rounding ties (k + 0.5) / 10^d and their
 * neighbours one ulp away; zero, -0, subnormals, the fast path's limit, NaN and infinities;
 * and a precision out of range. Tolerance: none (the same text). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/base/splitmix64.h"
#include "headingd/base/number_format.h"

static unsigned long mismatches;

static void compare(double x, int d)
{
	char want[NUMBER_FORMAT_FIXED_SIZE], got[NUMBER_FORMAT_FIXED_SIZE];
	int wlen = snprintf(want, sizeof(want), "%.*f", d, x);
	size_t glen = number_format_fixed(x, d, got);

	if ((size_t)wlen != glen || strcmp(want, got) != 0) {
		if (mismatches++ < 20)
			fprintf(stderr, "%%.%df of %a: printf '%s', number_format '%s'\n", d, x, want, got);
	}
}

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static uint64_t rng_next(void)
{
	return splitmix64_next(&rng_state);
}

int main(void)
{
	unsigned long compared = 0;

	/* random bit patterns: every exponent, so subnormals, huge values, NaNs and infinities too */
	for (int i = 0; i < 200000; i++) {
		uint64_t bits = rng_next();
		double x;
		memcpy(&x, &bits, sizeof(x));
		compare(x, (int)(rng_next() % (NUMBER_FORMAT_MAX_DECIMALS + 1)));
		compared++;
	}
	/* the magnitudes replay prints (1e-12 .. 1e12), every precision */
	for (int i = 0; i < 300000; i++) {
		double mag = pow(10.0, -12.0 + 24.0 * (double)(rng_next() >> 11) / 9007199254740992.0);
		double x = (rng_next() & 1u) ? -mag : mag;
		compare(x, i % (NUMBER_FORMAT_MAX_DECIMALS + 1));
		compared++;
	}
	/* rounding boundaries: (k + 0.5) / 10^d and one ulp either side; exact ties when the
	 * boundary is a binary fraction (k + 0.5 with d = 0, 0.125 with d = 2, ...) */
	for (int d = 0; d <= 9; d++) {
		for (int i = 0; i < 20000; i++) {
			double k = (double)(rng_next() % 100000000u);
			double b = (k + 0.5) / pow(10.0, d);
			double xs[3] = { nextafter(b, -INFINITY), b, nextafter(b, INFINITY) };
			for (int j = 0; j < 3; j++) {
				compare(xs[j], d);
				compare(-xs[j], d);
				compared += 2;
			}
		}
	}
	for (int d = 0; d <= NUMBER_FORMAT_MAX_DECIMALS; d++) {
		static const double specials[] = { 0.0, -0.0, 0.5, 1.5, 2.5, -2.5, 0.125, 0.375, 1e-320, -4.9e-324,
						   2.2250738585072014e-308, 9007199254740993.0, 1e17, 1e18, 9.99e17,
						   1.8e19, 1e300, -1.7976931348623157e308, 359.99999999995 };
		for (size_t i = 0; i < sizeof(specials) / sizeof(specials[0]); i++) {
			compare(specials[i], d);
			compare(nextafter(specials[i], INFINITY), d);
			compare(nextafter(specials[i], -INFINITY), d);
			compared += 3;
		}
		/* the fast path's limit, 1e18 / 10^d, and either side of it */
		double lim = 1e18 / pow(10.0, d);
		compare(lim, d);
		compare(nextafter(lim, 0.0), d);
		compare(-nextafter(lim, 0.0), d);
		compare(NAN, d);
		compare(-NAN, d);
		compare(INFINITY, d);
		compare(-INFINITY, d);
		compared += 7;
	}
	CHECK_MSG(mismatches == 0, "%lu of %lu values differ from printf", mismatches, compared);

	char buf[NUMBER_FORMAT_FIXED_SIZE] = "x";
	CHECK_INT_EQ(number_format_fixed(1.0, -1, buf), 0);
	CHECK(buf[0] == '\0');
	CHECK_INT_EQ(number_format_fixed(1.0, NUMBER_FORMAT_MAX_DECIMALS + 1, buf), 0);
	/* the longest text fits the promised size */
	CHECK_INT_EQ(number_format_fixed(-1.7976931348623157e308, NUMBER_FORMAT_MAX_DECIMALS, buf),
		     1 + 309 + 1 + NUMBER_FORMAT_MAX_DECIMALS);
	printf("%lu values compared with printf\n", compared);
	return check_exit();
}
