/* sim_noise: counter-based random numbers (see sim_noise.h). */
#include "headingd/sim/sim_noise.h"

#include <math.h>

/* SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer whose
 * output passes BigCrush when fed a counter. */
static uint64_t mix64(uint64_t z)
{
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	return z ^ (z >> 31);
}

uint64_t sim_noise_hash(uint64_t seed, uint64_t index, uint32_t channel)
{
	/* Chain the keys through the mixer so that neighbouring indices or channels do
	 * not give correlated outputs (a plain XOR of the keys would). */
	uint64_t h = mix64(seed + 0x9e3779b97f4a7c15ull);

	h = mix64(h ^ (index + 0x632be59bd9b4e019ull));
	h = mix64(h ^ ((uint64_t)channel * 0x9e3779b97f4a7c15ull + 0x2545f4914f6cdd1dull));
	return h;
}

static double to_open_unit(uint64_t bits)
{
	/* 53 mantissa bits, shifted by half an ulp so 0 and 1 never occur (log(0) below). */
	return ((double)(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double sim_noise_uniform(uint64_t seed, uint64_t index, uint32_t channel)
{
	return to_open_unit(sim_noise_hash(seed, index, channel));
}

double sim_noise_gaussian(uint64_t seed, uint64_t index, uint32_t channel)
{
	uint64_t h = sim_noise_hash(seed, index, channel);
	double u1 = to_open_unit(h);
	double u2 = to_open_unit(mix64(h ^ 0xd1b54a32d192ed03ull));

	return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}
