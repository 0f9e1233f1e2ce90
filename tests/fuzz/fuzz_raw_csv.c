/* fuzz_raw_csv: raw_csv_parse over any bytes (recordings read by `fit` and `replay`).
 *
 * Properties besides memory safety: a documented return code with a message naming the file;
 * nothing left allocated on failure; on success at most one row per input line, a file
 * with accel or mag, every sensor value and t finite; and a recording of physically sized
 * values, written back with raw_csv_write_header/row, reads back with the same rows to the
 * writer's printed precision (what `record` then `fit` relies on). */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/recording/raw_csv_file.h"
#include "headingd/recording/raw_csv_write.h"

/* Bound for the round trip: the writer prints t with %.6f, so huge values make fields the
 * reader refuses as too long; no sensor or clock produces them. */
#define ROUND_TRIP_MAX_ABS 1e9

static bool close_to(double a, double b, double abs_tol, double rel_tol)
{
	if (isnan(a) || isnan(b))
		return isnan(a) && isnan(b);
	return fabs(a - b) <= abs_tol + rel_tol * fabs(a);
}

static bool physical(const struct raw_recording *rec)
{
	for (size_t i = 0; i < rec->count; i++) {
		const struct sample *s = &rec->samples[i];

		if (!(fabs(s->t_s) < ROUND_TRIP_MAX_ABS))
			return false;
		for (int a = 0; a < 3; a++)
			if (!(fabs(s->accel_mps2[a]) < ROUND_TRIP_MAX_ABS) || !(fabs(s->mag_ut[a]) < ROUND_TRIP_MAX_ABS))
				return false;
		if (rec->has_truth && (fabs(rec->truth[i].heading_mag_deg) >= ROUND_TRIP_MAX_ABS ||
				       fabs(rec->truth[i].pitch_deg) >= ROUND_TRIP_MAX_ABS ||
				       fabs(rec->truth[i].roll_deg) >= ROUND_TRIP_MAX_ABS))
			return false;
	}
	return true;
}

static void check_round_trip(const struct raw_recording *rec)
{
	struct raw_recording again;
	struct error_info err;
	char *text = NULL;
	size_t len = 0;
	FILE *mem = open_memstream(&text, &len);
	int rc;

	if (!mem)
		abort();
	rc = raw_csv_write_header(mem, rec->has_truth);
	for (size_t i = 0; i < rec->count && rc == 0; i++)
		rc = raw_csv_write_row(mem, &rec->samples[i], rec->has_truth ? &rec->truth[i] : NULL);
	fclose(mem);
	FUZZ_REQUIRE(rc == 0, "writing to memory failed");
	rc = raw_csv_parse(text, len, "rewritten.csv", &again, &err);
	FUZZ_REQUIRE(rc == 0, "a rewritten recording does not parse: %s", err.text);
	FUZZ_REQUIRE(again.count == rec->count && again.has_truth == rec->has_truth, "%zu rows became %zu",
		     rec->count, again.count);
	for (size_t i = 0; i < rec->count; i++) {
		const struct sample *a = &rec->samples[i], *b = &again.samples[i];

		FUZZ_REQUIRE(close_to(a->t_s, b->t_s, 6e-7, 1e-15), "row %zu t %.17g became %.17g", i, a->t_s, b->t_s);
		for (int k = 0; k < 3; k++) {
			FUZZ_REQUIRE(close_to(a->accel_mps2[k], b->accel_mps2[k], 0, 1e-8), "row %zu accel", i);
			FUZZ_REQUIRE(close_to(a->mag_ut[k], b->mag_ut[k], 0, 1e-8), "row %zu mag", i);
		}
		if (rec->has_truth)
			FUZZ_REQUIRE(close_to(rec->truth[i].heading_mag_deg, again.truth[i].heading_mag_deg, 6e-7, 1e-15) &&
					     close_to(rec->truth[i].pitch_deg, again.truth[i].pitch_deg, 6e-7, 1e-15) &&
					     close_to(rec->truth[i].roll_deg, again.truth[i].roll_deg, 6e-7, 1e-15),
				     "row %zu truth", i);
	}
	raw_recording_free(&again);
	free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct raw_recording rec;
	struct error_info err;
	char *text = fuzz_exact(data, size);
	int rc = raw_csv_parse(text, size, "fuzz.csv", &rec, &err);

	FUZZ_REQUIRE(rc == 0 || rc == -EINVAL || rc == -EFBIG || rc == -ENOMEM, "rc %d", rc);
	FUZZ_NOTE("%s (%zu rows)", rc == 0 ? "accepted" : err.text, rc == 0 ? rec.count : 0);
	if (rc != 0) {
		FUZZ_REQUIRE(err.code == rc && strncmp(err.text, "fuzz.csv", 8) == 0, "message: %s", err.text);
		FUZZ_REQUIRE(rec.samples == NULL && rec.truth == NULL && rec.count == 0, "failure left rows behind");
	} else {
		size_t lines = 1;

		for (size_t i = 0; i < size; i++)
			lines += data[i] == '\n';
		FUZZ_REQUIRE(rec.count < lines, "%zu rows from %zu lines", rec.count, lines);
		FUZZ_REQUIRE(rec.has_accel || rec.has_mag, "neither accel nor mag");
		FUZZ_REQUIRE(rec.count == 0 || rec.samples != NULL, "rows without storage");
		FUZZ_REQUIRE(rec.has_truth == (rec.truth != NULL) || rec.count == 0, "truth storage");
		size_t without_accel = 0, without_mag = 0;

		for (size_t i = 0; i < rec.count; i++) {
			const struct sample *s = &rec.samples[i];

			FUZZ_REQUIRE(isfinite(s->t_s), "row %zu t", i);
			for (int k = 0; k < 3; k++)
				FUZZ_REQUIRE(isfinite(s->accel_mps2[k]) && isfinite(s->mag_ut[k]), "row %zu value", i);
			/* a row has a group only when the file has its columns; a row without the
			 * reading (its three cells empty) is one of those counted */
			FUZZ_REQUIRE((!s->has_accel || rec.has_accel) && (!s->has_mag || rec.has_mag), "row %zu flags", i);
			without_accel += rec.has_accel && !s->has_accel;
			without_mag += rec.has_mag && !s->has_mag;
		}
		FUZZ_REQUIRE(without_accel == rec.rows_without_accel && without_mag == rec.rows_without_mag,
			     "rows without a reading: %zu/%zu accel, %zu/%zu mag counted", without_accel,
			     rec.rows_without_accel, without_mag, rec.rows_without_mag);
		if (physical(&rec))
			check_round_trip(&rec);
		raw_recording_free(&rec);
	}
	free(text);
	return 0;
}
