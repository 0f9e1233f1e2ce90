/* test_number_parse: number_parse_fast against glibc's strtod, the ground truth: on
 * every text it converts, the double is bit-for-bit strtod's and strtod consumes the whole
 * text; texts outside its grammar or exact range are declined (the caller then uses
 * strtod), and asked without an output (the checking pass) it answers the same. Inputs:
 * random doubles printed as the recorder writes them (%.9g, %.6f) and at other precisions
 * (%.15g, %.17g, %e), plain integers, hand-picked edge cases. No tolerance: the same bits. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/base/splitmix64.h"
#include "headingd/base/number_parse.h"

static unsigned long converted, declined, wrong;

static void compare(const char *text)
{
	double got = 0.0;
	char *end;
	double want = strtod(text, &end);

	bool would = number_parse_fast(text, strlen(text), NULL);   /* the checking pass's question */
	if (!number_parse_fast(text, strlen(text), &got)) {
		declined++;
		wrong += would;
		return;
	}
	wrong += !would;
	converted++;
	if (*end != '\0' || memcmp(&got, &want, sizeof(got)) != 0) {
		if (wrong++ < 20)
			fprintf(stderr, "'%s': fast %a, strtod %a (rest '%s')\n", text, got, want, end);
	}
}

static uint64_t rng_state = 14;

static uint64_t rng_next(void)
{
	return splitmix64_next(&rng_state);
}

int main(void)
{
	char text[128];

	for (int i = 0; i < 400000; i++) {
		double mag = pow(10.0, -8.0 + 16.0 * (double)(rng_next() >> 11) / 9007199254740992.0);
		double x = (rng_next() & 1u) ? -mag : mag;
		switch (i % 7) {
		case 0: snprintf(text, sizeof(text), "%.9g", x); break;
		case 1: snprintf(text, sizeof(text), "%.6f", x); break;
		case 2: snprintf(text, sizeof(text), "%.15g", x); break;
		case 3: snprintf(text, sizeof(text), "%.17g", x); break;
		case 4: snprintf(text, sizeof(text), "%.3e", x); break;
		case 5: snprintf(text, sizeof(text), "%.12g", x); break;
		default: snprintf(text, sizeof(text), "%.1f", x); break;
		}
		compare(text);
	}
	for (int i = 0; i < 100000; i++) {
		snprintf(text, sizeof(text), "%llu", (unsigned long long)(rng_next() >> (rng_next() % 64)));
		compare(text);
	}
	static const char *const edges[] = {
		"0", "-0", "+0", "0.0", "-0.000000", "00012.5000", "1.", ".5", "-.5", "1e5", "1E+5", "1e-22",
		"1e22", "1e23", "9007199254740992", "9007199254740993", "0.1", "0.30000000000000004",
		"123456789012345678901", "1e", "1e+", "", "-", ".", "e5", "1.2.3", "1,5", " 1", "1 ", "inf",
		"nan", "-nan", "0x1p3", "1e-400", "4.9e-324", "1e308", "1e99999", "12345678901234567e-30",
		"0.000000000000000000000000000001", "1000000000000000000000000e-3",
	};
	for (size_t i = 0; i < sizeof(edges) / sizeof(edges[0]); i++)
		compare(edges[i]);
	CHECK_MSG(wrong == 0, "%lu of %lu converted texts differ from strtod", wrong, converted);
	/* the recorder's texts all take the fast path (what makes it worth having) */
	unsigned long before = declined;
	for (int i = 0; i < 10000; i++) {
		double x = ((double)(rng_next() >> 11) / 9007199254740992.0 - 0.5) * 200.0;
		if (i % 2)
			snprintf(text, sizeof(text), "%.9g", x);
		else
			snprintf(text, sizeof(text), "%.6f", x);
		compare(text);
	}
	CHECK_INT_EQ(declined - before, 0);
	/* declined: not plain decimals, or beyond the exact range */
	double v = 42.0;
	CHECK(!number_parse_fast("inf", 3, &v) && !number_parse_fast("1e23", 4, &v) &&
	      !number_parse_fast(" 1", 2, &v) && !number_parse_fast("9007199254740993", 16, &v) && v == 42.0);
	/* n bounds the text: the rest of a CSV line is not read */
	CHECK(number_parse_fast("2.5,7", 3, &v) && v == 2.5);
	/* digits are read eight and four at a time: random texts of digits and their neighbours
	 * in ASCII ('/' 0x2F, ':' 0x3A, and bytes that differ from a digit in one bit), every
	 * length to 24, so that a non-digit sits at each place of a group; an accepted text must
	 * still be strtod's whole text and bits */
	static const char alphabet[] = "0123456789012345678901234567890123456789/:.-e\x10\xb0pqy";
	unsigned long random_converted = converted;
	for (int i = 0; i < 300000; i++) {
		size_t len = 1 + rng_next() % 24;
		for (size_t k = 0; k < len; k++)
			text[k] = alphabet[rng_next() % (sizeof(alphabet) - 1)];
		text[len] = '\0';
		compare(text);
	}
	CHECK_MSG(converted - random_converted > 30000, "only %lu random texts converted", converted - random_converted);
	CHECK_INT_EQ(wrong, 0);
	printf("%lu converted, %lu declined\n", converted, declined);
	return check_exit();
}
