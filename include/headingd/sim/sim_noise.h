/* sim_noise: a counter-based (stateless) random number source for the simulator.
 *
 * Every value is a pure function of (seed, index, channel): the simulator derives the
 * noise of a sample from the sample's time, so results never depend on how often or in
 * what order the world is evaluated. The mixer is SplitMix64's finaliser applied to a
 * combination of the three keys (statistically good enough for sensor noise; not for
 * cryptography). */
#ifndef HEADINGD_SIM_NOISE_H
#define HEADINGD_SIM_NOISE_H

#include <stdint.h>

/* 64 well-mixed bits for the key (seed, index, channel). */
uint64_t sim_noise_hash(uint64_t seed, uint64_t index, uint32_t channel);

/* Uniform in the open interval (0, 1). */
double sim_noise_uniform(uint64_t seed, uint64_t index, uint32_t channel);

/* Standard normal N(0, 1) (Box-Muller on two independent uniforms of the same key). */
double sim_noise_gaussian(uint64_t seed, uint64_t index, uint32_t channel);

#endif
