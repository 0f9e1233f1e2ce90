/* sample_reservoir: a bounded, deterministic subsample of a stream of samples of any length,
 * for fits that need the shape of a recording and not every row of it.
 *
 * The stream is cut into blocks of block_rows consecutive samples and a uniform random
 * choice of whole blocks is kept (reservoir sampling, Algorithm R, over blocks), so each
 * kept sample keeps its neighbours: what the alignment's quasi-static test and its
 * contiguous cross-validation folds look at. The generator is seeded, so the same stream
 * and seed keep the same samples. A stream no longer than the capacity is kept whole and in
 * order. finish() returns the kept blocks in stream order. Memory: max_samples + block_rows
 * samples, allocated by init and nothing after. Pure: no I/O, no globals. */
#ifndef HEADINGD_SAMPLE_RESERVOIR_H
#define HEADINGD_SAMPLE_RESERVOIR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "headingd/base/sample.h"

struct sample_reservoir {
	struct sample *slots;        /* capacity_blocks * block_rows */
	size_t *slot_block;          /* the stream's block index held in each slot */
	size_t *slot_rows;           /* rows in each slot (the last block may be short) */
	struct sample *staging;      /* the block being filled */
	size_t staging_rows;
	size_t block_rows, capacity_blocks, used_slots;
	size_t blocks_seen, rows_seen;
	uint64_t rng_state;
};

/* 0, or -EINVAL (max_samples or block_rows 0), -ENOMEM. The capacity is the whole blocks
 * that fit in max_samples (at least one). */
int sample_reservoir_init(struct sample_reservoir *r, size_t max_samples, size_t block_rows, uint64_t seed);
void sample_reservoir_add(struct sample_reservoir *r, const struct sample *s);
/* Close the stream: the kept samples, in stream order, at *out (owned by r), their count
 * returned. Call once; add nothing after. */
size_t sample_reservoir_finish(struct sample_reservoir *r, const struct sample **out);
/* Whether some of the stream was left out (after finish). */
bool sample_reservoir_subsampled(const struct sample_reservoir *r);
void sample_reservoir_free(struct sample_reservoir *r);

#endif
