/* splitmix64.h: a small seeded generator for tests that draw many random inputs, so that a
 * failure reproduces from the seed. */
#ifndef HEADINGD_TESTS_SPLITMIX64_H
#define HEADINGD_TESTS_SPLITMIX64_H

#include <stdint.h>

static inline uint64_t splitmix64_next(uint64_t *state)
{
	uint64_t z = (*state += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

#endif
