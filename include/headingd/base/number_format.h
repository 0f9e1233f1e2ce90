/* number_format: a double as fixed-point decimal text, the same characters printf("%.*f")
 * prints (glibc, the default round-to-nearest mode), without printf's cost.
 *
 * The value is rounded exactly: from its binary mantissa and exponent, not from a scaled
 * double, so a value near a rounding boundary goes the way printf sends it (an exact tie
 * to the even last digit). Negative values that round to zero keep their sign ("-0.000"),
 * as printf does; NaN and infinities print as printf prints them ("nan", "-nan", "inf",
 * "-inf"): callers that need another spelling (JSON null) test isfinite() first.
 * Values whose scaled magnitude reaches 1e18 are handed to snprintf (rare, still exact).
 * Pure: no allocation, no globals. */
#ifndef HEADINGD_NUMBER_FORMAT_H
#define HEADINGD_NUMBER_FORMAT_H

#include <stddef.h>

/* Decimals accepted (printf's precision for %f). */
#define NUMBER_FORMAT_MAX_DECIMALS 17
/* Room that every double at any accepted precision fits in, with the NUL:
 * sign, 309 integer digits, the point, the decimals. */
#define NUMBER_FORMAT_FIXED_SIZE 330

/* Write x with decimals (0..NUMBER_FORMAT_MAX_DECIMALS) digits after the point into buf,
 * NUL-terminated; buf must hold NUMBER_FORMAT_FIXED_SIZE bytes. Returns the length without
 * the NUL (0 for decimals out of range, with buf ""). */
size_t number_format_fixed(double x, int decimals, char *buf);

#endif
