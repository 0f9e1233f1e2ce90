/* number_parse: the exact double of a plain decimal number, without strtod's cost.
 *
 * Accepts [-+]digits[.digits][(e|E)[-+]digits] and nothing else (no spaces, hex, inf, nan).
 * When the digits without leading zeros fit in 2^53 and the power of ten that scales them is
 * at most 22 (what `headingd record`'s %.9g and %.6f always give), both are exact doubles and
 * one IEEE multiplication or division rounds correctly: the result is the one strtod
 * returns (round to nearest). Anything else returns false and the caller falls back to
 * strtod. Pure. */
#ifndef HEADINGD_NUMBER_PARSE_H
#define HEADINGD_NUMBER_PARSE_H

#include <stdbool.h>
#include <stddef.h>

/* s[0..n) (need not be NUL-terminated) into *out: true when converted, false when the text
 * is not a plain decimal in the exact range (then *out is untouched). out NULL: only whether
 * it would convert (a checking pass, without the conversion's division). */
bool number_parse_fast(const char *s, size_t n, double *out);
/* The same for the number at the start of s[0..n): the length of the longest text of the
 * grammar there, with its value in *out (out NULL: not converted); the caller judges what
 * follows (a CSV's comma). 0 when there is none or it is outside the exact range (*out then
 * untouched): the caller asks strtod about the whole field. */
size_t number_parse_prefix(const char *s, size_t n, double *out);

#endif
