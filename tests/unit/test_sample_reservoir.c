/* test_sample_reservoir: the block reservoir against what it promises, each sample marked
 * with its stream index (t_s = index) as the ground truth:
 *   - a stream no longer than the capacity comes back whole, in order;
 *   - a longer one: exactly the capacity's whole blocks, each block contiguous and whole
 *     (so neighbours stay neighbours), blocks in stream order, a short last block last;
 *   - the same seed keeps the same samples, another seed others;
 *   - uniform: over 2000 seeds, each of 50 blocks is kept 2000 * 10/50 = 400 times on
 *     average; every block's count is within 5 binomial sigmas (sigma = 17.9) of that;
 *   - bad sizes are refused. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/base/sample_reservoir.h"

static size_t run(size_t stream_rows, size_t max_samples, size_t block_rows, uint64_t seed, double *t_out,
		  bool *subsampled)
{
	struct sample_reservoir r;
	const struct sample *kept;

	if (sample_reservoir_init(&r, max_samples, block_rows, seed) != 0)
		return 0;
	for (size_t i = 0; i < stream_rows; i++) {
		struct sample s = { .t_s = (double)i, .has_mag = true };
		sample_reservoir_add(&r, &s);
	}
	size_t n = sample_reservoir_finish(&r, &kept);
	for (size_t i = 0; i < n; i++)
		t_out[i] = kept[i].t_s;
	*subsampled = sample_reservoir_subsampled(&r);
	sample_reservoir_free(&r);
	return n;
}

int main(void)
{
	static double t[5000], t2[5000];
	bool sub;

	/* whole and in order */
	CHECK_INT_EQ(run(950, 1000, 100, 1, t, &sub), 950);
	CHECK(!sub);
	bool in_order = true;
	for (size_t i = 0; i < 950; i++)
		in_order = in_order && t[i] == (double)i;
	CHECK(in_order);
	CHECK_INT_EQ(run(1000, 1000, 100, 1, t, &sub), 1000);
	CHECK(!sub);

	/* subsampled: 10 whole blocks of 100 out of 10 050 rows (a short last block) */
	size_t n = run(10050, 1000, 100, 7, t, &sub);
	CHECK(sub);
	bool blocks_ok = n >= 950 && n <= 1000;
	for (size_t i = 0; i < n && blocks_ok; i++) {
		size_t idx = (size_t)t[i];
		if (i > 0)
			blocks_ok = t[i] > t[i - 1];                            /* stream order */
		if (idx % 100 != 0 && i > 0)
			blocks_ok = blocks_ok && t[i] == t[i - 1] + 1.0;        /* inside a block: contiguous */
		if (idx % 100 == 0 && idx < 10000)
			blocks_ok = blocks_ok && i + 99 < n && t[i + 99] == t[i] + 99.0;  /* whole */
	}
	CHECK_MSG(blocks_ok, "kept %zu samples: not whole contiguous blocks in order", n);

	/* seeded */
	size_t n2 = run(10050, 1000, 100, 7, t2, &sub);
	CHECK(n2 == n && !memcmp(t, t2, n * sizeof(double)));
	n2 = run(10050, 1000, 100, 8, t2, &sub);
	CHECK(n2 != n || memcmp(t, t2, n * sizeof(double)) != 0);

	/* uniform over blocks */
	unsigned counts[50] = { 0 };
	for (uint64_t seed = 0; seed < 2000; seed++) {
		n = run(500, 100, 10, seed, t, &sub);
		for (size_t i = 0; i < n; i += 10)
			counts[(size_t)t[i] / 10]++;
	}
	double mean = 2000.0 * 10.0 / 50.0, sigma = sqrt(2000.0 * 0.2 * 0.8);
	unsigned worst = 0;
	for (int b = 0; b < 50; b++) {
		unsigned dev = (unsigned)fabs(counts[b] - mean);
		worst = dev > worst ? dev : worst;
	}
	CHECK_MSG(worst <= 5.0 * sigma, "a block's count is %u from the mean %.0f (5 sigma = %.0f)", worst, mean,
		  5 * sigma);

	struct sample_reservoir r;
	CHECK_INT_EQ(sample_reservoir_init(&r, 0, 100, 1), -EINVAL);
	CHECK_INT_EQ(sample_reservoir_init(&r, 100, 0, 1), -EINVAL);
	return check_exit();
}
