/* splitmix64: a small seeded pseudo-random generator (Steele, Lea, Flood 2014), for choices
 * that must repeat from a seed (sample_reservoir) and for tests that draw many random inputs
 * (a failure reproduces from its seed). Not for anything secret. */
#ifndef HEADINGD_SPLITMIX64_H
#define HEADINGD_SPLITMIX64_H

#include <stdint.h>

static inline uint64_t splitmix64_next(uint64_t *state)
{
	uint64_t z = (*state += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

#endif
