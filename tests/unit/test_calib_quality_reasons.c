/* test_calib_quality_reasons: calib_quality's reasons when more checks fail than its
 * buffer holds.
 *
 * Each failed check adds a sentence with its numbers; a fit that fails all seven (field
 * outside its range and the expected one, offset beyond the range, soft-iron eigenvalues,
 * residual, coverage, condition) says more than the 512 bytes hold. The reasons must then say
 * that they were cut (CALIB_QUALITY_REASONS_CUT at the end), and keep every sentence they
 * show whole; a fit that fails one or two checks is said in full, unmarked. Ground truth: the
 * limits and the fit's numbers are the test's own, so which checks fail is known. */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"

/* a fit of n samples, all one raw vector (so one cell of coverage) */
static void fit_of(struct calib_fit_result *fit, double radius, double offset, double w, double residual_pct,
		   double condition)
{
	memset(fit, 0, sizeof(*fit));
	fit->method = CALIB_METHOD_ELLIPSOID;
	fit->radius = radius;
	for (int a = 0; a < 3; a++) {
		fit->model.offset[a] = offset;
		fit->model.matrix[a][a] = w;
	}
	fit->residual_rms_pct = residual_pct;
	fit->condition_number = condition;
}

static bool ends_with(const char *s, const char *tail)
{
	size_t n = strlen(s), m = strlen(tail);

	return n >= m && strcmp(s + n - m, tail) == 0;
}

/* Everything fails: the mark at the end, within the buffer, and the text before it ends
 * where a sentence ended (each sentence ends with a word: "tumble", "iron while calibrating"...,
 * never with a number cut in half or the separator). */
static void test_all_fail(void)
{
	static const double raw[4][3] = { { 30, 0, 0 }, { 30, 0, 0 }, { 30, 0, 0 }, { 30, 0, 0 } };
	struct calib_quality_limits lim;
	struct calib_fit_result fit;
	struct calib_quality q;
	const char *last;
	size_t len, mark = strlen(CALIB_QUALITY_REASONS_CUT);

	calib_quality_limits_defaults(&lim);
	lim.expected_field = 50.0;
	lim.range = 100.0;
	lim.min_coverage = 0.5;
	fit_of(&fit, 500.0, 400.0, 10.0, 40.0, 1e15);
	calib_quality_evaluate(raw, 4, &fit, &lim, &q);
	len = strlen(q.reasons);
	printf("all fail (reject 0x%x): %zu bytes: %s\n", q.reject, len, q.reasons);
	CHECK(!q.accepted);
	CHECK_INT_EQ(q.reject, CALIB_REJECT_FIELD | CALIB_REJECT_EXPECTED | CALIB_REJECT_OFFSET | CALIB_REJECT_MATRIX |
				      CALIB_REJECT_RESIDUAL | CALIB_REJECT_COVERAGE | CALIB_REJECT_CONDITION);
	CHECK(len < sizeof(q.reasons));
	CHECK_MSG(ends_with(q.reasons, CALIB_QUALITY_REASONS_CUT), "the reasons were cut without a mark: ...%s",
		  len > 40 ? q.reasons + len - 40 : q.reasons);
	/* the sentence before the mark is whole: the first (the field's) is, and the text before
	 * the mark is a sentence's end, not "; " nor a cut word */
	CHECK(strncmp(q.reasons, "fitted field 500.0 is outside 10-90 uT", 38) == 0);
	if (len > mark) {
		last = q.reasons + len - mark;
		CHECK_MSG(last[-1] >= 'a' && last[-1] <= 'z', "the text before the mark ends with '%c'", last[-1]);
		CHECK_MSG(strstr(q.reasons, "; " CALIB_QUALITY_REASONS_CUT) == NULL, "a separator before the mark");
	}
}

/* Two checks fail: both in full, joined by "; ", no mark. */
static void test_two_fail(void)
{
	static const double raw[4][3] = { { 30, 0, 0 }, { 0, 30, 0 }, { 0, 0, 30 }, { -30, 0, 0 } };
	struct calib_quality_limits lim;
	struct calib_fit_result fit;
	struct calib_quality q;

	calib_quality_limits_defaults(&lim);
	fit_of(&fit, 30.0, 0.0, 1.0, 40.0, 1e15);
	calib_quality_evaluate(raw, 4, &fit, &lim, &q);
	printf("two fail: %s\n", q.reasons);
	CHECK_INT_EQ(q.reject, CALIB_REJECT_RESIDUAL | CALIB_REJECT_CONDITION);
	CHECK(!ends_with(q.reasons, CALIB_QUALITY_REASONS_CUT));
	CHECK(strstr(q.reasons, "record again; the fit is ill-conditioned") != NULL);
	CHECK(ends_with(q.reasons, "record a fuller tumble"));
}

int main(void)
{
	test_all_fail();
	test_two_fail();
	return check_exit();
}
