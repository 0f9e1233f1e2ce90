/* sample_reservoir: block reservoir sampling (include/headingd/base/sample_reservoir.h).
 *
 * Algorithm R: the first capacity blocks fill the slots; block k (0-based) after that
 * replaces a uniformly chosen slot with probability capacity / (k + 1), which leaves every
 * block of the stream equally likely to be kept. */
#include "headingd/base/sample_reservoir.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/splitmix64.h"

int sample_reservoir_init(struct sample_reservoir *r, size_t max_samples, size_t block_rows, uint64_t seed)
{
	memset(r, 0, sizeof(*r));
	if (max_samples == 0 || block_rows == 0)
		return -EINVAL;
	if (block_rows > max_samples)
		block_rows = max_samples;
	r->block_rows = block_rows;
	r->capacity_blocks = max_samples / block_rows;
	r->rng_state = seed;
	r->slots = calloc(r->capacity_blocks * block_rows, sizeof(*r->slots));
	r->slot_block = calloc(r->capacity_blocks, sizeof(*r->slot_block));
	r->slot_rows = calloc(r->capacity_blocks, sizeof(*r->slot_rows));
	r->staging = calloc(block_rows, sizeof(*r->staging));
	if (!r->slots || !r->slot_block || !r->slot_rows || !r->staging) {
		sample_reservoir_free(r);
		return -ENOMEM;
	}
	return 0;
}

/* The staged block into the reservoir, or not. */
static void block_offer(struct sample_reservoir *r)
{
	size_t slot = r->capacity_blocks;

	if (r->staging_rows == 0)
		return;
	if (r->used_slots < r->capacity_blocks) {
		slot = r->used_slots++;
	} else {
		uint64_t j = splitmix64_next(&r->rng_state) % (uint64_t)(r->blocks_seen + 1);
		if (j < r->capacity_blocks)
			slot = (size_t)j;
	}
	if (slot < r->capacity_blocks) {
		memcpy(r->slots + slot * r->block_rows, r->staging, r->staging_rows * sizeof(*r->staging));
		r->slot_block[slot] = r->blocks_seen;
		r->slot_rows[slot] = r->staging_rows;
	}
	r->blocks_seen++;
	r->staging_rows = 0;
}

void sample_reservoir_add(struct sample_reservoir *r, const struct sample *s)
{
	r->staging[r->staging_rows++] = *s;
	r->rows_seen++;
	if (r->staging_rows == r->block_rows)
		block_offer(r);
}

static void slot_swap(struct sample_reservoir *r, size_t a, size_t b)
{
	size_t n = r->block_rows, tmp_block = r->slot_block[a], tmp_rows = r->slot_rows[a];

	/* staging is free once the stream is closed: the swap's scratch block */
	memcpy(r->staging, r->slots + a * n, n * sizeof(*r->slots));
	memcpy(r->slots + a * n, r->slots + b * n, n * sizeof(*r->slots));
	memcpy(r->slots + b * n, r->staging, n * sizeof(*r->slots));
	r->slot_block[a] = r->slot_block[b];
	r->slot_rows[a] = r->slot_rows[b];
	r->slot_block[b] = tmp_block;
	r->slot_rows[b] = tmp_rows;
}

size_t sample_reservoir_finish(struct sample_reservoir *r, const struct sample **out)
{
	size_t count = 0;

	block_offer(r);
	/* stream order: selection sort by block index (a few thousand slots at most); only the
	 * stream's last block can be short, and it sorts last, so the kept rows end contiguous */
	for (size_t i = 0; i < r->used_slots; i++) {
		size_t min = i;
		for (size_t j = i + 1; j < r->used_slots; j++)
			if (r->slot_block[j] < r->slot_block[min])
				min = j;
		if (min != i)
			slot_swap(r, i, min);
		count += r->slot_rows[i];
	}
	*out = r->slots;
	return count;
}

bool sample_reservoir_subsampled(const struct sample_reservoir *r)
{
	return r->blocks_seen > r->used_slots;
}

void sample_reservoir_free(struct sample_reservoir *r)
{
	free(r->slots);
	free(r->slot_block);
	free(r->slot_rows);
	free(r->staging);
	memset(r, 0, sizeof(*r));
}
