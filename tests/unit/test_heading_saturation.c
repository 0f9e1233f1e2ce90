/* heading_engine: a clipped reading, withheld by the driver (has_mag false, saturated bits
 * set), fires the saturation gate and starts the hold-off; it is not a missing sensor. */
#include "check.h"

#include <string.h>

#include "headingd/engine/heading_engine.h"

static struct sample level_north(double t_s)
{
	struct sample s;

	memset(&s, 0, sizeof(s));
	s.t_s = t_s;
	s.has_accel = s.has_mag = true;
	s.accel_mps2[2] = 9.80665;
	/* field (20, 0, 45) NED seen by a level body facing north, FLU: (20, 0, -45) */
	s.mag_ut[0] = 20.0;
	s.mag_ut[2] = -45.0;
	return s;
}

int main(void)
{
	struct heading_engine_config cfg;
	struct heading_engine engine;
	struct heading_output out;
	double t = 0.0;

	heading_engine_config_defaults(&cfg);
	heading_engine_init(&engine, &cfg, NULL, NULL);
	for (int i = 0; i < 100; i++, t += 0.01) {
		struct sample s = level_north(t);

		heading_engine_step(&engine, &s, false, &out);
	}
	CHECK(out.valid);
	CHECK_NEAR(out.heading_mag_deg, 0.0, 1e-6);

	/* 10 clipped samples: SATURATED, heading held, not SENSOR */
	for (int i = 0; i < 10; i++, t += 0.01) {
		struct sample s = level_north(t);

		s.has_mag = false;
		s.saturated = SAMPLE_SAT_MAG_X;
		heading_engine_step(&engine, &s, false, &out);
		CHECK(!out.valid);
		CHECK_INT_EQ(out.reject, HEADING_REJECT_SATURATED);
		CHECK_NEAR(out.heading_mag_deg, 0.0, 1e-6);
	}
	CHECK(engine.counters.rejected[5] >= 10); /* bit 5 = saturated */

	/* Clean again: held for the hold-off the 0.1 s of clipping earned (2 x 0.1 s with the
	 * defaults, gates.h), then trusted. */
	double clean_start = t, holdoff_s = gate_holdoff_required_s(&cfg.gates, 0.1);
	double first_valid = -1.0;

	for (int i = 0; i < 100; i++, t += 0.01) {
		struct sample s = level_north(t);

		heading_engine_step(&engine, &s, false, &out);
		if (out.valid && first_valid < 0.0)
			first_valid = t;
		if (!out.valid)
			CHECK_INT_EQ(out.reject, HEADING_REJECT_HOLDOFF);
	}
	CHECK_NEAR(holdoff_s, 0.2, 1e-9);
	CHECK_MSG(first_valid - clean_start >= holdoff_s - 0.011 && first_valid - clean_start <= holdoff_s + 0.02,
		  "trusted again after %.3f s, hold-off %.3f s", first_valid - clean_start, holdoff_s);
	return check_exit();
}
