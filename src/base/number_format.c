/* number_format: doubles as fixed-point text (include/headingd/base/number_format.h).
 *
 * A finite double is m * 2^e with an integer m < 2^53. Its value times 10^d is then
 * m * 10^d * 2^e: for e >= 0 an integer, for e < 0 the quotient and remainder of
 * m * 10^d by 2^-e, both exact in 128-bit arithmetic (m * 10^17 < 2^110). The remainder
 * against half the divisor decides the rounding, ties to the even digit as glibc's printf
 * does in round-to-nearest. Only the quotient's digits are then written. */
#include "headingd/base/number_format.h"

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static const uint64_t pow10_u64[NUMBER_FORMAT_MAX_DECIMALS + 1] = {
	1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull, 100000000ull,
	1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull, 10000000000000ull,
	100000000000000ull, 1000000000000000ull, 10000000000000000ull, 100000000000000000ull,
};

/* 10^n for n in 0..19 (digits_count's bounds). */
static uint64_t pow10_u64_at(size_t n)
{
	static const uint64_t more[2] = { 1000000000000000000ull, 10000000000000000000ull };

	return n <= NUMBER_FORMAT_MAX_DECIMALS ? pow10_u64[n] : more[n - NUMBER_FORMAT_MAX_DECIMALS - 1];
}

/* The fast path keeps |x| * 10^d below this, so the rounded quotient fits in 64 bits. */
#define SCALED_LIMIT 1e18

/* "00" .. "99": two digits per division. */
static const char digit_pairs[201] =
	"00010203040506070809101112131415161718192021222324252627282930313233343536373839"
	"40414243444546474849505152535455565758596061626364656667686970717273747576777879"
	"8081828384858687888990919293949596979899";

/* How many decimal digits v has (1 for 0). */
static size_t digits_count(uint64_t v)
{
	size_t n = 1;

	while (n < 20 && v >= pow10_u64_at(n))
		n++;
	return n;
}

/* Decimal digits of v, most significant first, at least min_digits (zero-padded), written
 * straight into out from its end (no scratch copy). */
static size_t digits_write(uint64_t v, size_t min_digits, char *out)
{
	size_t len = digits_count(v);

	if (len < min_digits)
		len = min_digits;
	char *p = out + len;
	while (v > UINT32_MAX) {   /* 64-bit divisions only while they are needed */
		unsigned pair = (unsigned)(v % 100u) * 2u;
		v /= 100u;
		*--p = digit_pairs[pair + 1];
		*--p = digit_pairs[pair];
	}
	uint32_t w = (uint32_t)v;
	while (w >= 100u) {
		unsigned pair = (w % 100u) * 2u;
		w /= 100u;
		*--p = digit_pairs[pair + 1];
		*--p = digit_pairs[pair];
	}
	if (w >= 10u) {
		*--p = digit_pairs[w * 2u + 1];
		*--p = digit_pairs[w * 2u];
	} else {
		*--p = (char)('0' + w);
	}
	while (p > out)
		*--p = '0';
	return len;
}

/* round(|x| * 10^d) for a finite x with |x| * 10^d < SCALED_LIMIT. */
static uint64_t scaled_round(uint64_t bits, int d)
{
	unsigned exp_bits = (unsigned)(bits >> 52) & 0x7ffu;
	uint64_t m = bits & ((1ull << 52) - 1u);
	int e;

	if (exp_bits == 0) {
		e = -1074;                 /* subnormal (or zero) */
	} else {
		m |= 1ull << 52;
		e = (int)exp_bits - 1075;
	}
	if (e >= 0)                        /* an integer already; below the limit, so e is small */
		return (m << e) * pow10_u64[d];

	unsigned __int128 p = (unsigned __int128)m * pow10_u64[d];
	int s = -e;
	if (s >= 128)                      /* p < 2^110 < half of 2^s: rounds to 0 */
		return 0;
	uint64_t q = (uint64_t)(p >> s);
	unsigned __int128 r = p & ((((unsigned __int128)1) << s) - 1u);
	unsigned __int128 half = ((unsigned __int128)1) << (s - 1);
	if (r > half || (r == half && (q & 1u)))
		q++;
	return q;
}

/* Four digits of c (< 10000) at out: two pairs, independent of each other. */
static void digits4_write(uint32_t c, char *out)
{
	uint32_t hi = c / 100u, lo = c % 100u;

	memcpy(out, digit_pairs + hi * 2u, 2);
	memcpy(out + 2, digit_pairs + lo * 2u, 2);
}

/* Exactly k digits of v (v < 10^k), zero-padded: a fraction's digits, whose count is known.
 * Cut into groups of four from the right, so that only one division per group is in the
 * chain from v to the last digit (a division per pair made a chain of five for 9 decimals). */
static void digits_write_exact(uint64_t v, size_t k, char *out)
{
	char *p = out + k;

	for (; k >= 4; k -= 4) {
		p -= 4;
		digits4_write((uint32_t)(v % 10000u), p);
		v /= 10000u;
	}
	uint32_t w = (uint32_t)v;   /* fewer than four digits left */
	if (k >= 2) {
		p -= 2;
		memcpy(p, digit_pairs + (w % 100u) * 2u, 2);
		w /= 100u;
		k -= 2;
	}
	if (k)
		*--p = (char)('0' + w);
}

/* The fast path for a finite x within the limit. Inlined with decimals a constant (the
 * callers' usual 6 and 9), the divisions by 10^decimals become multiplications. */
static inline size_t fixed_write(uint64_t bits, int decimals, char *buf)
{
	uint64_t q = scaled_round(bits, decimals);
	uint64_t unit = pow10_u64[decimals];
	size_t n = 0;

	if (bits >> 63)
		buf[n++] = '-';
	n += digits_write(q / unit, 1, buf + n);
	if (decimals > 0) {
		buf[n++] = '.';
		digits_write_exact(q % unit, (size_t)decimals, buf + n);
		n += (size_t)decimals;
	}
	buf[n] = '\0';
	return n;
}

/* |x| * 10^decimals below SCALED_LIMIT (NaN fails too). */
static inline bool fixed_in_range(double x, int decimals)
{
	double limit = SCALED_LIMIT / (double)pow10_u64[decimals];

	return x < limit && x > -limit;
}

size_t number_format_fixed(double x, int decimals, char *buf)
{
	uint64_t bits;

	buf[0] = '\0';
	if (decimals < 0 || decimals > NUMBER_FORMAT_MAX_DECIMALS)
		return 0;
	memcpy(&bits, &x, sizeof(bits));
	if (!fixed_in_range(x, decimals)) {   /* large, infinite or NaN: printf's business */
		int len = snprintf(buf, NUMBER_FORMAT_FIXED_SIZE, "%.*f", decimals, x);
		return len > 0 ? (size_t)len : 0;
	}
	switch (decimals) {
	case 6:
		return fixed_write(bits, 6, buf);
	case 9:
		return fixed_write(bits, 9, buf);
	default:
		return fixed_write(bits, decimals, buf);
	}
}
