/* publish_heading_tool: publish a deterministic series of synthetic headingd.heading_t
 * messages through lcm_publisher, so subscribers (tools/subscribe_heading_tool,
 * tools/examples/subscribe_heading.py, your own) can be checked without a sensor or the daemon.
 *
 *   publish_heading_tool [--url URL] [--channel CH] [--count N] [--interval S]
 *
 * Message i (0-based) carries, exactly:
 *   utime = 1700000000000000 + i, heading_mag = fmod(37.5 * i, 360) + 0.125,
 *   heading_true = heading_mag + 2.5 and heading_grid = heading_true - 1.25 for even i,
 *   NaN (no location) for odd i; declination 2.5 / convergence 1.25 (NaN for odd i);
 *   pitch = -1.5 * i, roll = 0.25 * i, field = 48 + i / 64, dip = 66.5,
 *   valid = (i % 3 == 0), reject = valid ? 0 : 1 << (i % 9), age_us = valid ? 0 : 1000 * i.
 * tests/e2e/test_lcm_python.sh recomputes these to check both subscribers field by field. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/publish/lcm/lcm_publisher.h"

static double monotonic_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void usage(FILE *f)
{
	fprintf(f, "usage: publish_heading_tool [--url URL] [--channel CHANNEL] [--count N] [--interval S]\n"
		   "  defaults: --url $LCM_DEFAULT_URL or %s, --channel %s, --count 10, --interval 0.1\n",
		LCM_PUBLISHER_DEFAULT_URL, LCM_PUBLISHER_DEFAULT_CHANNEL);
}

static void synthetic(long i, struct heading_output *out)
{
	memset(out, 0, sizeof(*out));
	bool located = i % 2 == 0;
	out->heading_mag_deg = fmod(37.5 * (double)i, 360.0) + 0.125;
	out->declination_deg = located ? 2.5 : NAN;
	out->convergence_deg = located ? 1.25 : NAN;
	out->heading_true_deg = located ? out->heading_mag_deg + 2.5 : NAN;
	out->heading_grid_deg = located ? out->heading_true_deg - 1.25 : NAN;
	out->pitch_deg = -1.5 * (double)i;
	out->roll_deg = 0.25 * (double)i;
	out->field_ut = 48.0 + (double)i / 64.0;
	out->dip_deg = 66.5;
	out->valid = i % 3 == 0;
	out->reject = out->valid ? 0u : 1u << (i % 9);
	out->age_s = out->valid ? 0.0 : 1e-3 * (double)i;
}

int main(int argc, char **argv)
{
	struct lcm_publisher_config cfg;
	lcm_publisher_config_defaults(&cfg);
	const char *env_url = getenv("LCM_DEFAULT_URL");
	if (env_url && *env_url)
		snprintf(cfg.url, sizeof(cfg.url), "%s", env_url);
	long count = 10;
	double interval_s = 0.1;
	for (int a = 1; a < argc; a++) {
		const char *arg = argv[a];
		const char *val = a + 1 < argc ? argv[a + 1] : NULL;
		if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
			usage(stdout);
			return 0;
		}
		if (!val) {
			usage(stderr);
			return 2;
		}
		a++;
		if (strcmp(arg, "--url") == 0)
			snprintf(cfg.url, sizeof(cfg.url), "%s", val);
		else if (strcmp(arg, "--channel") == 0)
			snprintf(cfg.channel, sizeof(cfg.channel), "%s", val);
		else if (strcmp(arg, "--count") == 0)
			count = strtol(val, NULL, 10);
		else if (strcmp(arg, "--interval") == 0)
			interval_s = strtod(val, NULL);
		else {
			usage(stderr);
			return 2;
		}
	}
	if (count < 0 || !(interval_s >= 0.0)) {
		usage(stderr);
		return 2;
	}
	cfg.publish_raw = false;
	struct lcm_publisher pub;
	struct error_info err;
	error_info_clear(&err);
	if (lcm_publisher_init(&pub, &cfg, monotonic_s(), &err) < 0) {
		fprintf(stderr, "publish_heading_tool: %s\n", err.text);
		return 1;
	}
	for (long i = 0; i < count; i++) {
		struct heading_output out;
		synthetic(i, &out);
		if (lcm_publisher_publish_heading(&pub, &out, 1700000000000000LL + i) < 0)
			fprintf(stderr, "publish_heading_tool: publish %ld failed\n", i);
		if (interval_s > 0.0 && i + 1 < count) {
			struct timespec ts = { (time_t)interval_s,
					       (long)((interval_s - floor(interval_s)) * 1e9) };
			while (nanosleep(&ts, &ts) < 0 && errno == EINTR) {
			}
		}
	}
	printf("published %lu, errors %lu\n", pub.counters.published, pub.counters.publish_errors);
	lcm_publisher_close(&pub);
	return pub.counters.publish_errors == 0 ? 0 : 1;
}
