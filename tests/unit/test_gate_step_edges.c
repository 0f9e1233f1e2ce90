/* test_gate_step_edges: the step gate (gate_step.h) at the edges of its input while an episode
 * holds: repeated (stale) readings. (A gap in the readings and a known
 * disruptor switching mid-episode: pending/test_gate_step_episode_kept.c.)
 *
 * Ground truth: the test makes the body field (a level robot turning at 30 deg/s at
 * 42 uT / -13 deg, where a 5 uT step along body y moves the heading by up to 7 deg, 0.3 uT of
 * white noise per axis, 100 Hz) and knows when the step is on. A reading taken while it is on,
 * within step_hold_s of its onset, must be held (publishing it is publishing a heading up to
 * 7 deg wrong as valid); a reading taken after it went, and after the confirmation of the step
 * back, must not be held unless the gate cannot know it went. */
#include <stdio.h>

#include "check.h"
#include "gate_step_edge_run.h"

/* Repeated readings (a magnetometer ODR under the poll rate, or a stuck bus) mid-episode: the
 * last verdict holds, and the fresh readings after them are held while the step is on. */
static void test_stale(void)
{
	struct edge_run r;

	edge_init(&r);
	r.stale_from_s = 6.0;
	r.stale_to_s = 6.3;
	r.judge_from_s = EDGE_ON_S;
	edge_run(&r);
	printf("stale readings mid-episode: held %ld of %ld while on, %ld of %ld after\n", r.held_on, r.on,
	       r.held_off, r.off);
	CHECK_INT_EQ(r.held_on, r.on);
	CHECK_INT_EQ(r.held_off, 0);
}

/* No gap, no disruptor: the baseline the others are measured against. */
static void test_plain(void)
{
	struct edge_run r;

	edge_init(&r);
	r.judge_from_s = EDGE_ON_S;
	edge_run(&r);
	printf("plain: held %ld of %ld while on, %ld of %ld after\n", r.held_on, r.on, r.held_off, r.off);
	CHECK(r.on > 200);
	CHECK_INT_EQ(r.held_on, r.on);
	CHECK_INT_EQ(r.held_off, 0);
}

int main(void)
{
	test_plain();
	test_stale();
	return check_exit();
}
