/* gate_jump: after an implausible jump of the heading, hold until it comes back (part of the
 * rate gate, named by it).
 *
 * A field change across the horizontal field leaves |m| and the dip unchanged (gates.h,
 * gate_heading_effect_deg): after its onset it looks like a turn, and the rate gate lets it
 * through as soon as max_turn_rate_dps could explain it (5 deg: ~30 ms). The onset itself is
 * a jump no robot makes. So once the rate gate fires, the heading is held (HEADING_REJECT_RATE)
 * until one of:
 *
 *   back     the heading is within the rate allowance (gate_config_for_noise's: the heading
 *            noise) of the last trusted heading before the jump: a spike, or the disturbance
 *            went while the robot kept still;
 *   reverse  from one fresh reading to the next it jumps back by about as much as it jumped
 *            (the difference within the allowance, the jump itself beyond it): the disturbance
 *            switched off, wherever the robot turned meanwhile;
 *   timeout  jump_hold_s after the jump: a disturbance that has come to stay, or a robot that
 *            turned while it lasted, must end in a published heading (as the yaw gate's
 *            hold_s, gate_odometry.h).
 *
 * Then the hold-off in proportion to the firing applies (gates.h). It waits for the noise
 * estimate (gate_noise.h), as the yaw gate does: before it the rate allowance is the configured
 * 5 deg, which the noise of a 25 uT site crosses on a third of the samples, and the jump back
 * is then lost in the noise (a turning robot at 400 Hz was held for its first second).
 * Pure functions over a caller-owned struct; no I/O, no globals. */
#ifndef HEADINGD_GATE_JUMP_H
#define HEADINGD_GATE_JUMP_H

#include <stdbool.h>

#include "headingd/engine/gates.h"

struct gate_jump {
	bool holding;
	double since_s;          /* the jump's first sample */
	double jump_deg;         /* the jump, signed: heading at its first sample - the one before */
	bool have_last;
	double last_heading_deg; /* the heading of the last fresh reading */
};

void gate_jump_reset(struct gate_jump *g);

/* One sample at t_s: in (its heading, the last trusted one, the noise), rate_fired = the rate
 * gate fired on it, fresh = a new magnetometer reading; cfg: the tolerances in force for in
 * (gate_config_for_noise's out: its rate allowance is the one the noise raised). Returns
 * HEADING_REJECT_RATE while it holds, else 0. Off (0, and nothing held) with jump_hold_s <= 0
 * or the rate gate off. */
unsigned gate_jump_update(struct gate_jump *g, const struct gate_config *cfg, const struct gate_inputs *in,
			  bool rate_fired, bool fresh, double t_s);

#endif
