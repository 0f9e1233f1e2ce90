/* gate_step_edge_run.h: the step gate's edge tests' harness (test_gate_step_edges.c,
 * pending/test_gate_step_episode_kept.c): a level robot turning at 30 deg/s at 42 uT / -13 deg,
 * where a 5 uT step along body y (on from EDGE_ON_S to off_s) moves the heading by up to 7 deg,
 * 0.3 uT of white noise per axis, 100 Hz; with a gap, a known disruptor's activity or repeated
 * readings in given spans, and the readings counted held or not while the step is on (and
 * within step_hold_s of its onset) and after it went. */
#ifndef HEADINGD_TESTS_GATE_STEP_EDGE_RUN_H
#define HEADINGD_TESTS_GATE_STEP_EDGE_RUN_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "headingd/engine/gate_step.h"
#include "headingd/base/vec3.h"
#include "headingd/sim/sim_noise.h"

#define EDGE_RATE_HZ 100.0
#define EDGE_ON_S 5.0

static const double edge_up[3] = { 0.0, 0.0, STANDARD_GRAVITY_MPS2 };
static const double edge_step_ut[3] = { 0.0, 5.0, 0.0 };

static inline void edge_body_field(double t, bool on, uint64_t *k, double out[3])
{
	double h = 30.0 * t * RAD_PER_DEG, inc = -13.0 * RAD_PER_DEG;

	out[0] = 42.0 * cos(inc) * cos(h);
	out[1] = 42.0 * cos(inc) * sin(h);
	out[2] = -42.0 * sin(inc);
	for (int j = 0; j < 3; j++)
		out[j] += (on ? edge_step_ut[j] : 0.0) + 0.3 * sim_noise_gaussian(43, (*k)++, 0);
}

struct edge_run {
	double off_s;                /* the step goes at off_s (from EDGE_ON_S on) */
	double gap_from_s, gap_to_s; /* no readings in [from, to) */
	double known_from_s, known_to_s; /* a known disruptor active in [from, to) */
	double stale_from_s, stale_to_s; /* the magnetometer repeats its reading in [from, to) */
	/* results, over the readings after all of the above (from judge_from_s) */
	double judge_from_s;
	long on, held_on;            /* while the step is on; held */
	long off, held_off;          /* from off_s + 0.1 s (the step back confirmed) */
};

static inline void edge_run(struct edge_run *r)
{
	struct gate_config cfg;
	struct gate_step g;
	uint64_t k = 0;
	double last[3] = { 0, 0, 0 };

	gate_config_defaults(&cfg);
	gate_step_reset(&g);
	r->on = r->held_on = r->off = r->held_off = 0;
	for (long i = 0; i < lround(10.0 * EDGE_RATE_HZ); i++) {
		double t = (double)i / EDGE_RATE_HZ, m[3];
		bool on = t >= EDGE_ON_S && t < r->off_s, known = t >= r->known_from_s && t < r->known_to_s;
		bool stale = t >= r->stale_from_s && t < r->stale_to_s;
		unsigned fired;

		if (t >= r->gap_from_s && t < r->gap_to_s)
			continue;
		edge_body_field(t, on, &k, m);
		if (stale)
			memcpy(m, last, sizeof(m));
		memcpy(last, m, sizeof(last));
		fired = gate_step_update(&g, &cfg, t, m, edge_up, 42.0, -13.0, known, !stale);
		if (t < r->judge_from_s || known || t >= EDGE_ON_S + cfg.step_hold_s)
			continue;
		if (on) {
			r->on++;
			r->held_on += fired != 0;
		} else if (t >= r->off_s + 0.1) {
			r->off++;
			r->held_off += fired != 0;
		}
	}
}

static inline void edge_init(struct edge_run *r)
{
	memset(r, 0, sizeof(*r));
	r->off_s = 8.0;
	r->gap_from_s = r->gap_to_s = 1e9;
	r->known_from_s = r->known_to_s = 1e9;
	r->stale_from_s = r->stale_to_s = 1e9;
}

#endif
