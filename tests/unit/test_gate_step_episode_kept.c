/* test_gate_step_episode_kept: an open episode survives what restarts the predictor.
 *
 * An episode of the step gate (gate_step.h) open, the step still on, then
 *   - a gap of 0.6 s in the readings (over GATE_STEP_MAX_GAP_S: a bus failing for a while,
 *     heading_engine_step_missing meanwhile), or
 *   - a known disruptor (a [disruptors] line) active for 0.2 s, the unknown step still on:
 * before the fix gate_step_update started afresh (the reset on a gap or known_active
 * changing), learnt the disturbed field as the clean one, and the readings after it were
 * published with the heading up to 7 deg off (measured: 0 of 140 and 0 of 180 held); when the
 * step then went, a new "episode" held the right heading up to step_hold_s. Ground truth: the harness knows
 * when the step is on (gate_step_edge_run.h). Expected: the episode (d, its onset, its bit)
 * kept across both, the predictor restarted on m - d. */
#include <stdio.h>

#include "check.h"
#include "gate_step_edge_run.h"

/* A gap of 0.6 s in the readings (over GATE_STEP_MAX_GAP_S) mid-episode, the step still on
 * after it: those readings are as wrong as before the gap. */
static void test_gap_step_on(void)
{
	struct edge_run r;

	edge_init(&r);
	r.gap_from_s = 6.0;
	r.gap_to_s = 6.6;
	r.judge_from_s = 6.6;
	edge_run(&r);
	printf("gap of 0.6 s mid-episode, step on after it: held %ld of %ld while on\n", r.held_on, r.on);
	CHECK_MSG(r.held_on == r.on, "after the gap %ld of %ld readings with the step on were not held",
		  r.on - r.held_on, r.on);
}

/* A known disruptor (a [disruptors] line) active for 0.2 s mid-episode, the unknown step still
 * on after it: those readings are as wrong as before. */
static void test_known_toggle_step_on(void)
{
	struct edge_run r;

	edge_init(&r);
	r.known_from_s = 6.0;
	r.known_to_s = 6.2;
	r.judge_from_s = 6.2;
	edge_run(&r);
	printf("known disruptor 0.2 s mid-episode, step on after it: held %ld of %ld while on, %ld of %ld after\n",
	       r.held_on, r.on, r.held_off, r.off);
	CHECK_MSG(r.held_on == r.on, "after the known disruptor %ld of %ld readings with the step on were not held",
		  r.on - r.held_on, r.on);
}

int main(void)
{
	test_gap_step_on();
	test_known_toggle_step_on();
	return check_exit();
}
