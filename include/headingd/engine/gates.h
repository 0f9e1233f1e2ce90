/* gates: the checks that decide whether one sample's heading can be trusted. Each gate is
 * a pure function that names itself (its HEADING_REJECT_* bit in heading_engine.h); the
 * hold-off keeps the magnetometer distrusted for a while after any gate fired, in
 * proportion to how long it fired.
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
 *   local      (part of field and dip, named by them) |m| and dip also against their own
 *              slow averages over trusted samples, with tighter tolerances: the WMM says
 *              what the field should be anywhere at the site, its recent value what it
 *              is here and now. A 5 uT disturbance turned across the field moves the
 *              heading by up to 14 deg but |m| by 0.5 % and the dip by 0.6 deg, far inside
 *              the site tolerances that indoor fields need (15 %, 5 deg); against the
 *              local average it shows (bench_gates).
 *   tilt       (ground robots, default off) the apparent vertical has left its slow
 *              average by more than a tolerance: a linear acceleration, which keeps
 *              |a| (gravity gate blind) and, east-west, the dip (dip gate blind) but
 *              tilts the apparent vertical and so moves the heading by up to
 *              tilt error x tan(inclination). At one instant such an acceleration looks
 *              like a rotation about the field axis; a robot on a floor cannot pitch or
 *              roll quickly, so a fast change of the tilt is taken as acceleration.
 * noise      (part of field, dip and rate) each tolerance is at least noise_sigmas times the
 *            noise this sensor shows here (gate_noise.h): the configured values are floors.
 *            At 25 uT and 0.6 uT of noise |m| scatters by 2.4 %, the dip by 1.4 deg and the
 *            heading by 3 deg; the fixed 4 % / 2 deg / 5 deg fired on that noise alone. And
 *            at most noise_max_factor times the configured values: the ceiling.
 * warm-up    (field and dip bits) until the local averages judge, the deviation from the
 *            site's field weighed by the heading it could move (gate_heading_effect_deg).
 * shift      (field and dip bits) a shift of |m| or the dip that lasts, too small for one
 *            sample: CUSUMs against the last second of clean readings (gate_shift.h).
 * jump hold  (rate bit) after the rate gate fired, held until the heading jumps back, at
 *            most jump_hold_s (gate_jump.h).
 * step       (field or dip bit) after a step of the body-frame field (a motor, a magnet on
 *            the robot), held until it steps back, at most step_hold_s (gate_step.h).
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
	double jump_hold_s;               /* after the rate gate fired: hold until the heading comes
	                                   * back, at most this long (gate_jump.h); 0 = off */
	double step_hold_s;               /* after a step of the body-frame field: hold until it steps
	                                   * back, at most this long (gate_step.h); 0 = off */
	double holdoff_s;                 /* the longest hold-off: clean time needed after a gate */
	double holdoff_floor_s;           /* the shortest, after a one-sample firing */
	double holdoff_ratio;             /* hold-off = ratio x the firing's duration, within the two */
	double noise_sigmas;              /* tolerances >= this many sigma of the noise; 0 = off */
	double noise_max_factor;          /* ceiling: noise raises a tolerance to at most this many
	                                   * times its configured value; 0 = no ceiling */
	bool local_enabled;               /* field and dip also against their slow local averages */
	double local_field_tolerance_pct; /* |m| vs its local average, +- percent */
	double local_dip_tolerance_deg;   /* dip vs its local average, +- degrees */
	double local_time_constant_s;     /* of the local averages */
	double shift_sigmas;              /* a sustained shift from them: CUSUM threshold, sigma of
	                                   * one reading (gate_shift.h); 0 = off */
	double warmup_heading_tolerance_deg; /* until the local averages judge: the deviation from
	                                      * the site's field, weighed by the heading it could
	                                      * move (gate_heading_effect_deg); 0 = off */
	bool tilt_enabled;                /* ground robots only: fast tilt changes = acceleration */
	double tilt_heading_tolerance_deg; /* heading from the apparent vertical vs from its slow
	                                    * average, degrees (gate_tilt_heading_shift_deg) */
	double tilt_time_constant_s;      /* of the slow average (slopes adapt at this pace) */
};

/* field 15 %, dip 5 deg, gravity 0.6 m/s^2, rate 180 deg/s + 5 deg, hold-off 2 x the
 * firing within 0.1..0.5 s; local on (4 %, 2 deg, 20 s; 4 deg of heading effect before
 * they judge); tolerances >= 5 sigma of the noise, at most 5 x their configured values;
 * tilt off (2 deg of heading, 1 s when enabled). */
void gate_config_defaults(struct gate_config *cfg);

/* expected_ut <= 0 or non-finite means "unknown": the gate cannot judge and stays quiet. */
bool gate_field_fires(const struct gate_config *cfg, double field_ut, double expected_ut);
bool gate_dip_fires(const struct gate_config *cfg, double dip_deg, bool has_expected, double expected_deg);
/* Part of the field and dip gates: quiet when that gate or local_enabled is off, or with
 * has_local false (no local average yet). */
bool gate_local_field_fires(const struct gate_config *cfg, double field_ut, bool has_local, double local_ut);
bool gate_local_dip_fires(const struct gate_config *cfg, double dip_deg, bool has_local, double local_deg);
bool gate_gravity_fires(const struct gate_config *cfg, double gravity_mps2);
/* previous_deg: the last trusted heading, elapsed_s: time since it. */
bool gate_rate_fires(const struct gate_config *cfg, double heading_deg, bool has_previous,
		     double previous_deg, double elapsed_s);
bool gate_disruptor_fires(bool disruptor_active);
bool gate_saturation_fires(unsigned saturated_bits);
/* shift_deg: gate_tilt_heading_shift_deg (NaN = no average yet, or no tilt: quiet). */
bool gate_tilt_fires(const struct gate_config *cfg, double shift_deg);

/* Everything the gates look at for one sample. */
struct gate_inputs {
	double field_ut;
	double expected_field_ut;      /* <= 0: unknown */
	double dip_deg;
	bool has_expected_dip;
	double expected_dip_deg;
	bool has_local;                /* gate_local_judging */
	double local_field_ut;
	double local_dip_deg;
	double gravity_mps2;
	double heading_deg;
	bool has_previous_heading;
	double previous_heading_deg;
	double elapsed_s;
	bool disruptor_active;
	unsigned saturated_bits;
	double tilt_heading_shift_deg; /* gate_tilt_heading_shift_deg; NaN: not judged */
	bool has_noise;                /* gate_noise_sigma is ready */
	bool noise_provisional;        /* gate_noise_provisional: from its first pairs only; the
	                                * warm-up gate keeps its configured tolerance meanwhile */
	double field_sigma_ut;         /* 1-sigma scatter of |m| about its local average */
	double dip_sigma_deg;          /* and of the dip */
};

/* One sample's heading noise, 1 sigma, degrees: gate_noise_heading_sigma_deg of in's dip sigma
 * at the local dip (else the expected one). NaN without in->has_noise. */
double gate_heading_sigma_deg(const struct gate_inputs *in);

/* The tolerances gate_evaluate_all applies to in: cfg's, each raised to noise_sigmas times
 * the noise where that is larger. |m|'s sigma as a percentage of the field expected (the
 * local average, else the site's); the rate allowance from the heading noise
 * (gate_noise_heading_sigma_deg at the local, else the expected, dip), times sqrt(2): the
 * gate compares two noisy headings; the warm-up tolerance from the heading effect of the
 * larger of the field's sigma and the field times the dip's. Without in->has_noise, or with
 * noise_sigmas 0: cfg.
 * The ceiling: no tolerance is raised beyond noise_max_factor times its configured value
 * (when that is > 0). Heavy vibration or a failing sensor inflates the noise estimate, and
 * without a ceiling the gates would loosen with it until nothing fires. Returns true when
 * the ceiling bound (the noise asked for more) on any tolerance. */
bool gate_config_for_noise(const struct gate_config *cfg, const struct gate_inputs *in, struct gate_config *out);

/* What a deviation of the field from a reference could do to the heading: m = (field_ut,
 * dip_deg) and the reference are two vectors in the vertical plane of the magnetic meridian
 * (horizontal component along the field, vertical component); |m - ref| is the part of a
 * disturbance |m| and the dip can see. That part moves no heading itself (along the
 * horizontal field, or vertical), and the part that does (across the horizontal field, in
 * the horizontal plane) leaves |m| and the dip unchanged to first order, so one sample cannot
 * see it: a change across the field is a turn of the robot, to a magnetometer and an
 * accelerometer. A disturbance has no preferred direction, so its unseen part is as large as
 * its seen part as often as not; this returns the heading it would move were it turned
 * across: atan(|m - ref| / H_ref), degrees, H_ref = ref_field_ut cos(ref_dip). The same
 * deviation weighs more where the horizontal field is weak (low field, steep inclination):
 * 2 uT is 5.5 deg at 51 uT / 66 deg, 2.8 deg at 42 uT / -13 deg, 10.7 deg at 25 uT / -65 deg.
 * NaN for non-finite input or a reference without a horizontal field. */
double gate_heading_effect_deg(double field_ut, double dip_deg, double ref_field_ut, double ref_dip_deg);

/* The warm-up gate: while the local averages do not judge (their first GATE_LOCAL_WARMUP_S
 * of data, and after they start afresh), the site tolerances alone (15 %, 5 deg: a
 * building's field) would pass a motor running when the robot starts; a 5 uT one turns the
 * heading by up to 14 deg, and these were the only samples bench_gates' 5 uT pulses missed.
 * So until the local averages judge, the deviation from the site's field (WMM, or the
 * calibration's) is weighed by gate_heading_effect_deg against warmup_heading_tolerance_deg
 * (at gate_config_for_noise's tolerances: effective, its out for cfg and in). Returns
 * HEADING_REJECT_FIELD or _DIP (the larger
 * of the two parts of the deviation), or 0: off, no site field and dip, the local averages
 * judge, or local_enabled or the named gate off.
 * Not a gate for the hold-off or for learning: the caller withholds the sample from
 * publication and still lets it teach the local averages and the noise estimate, or a robot
 * started where the building's field is off the WMM would never learn its local field. */
unsigned gate_warmup_evaluate(const struct gate_config *cfg, const struct gate_config *effective,
			      const struct gate_inputs *in);

/* All enabled gates (at gate_config_for_noise's tolerances); returns the HEADING_REJECT_*
 * bits that fired (0 = clean). */
unsigned gate_evaluate_all(const struct gate_config *cfg, const struct gate_inputs *in);

/* gate_evaluate_all at tolerances already raised: effective is gate_config_for_noise's out for
 * in (the engine works it out once a sample for all the gates that use it). */
unsigned gate_evaluate_effective(const struct gate_config *effective, const struct gate_inputs *in);

/* Hold-off after a gate, in proportion to what fired: after a firing that began at t0 and
 * whose first clean sample came at t1, the magnetometer is trusted again after
 * min(holdoff_s, max(holdoff_floor_s, holdoff_ratio * (t1 - t0))) of clean samples
 * (measured from the first clean one). A gate that fires again before that, or within
 * holdoff_s after it ran out, extends the same firing (t0 stays), so a disturbance that
 * flickers across the tolerances earns the full hold-off. In seconds, not samples: the same
 * at 50, 100 and 400 Hz. */
struct gate_holdoff {
	bool pending;          /* a gate fired and the hold-off has not yet run out */
	double fired_since_s;  /* t0: the first firing sample of this firing */
	bool have_clean;
	double clean_since_s;  /* time of the first clean sample of the current clean run */
	double required_s;     /* the hold-off this firing earned (set at its first clean sample) */
	bool have_released;
	double released_s;     /* when the last hold-off ran out */
};

void gate_holdoff_reset(struct gate_holdoff *h);

/* The hold-off a firing of duration_s earns under cfg. */
double gate_holdoff_required_s(const struct gate_config *cfg, double duration_s);

/* Feed one sample's gate bits at t_s. Returns true when the sample can be trusted, false
 * when it is gated or (fired == 0) still inside the hold-off. */
bool gate_holdoff_update(struct gate_holdoff *h, const struct gate_config *cfg, double t_s, unsigned fired);

/* The local field: slow averages of |m| and of the dip over trusted samples (no gate fired,
 * hold-off over), a cumulative mean until local_time_constant_s of data. They judge only
 * after GATE_LOCAL_WARMUP_S of data; until then the site gates alone do. A gap in the data
 * keeps them (the field belongs to the place, not to the time). When the local gates have
 * fired without a break for GATE_LOCAL_RELEARN_S the averages start afresh: the robot is
 * somewhere else now, or a disturbance has come to stay, which these two sensors cannot
 * tell apart (the site gates still stand). */
struct gate_local {
	bool have;
	double field_ut, dip_deg;
	double weight_s;
	double last_t_s;
	bool firing;
	double firing_since_s;
};

void gate_local_reset(struct gate_local *g);
/* Whether the averages judge yet; *field_ut and *dip_deg get them. */
bool gate_local_judging(const struct gate_local *g, double *field_ut, double *dip_deg);
/* Feed the sample after the gates and the hold-off: trusted = it is published as good;
 * local_fired = a local gate fired on it. Non-finite values leave the state alone. */
void gate_local_update(struct gate_local *g, const struct gate_config *cfg, double t_s, double field_ut,
		       double dip_deg, bool trusted, bool local_fired);

/* Tilt stability: the slow average of the apparent vertical and its deviation.
 *
 * The vertical is compared in a frame that turns with the robot's yaw about its own z
 * axis: the unit accel is rotated about body z by minus the azimuth of the field's
 * body-xy component (gate_tilt_frame_up). On a slope the body-frame tilt direction
 * turns as fast as the robot (5 deg of slope at 30 deg/s moves it 2.6 deg/s), which a
 * body-frame average several seconds long would call acceleration; referenced to the
 * field it stays put, because a yaw about body z turns gravity and field alike. A
 * constant sideways (centripetal) acceleration in a turn turns with the field instead,
 * and shows. This needs body z to be the robot's yaw axis: a board rolled 1 deg against
 * the robot, uncorrected by [mount] boresight, rejected 6.5 % of a clean drive
 * (bench_gates). Learning the axis as the long-run vertical fixed that but, on slopes,
 * drifted towards the slope's vertical and rejected 53 % instead of 18 %: not done.
 *
 * Learning: the average learns only from samples no gate rejected (an acceleration must
 * not teach it). It starts from the first sample (a robot starts at rest; trusted at
 * once, a cumulative mean until tilt_time_constant_s of data), and after a gap of more
 * than 1 s it starts afresh. A real new tilt (the robot drove onto a ramp) would gate
 * forever, so while the tilt gate fires, an apparent vertical that holds within the
 * tolerance for 2 s is taken as the new slope: the average jumps to
 * it. (A linear acceleration that holds that long is indistinguishable from a slope
 * with these two sensors.) */
struct gate_tilt {
	bool have_average;
	double average[3];      /* unit vector, field-referenced frame */
	double weight_s;        /* data in the average so far (warm-up), capped at tau */
	double last_t_s;
	bool have_steady;       /* while gated: the run that may become the new slope */
	double steady_up[3];
	double steady_since_s;
};

void gate_tilt_reset(struct gate_tilt *g);

/* The unit apparent vertical (accel_mps2 normalised) rotated about body z by minus the
 * azimuth of mag_ut's body-xy component. -1 when either vector is zero/non-finite or
 * the field has no body-xy component. */
int gate_tilt_frame_up(const double accel_mps2[3], const double mag_ut[3], double up[3]);

/* Angle between up (gate_tilt_frame_up) and the average, degrees; NaN before the first
 * sample or after a gap (the average is about to restart: nothing to compare with). */
double gate_tilt_deviation_deg(const struct gate_tilt *g, double t_s, const double up[3]);
/* What that departure does to the heading: |heading_deg - heading(mag_ut, average)|, degrees
 * in [0, 180], the average taken back to the body frame of mag_ut (the body field, the one
 * gate_tilt_frame_up was given). heading_deg is what the sample's own vertical gives
 * (tilt_compensate of mag_ut and it: the engine has it already). Only a tilt about the north
 * axis moves the heading (by about tan(inclination) times itself); one about the east axis,
 * such as an acceleration along the magnetic meridian, hardly does. NaN where
 * gate_tilt_deviation_deg is, for a NaN heading_deg, or where no heading exists. */
double gate_tilt_heading_shift_deg(const struct gate_tilt *g, double t_s, const double mag_ut[3],
				   double heading_deg);

/* Feed the sample after the gates: rejected = any gate fired on it, tilt_fired = the tilt
 * gate did. has_up false (no vertical this sample) leaves the state alone. */
void gate_tilt_update(struct gate_tilt *g, const struct gate_config *cfg, double t_s, bool has_up,
		      const double up[3], bool rejected, bool tilt_fired);

#endif
