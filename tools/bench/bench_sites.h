/* bench_sites: the three sites every bench runs at (the brief's): a mid-latitude field
 * (51 uT, inclination 66 deg), a near-equatorial one (42 uT, -13 deg) and a weak, steep
 * southern one (25 uT, -65 deg). One table, so that the benches' rows compare. */
#ifndef HEADINGD_BENCH_SITES_H
#define HEADINGD_BENCH_SITES_H

#include <stddef.h>

struct bench_field_site {
	const char *name;              /* "51/66": total field uT / inclination deg */
	double field_ut, inclination_deg;
};

static const struct bench_field_site bench_field_sites[] = {
	{ "51/66", 51.0, 66.0 },
	{ "42/-13", 42.0, -13.0 },
	{ "25/-65", 25.0, -65.0 },
};

#define BENCH_FIELD_SITE_COUNT (sizeof(bench_field_sites) / sizeof(bench_field_sites[0]))

#endif
