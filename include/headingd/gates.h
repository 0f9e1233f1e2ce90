/* gates: the checks that decide whether one sample's heading can be trusted. Each gate is
 * a pure function that names itself (its HEADING_REJECT_* bit in heading_engine.h); the
 * hold-off keeps the magnetometer distrusted for a while after any gate fired.
 *
 *   field      |m| vs the expected total field (WMM at the site, or the calibration's
 *              reference) +- percent: iron nearby, a motor, a bad calibration.
 *   dip        dip of m against the horizontal plane of a vs the expected inclination
 *              +- degrees: a disturbance that keeps |m| but turns it, or a tilt error
 *              in the magnetic meridian.
 *   gravity    |a| vs 9.80665 m/s^2 +- tolerance: the body is accelerating, so a is not
 *              "up" and the tilt (hence heading) is wrong.
 *   rate       the heading is further from the last trusted one than the robot can turn
 *              in the time since (max deg/s) plus a noise allowance.
 *   disruptor  a known disruptor (motor, GPIO line) is active.
 *   saturated  an axis clipped: the vector is not a measurement.
 * No I/O, no globals. */
#ifndef HEADINGD_GATES_H
#define HEADINGD_GATES_H

#include <stdbool.h>

struct gate_config {
	bool field_enabled;
	double field_tolerance_pct;       /* |m| vs expected total field, +- percent */
	bool dip_enabled;
	double dip_tolerance_deg;         /* dip vs expected inclination, +- degrees */
	bool gravity_enabled;
	double gravity_tolerance_mps2;    /* | |a| - 9.80665 | limit */
	bool rate_enabled;
	double max_turn_rate_dps;         /* faster heading change than this is not the robot */
	double rate_allowance_deg;        /* heading noise allowed on top of max rate * elapsed */
	double holdoff_s;                 /* clean time needed after a gate before trusting again */
};

/* field 15 %, dip 5 deg, gravity 0.6 m/s^2, rate 180 deg/s + 5 deg, hold-off 0.5 s. */
void gate_config_defaults(struct gate_config *cfg);

/* expected_ut <= 0 or non-finite means "unknown": the gate cannot judge and stays quiet. */
bool gate_field_fires(const struct gate_config *cfg, double field_ut, double expected_ut);
bool gate_dip_fires(const struct gate_config *cfg, double dip_deg, bool has_expected, double expected_deg);
bool gate_gravity_fires(const struct gate_config *cfg, double gravity_mps2);
/* previous_deg: the last trusted heading, elapsed_s: time since it. */
bool gate_rate_fires(const struct gate_config *cfg, double heading_deg, bool has_previous,
		     double previous_deg, double elapsed_s);
bool gate_disruptor_fires(bool disruptor_active);
bool gate_saturation_fires(unsigned saturated_bits);

/* Everything the gates look at for one sample. */
struct gate_inputs {
	double field_ut;
	double expected_field_ut;      /* <= 0: unknown */
	double dip_deg;
	bool has_expected_dip;
	double expected_dip_deg;
	double gravity_mps2;
	double heading_deg;
	bool has_previous_heading;
	double previous_heading_deg;
	double elapsed_s;
	bool disruptor_active;
	unsigned saturated_bits;
};

/* All enabled gates; returns the HEADING_REJECT_* bits that fired (0 = clean). */
unsigned gate_evaluate_all(const struct gate_config *cfg, const struct gate_inputs *in);

/* Hold-off after a gate: the magnetometer is trusted again only after holdoff_s of clean
 * samples (measured from the first clean one). */
struct gate_holdoff {
	bool pending;          /* a gate fired and the hold-off has not yet run out */
	bool have_clean;
	double clean_since_s;  /* time of the first clean sample of the current clean run */
};

void gate_holdoff_reset(struct gate_holdoff *h);

/* Feed one sample's gate bits at t_s. Returns true when the sample can be trusted, false
 * when it is gated or (fired == 0) still inside the hold-off. */
bool gate_holdoff_update(struct gate_holdoff *h, double holdoff_s, double t_s, unsigned fired);

#endif
