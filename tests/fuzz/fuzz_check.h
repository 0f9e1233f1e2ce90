/* fuzz_check: what every fuzz target shares.
 *
 * Each tests/fuzz/fuzz_<target>.c defines LLVMFuzzerTestOneInput(). It is linked two ways:
 * with libFuzzer (clang -fsanitize=fuzzer, the HEADINGD_FUZZ build) to search for inputs, and
 * with replay_main.c (any compiler, the normal build) to replay the seed corpus as a test.
 *
 * Beyond "does not crash under ASan/UBSan", the targets check properties a parser must keep
 * (a documented return code, an error message whenever it fails, output that round-trips);
 * FUZZ_REQUIRE aborts on a broken one so both drivers report it as a crash with the input. */
#ifndef HEADINGD_FUZZ_CHECK_H
#define HEADINGD_FUZZ_CHECK_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_REQUIRE(cond, ...)                                                           \
	do {                                                                              \
		if (!(cond)) {                                                            \
			fprintf(stderr, "%s:%d: property broken: %s: ", __FILE__, __LINE__, #cond); \
			fprintf(stderr, __VA_ARGS__);                                     \
			fputc('\n', stderr);                                              \
			abort();                                                          \
		}                                                                         \
	} while (0)

/* HEADINGD_FUZZ_VERBOSE=1 makes the targets say what the parser made of each input (for
 * curating the corpus: a seed should reach the accepting path too). */
static inline int fuzz_verbose(void)
{
	static int verbose = -1;

	if (verbose < 0)
		verbose = getenv("HEADINGD_FUZZ_VERBOSE") != NULL;
	return verbose;
}

#define FUZZ_NOTE(...)                                                                    \
	do {                                                                              \
		if (fuzz_verbose()) {                                                     \
			fprintf(stderr, "  ");                                            \
			fprintf(stderr, __VA_ARGS__);                                     \
			fputc('\n', stderr);                                              \
		}                                                                         \
	} while (0)

/* The input as a NUL-terminated string in a buffer of exactly size + 1 bytes (so ASan sees
 * any read past the terminator). Embedded NULs stay: the parser sees the text up to the first
 * one, as it would from a C string. Caller frees. */
static inline char *fuzz_cstring(const uint8_t *data, size_t size)
{
	char *s = malloc(size + 1);

	if (!s)
		abort();
	if (size)
		memcpy(s, data, size);
	s[size] = '\0';
	return s;
}

/* The input in a buffer of exactly size bytes, no terminator: for parsers that take
 * (text, len) and promise not to need one. Never NULL (malloc(0) may be). Caller frees. */
static inline char *fuzz_exact(const uint8_t *data, size_t size)
{
	char *s = malloc(size ? size : 1);

	if (!s)
		abort();
	if (size)
		memcpy(s, data, size);
	return s;
}

#endif
