/* stuck_detector: the rule on hand-made sequences, and the evidence for its threshold
 * through the real driver and the simulator at datasheet noise (no stuck verdict in
 * 20000 live readings on every magnetometer range; a frozen part is caught within
 * N + 1 readings and released by the first live one). */
#include <stdio.h>
#include <string.h>

#include "check.h"

#include "headingd/sensor/bus.h"
#include "headingd/sensor/lsm303.h"
#include "headingd/sim/sim_lsm303.h"
#include "headingd/sensor/stuck_detector.h"

static void test_rule(void)
{
	struct stuck_detector d;
	struct stuck_detector_config cfg;
	const int16_t a[3] = { 100, -200, 300 }, b[3] = { 100, -200, 301 };
	unsigned n = STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL;

	stuck_detector_init(&d, NULL);
	CHECK_INT_EQ(d.config.max_identical[STUCK_SENSOR_MAG], 15);
	CHECK_INT_EQ(d.config.max_identical[STUCK_SENSOR_ACCEL], 0);
	/* Alternating readings: never. */
	for (int i = 0; i < 1000; i++)
		CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_MAG, i % 2 ? a : b));
	/* The vector read n times: not yet; n + 1 times: stuck. */
	CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_MAG, b));
	for (unsigned i = 0; i < n; i++)
		CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_MAG, a));
	CHECK(!stuck_detector_any(&d));
	CHECK(stuck_detector_feed(&d, STUCK_SENSOR_MAG, a));
	CHECK(stuck_detector_any(&d));
	CHECK_INT_EQ(d.episodes, 1);
	for (int i = 0; i < 100; i++)
		CHECK(stuck_detector_feed(&d, STUCK_SENSOR_MAG, a));
	CHECK_INT_EQ(d.episodes, 1);
	/* One live reading releases it. */
	CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_MAG, b));
	CHECK(!stuck_detector_any(&d));
	/* The accelerometer is not judged by default ... */
	for (int i = 0; i < 1000; i++)
		CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_ACCEL, a));
	/* ... but can be; and reset forgets the run, keeping the episode count. */
	stuck_detector_config_defaults(&cfg);
	cfg.max_identical[STUCK_SENSOR_ACCEL] = 3;
	stuck_detector_init(&d, &cfg);
	for (int i = 0; i < 3; i++)
		CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_ACCEL, a));
	CHECK(stuck_detector_feed(&d, STUCK_SENSOR_ACCEL, a));
	CHECK_INT_EQ(d.episodes, 1);
	stuck_detector_reset(&d);
	CHECK(!stuck_detector_any(&d));
	CHECK_INT_EQ(d.episodes, 1);
	CHECK(!stuck_detector_feed(&d, STUCK_SENSOR_ACCEL, a));
	CHECK(strcmp(stuck_sensor_name(STUCK_SENSOR_MAG), "magnetometer") == 0);
	CHECK(strcmp(stuck_sensor_name(STUCK_SENSOR_ACCEL), "accelerometer") == 0);
}

/* Whole samples: only new, unsaturated readings count. */
static void test_feed_sample(void)
{
	struct stuck_detector d;
	struct sample s;
	unsigned n = STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL;

	memset(&s, 0, sizeof(s));
	s.mag_raw[0] = -4096;
	s.mag_raw[1] = -4096;
	s.mag_raw[2] = -4096;
	s.accel_raw[2] = 1000;
	stuck_detector_init(&d, NULL);
	/* A clipped magnetometer repeats its overflow code: not stuck. */
	s.saturated = SAMPLE_SAT_MAG_X | SAMPLE_SAT_MAG_Y | SAMPLE_SAT_MAG_Z;
	for (unsigned i = 0; i < 10 * n; i++)
		CHECK(!stuck_detector_feed_sample(&d, &s, true, true));
	/* A held (not new) reading does not count either. */
	s.saturated = 0;
	CHECK(!stuck_detector_feed_sample(&d, &s, true, true));
	for (unsigned i = 0; i < 10 * n; i++)
		CHECK(!stuck_detector_feed_sample(&d, &s, true, false));
	/* New and unsaturated: the n-th repeat is stuck. */
	for (unsigned i = 1; i < n; i++)
		CHECK(!stuck_detector_feed_sample(&d, &s, true, true));
	CHECK(stuck_detector_feed_sample(&d, &s, true, true));
	/* A saturated reading in the middle of a frozen run leaves it stuck. */
	s.saturated = SAMPLE_SAT_MAG_X;
	s.mag_raw[0] = 2047;
	CHECK(stuck_detector_feed_sample(&d, &s, true, true));
	s.saturated = 0;
	CHECK(!stuck_detector_feed_sample(&d, &s, true, true));
}

/* Live readings of a static part through the driver: the longest run of repeats, and the
 * detector's verdicts; then a 1 s STUCK window. */
static void run_part(enum sim_part part, double mag_range_gauss, unsigned *longest_run, unsigned *false_alarms,
		     unsigned *caught_after, unsigned *released_after)
{
	struct sim_params p;
	struct lsm303_settings settings;
	struct sim_lsm303 *sim;
	struct stuck_detector d;
	struct error_info err;
	struct lsm303 dev;
	struct sample s;
	struct bus bus;
	unsigned run = 0, fresh = 0, in_fault = 0, after_fault = 0;
	const int readings = 20000;
	double t = 0.0;

	*longest_run = *false_alarms = 0;
	*caught_after = *released_after = ~0u;
	sim_params_defaults(&p);
	p.part = part;
	p.heading_deg = 40.0;
	p.fault = SIM_FAULT_STUCK;
	p.fault_duration_s = 1.0;
	lsm303_settings_defaults(&settings);
	settings.mag_range_gauss = mag_range_gauss;
	settings.mag_odr_hz = part == SIM_PART_LSM303AGR ? 100.0 : 75.0;
	/* The window opens after the live readings. */
	p.fault_start_s = (readings + 10) / settings.mag_odr_hz;
	sim = sim_lsm303_create(&p, SIM_CLOCK_VIRTUAL);
	sim_lsm303_bus(sim, &bus);
	CHECK_INT_EQ(lsm303_open(&dev, &bus, &settings, &err), 0);
	stuck_detector_init(&d, NULL);
	while (fresh < (unsigned)readings + 200) {
		int16_t prev[3];
		bool was_stuck;

		t += 1.0 / settings.mag_odr_hz;
		sim_lsm303_set_time(sim, t);
		memcpy(prev, dev.last.mag_raw, sizeof(prev));
		if (lsm303_sample_read(&dev, &s, &err) < 0 || !(dev.fresh & LSM303_FRESH_MAG))
			continue;
		fresh++;
		was_stuck = stuck_detector_any(&d);
		if (stuck_detector_feed(&d, STUCK_SENSOR_MAG, s.mag_raw) && t < p.fault_start_s)
			(*false_alarms)++;
		if (t < p.fault_start_s) {
			run = fresh > 1 && !memcmp(prev, s.mag_raw, sizeof(prev)) ? run + 1 : 0;
			if (run > *longest_run)
				*longest_run = run;
		} else if (t < p.fault_start_s + p.fault_duration_s) {
			in_fault++;
			if (stuck_detector_any(&d) && *caught_after == ~0u)
				*caught_after = in_fault;
		} else {
			after_fault++;
			if (was_stuck && !stuck_detector_any(&d) && *released_after == ~0u)
				*released_after = after_fault;
		}
	}
	bus_close(&bus);
	sim_lsm303_destroy(sim);
}

static void test_evidence(void)
{
	static const struct {
		enum sim_part part;
		double range_gauss;
	} cases[] = {
		{ SIM_PART_LSM303DLHC, 1.3 }, { SIM_PART_LSM303DLHC, 1.9 }, { SIM_PART_LSM303DLHC, 4.0 },
		{ SIM_PART_LSM303DLHC, 8.1 }, { SIM_PART_LSM303AGR, 50.0 },
	};

	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		unsigned longest, alarms, caught, released;

		run_part(cases[i].part, cases[i].range_gauss, &longest, &alarms, &caught, &released);
		printf("%s %.1f gauss: longest run of repeated live readings %u in 20000, false alarms %u, "
		       "stuck caught after %u frozen readings, released after %u\n",
		       sim_part_name(cases[i].part), cases[i].range_gauss, longest, alarms, caught, released);
		/* Margin: chance repeats stay at a third of the threshold or below. */
		CHECK_MSG(longest <= STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL / 3, "longest run %u", longest);
		CHECK_INT_EQ(alarms, 0);
		/* Frozen: caught once the vector was read N + 1 times (the first frozen reading
		 * may still be live), released by the first live reading. */
		CHECK_MSG(caught <= STUCK_DETECTOR_DEFAULT_MAG_MAX_IDENTICAL + 1, "caught after %u", caught);
		CHECK_INT_EQ(released, 1);
	}
}

int main(void)
{
	test_rule();
	test_feed_sample();
	test_evidence();
	return check_exit();
}
