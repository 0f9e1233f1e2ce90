/* fuzz_calib_file: calib_file_parse over any bytes (the calibration JSON the daemon loads at
 * start-up and on reload).
 *
 * Properties besides memory safety: 0 or -EINVAL, a message naming the file on failure and the
 * identity calibration left behind (the daemon then runs uncalibrated); a file that loads has
 * finite matrices and, written back with calib_file_write, loads again to bit-identical
 * parameters and the same metadata (what `headingd calibrate` rollback relies on). A file
 * refused only for its checksum is retried with the right one, so the fuzzer also explores
 * the parameters behind the checksum. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include <jansson.h>

#include "fuzz_check.h"
#include "headingd/calib/calib_file.h"

static bool same_bits(const double *a, const double *b, size_t n)
{
	return memcmp(a, b, n * sizeof(double)) == 0;
}

static bool same_calibration(const struct calibration *a, const struct calibration *b)
{
	return a->has_mag == b->has_mag && a->has_accel == b->has_accel &&
	       a->has_dip_reference == b->has_dip_reference &&
	       same_bits(a->mag.offset, b->mag.offset, 3) && same_bits(&a->mag.matrix[0][0], &b->mag.matrix[0][0], 9) &&
	       same_bits(&a->mag_alignment[0][0], &b->mag_alignment[0][0], 9) &&
	       same_bits(&a->field_reference_ut, &b->field_reference_ut, 1) &&
	       (!a->has_dip_reference || same_bits(&a->dip_reference_deg, &b->dip_reference_deg, 1)) &&
	       same_bits(a->accel.offset, b->accel.offset, 3) &&
	       same_bits(&a->accel.matrix[0][0], &b->accel.matrix[0][0], 9);
}

static bool is_identity(const struct calibration *cal)
{
	struct calibration id;

	calibration_identity(&id);
	return same_calibration(cal, &id);
}

static void check_round_trip(const struct calibration *cal, const struct calib_file_meta *meta)
{
	struct calibration again;
	struct calib_file_meta meta_out = *meta, meta_again;
	struct error_info err;
	char *text = NULL;
	size_t len = 0;
	FILE *mem = open_memstream(&text, &len);
	int rc;

	if (!mem)
		abort();
	/* The quality report is informational and not read back: leave it out. */
	meta_out.has_quality = false;
	rc = calib_file_write(mem, cal, &meta_out, &err);
	fclose(mem);
	FUZZ_REQUIRE(rc == 0, "a loaded calibration cannot be written back: %s", err.text);
	rc = calib_file_parse(text, len, "rewritten.json", &again, &meta_again, &err);
	FUZZ_REQUIRE(rc == 0, "a rewritten calibration does not load: %s\n%s", err.text, text);
	FUZZ_REQUIRE(same_calibration(cal, &again), "parameters changed in the round trip:\n%s", text);
	FUZZ_REQUIRE(strcmp(meta->method, meta_again.method) == 0, "method '%s' became '%s'", meta->method,
		     meta_again.method);
	FUZZ_REQUIRE(strcmp(meta->sensor_part, meta_again.sensor_part) == 0, "sensor_part changed");
	FUZZ_REQUIRE(strcmp(meta->method_reason, meta_again.method_reason) == 0, "method_reason changed");
	/* An empty "created" is written as the current time (calib_file.h). */
	FUZZ_REQUIRE(meta->created[0] == '\0' || strcmp(meta->created, meta_again.created) == 0, "created changed");
	FUZZ_REQUIRE(meta->sample_count == meta_again.sample_count, "sample_count changed");
	free(text);
}

/* Parse text and check every property; returns parse's rc with err filled. */
static int check_text(const char *text, size_t size, struct error_info *err)
{
	struct calibration cal;
	struct calib_file_meta meta;
	int rc;

	/* Text that is not JSON leaves cal untouched, the rest resets it: start from identity. */
	calibration_identity(&cal);
	rc = calib_file_parse(text, size, "fuzz.json", &cal, &meta, err);
	FUZZ_REQUIRE(rc == 0 || rc == -EINVAL, "rc %d", rc);
	FUZZ_NOTE("%s", rc == 0 ? "accepted" : err->text);
	if (rc != 0) {
		FUZZ_REQUIRE(err->code == rc && strstr(err->text, "fuzz.json") != NULL, "message: %s", err->text);
		FUZZ_REQUIRE(is_identity(&cal), "a refused file left parameters behind");
	} else {
		FUZZ_REQUIRE(meta.version == CALIB_FILE_VERSION, "version %d", meta.version);
		for (int r = 0; r < 3; r++)
			for (int c = 0; c < 3; c++)
				FUZZ_REQUIRE(isfinite(cal.mag.matrix[r][c]) && isfinite(cal.accel.matrix[r][c]),
					     "non-finite matrix accepted");
		check_round_trip(&cal, &meta);
	}
	/* meta and err are optional. */
	FUZZ_REQUIRE(calib_file_parse(text, size, "fuzz.json", &cal, NULL, NULL) == rc, "rc differs without meta");
	return rc;
}

/* Nearly every mutation of a parameter breaks the checksum, which would keep the fuzzer out
 * of everything behind it. So a file refused only for its checksum is tried once more with the
 * checksum the parser expected (from its message), re-serialised by jansson. */
static void retry_with_checksum(const char *text, size_t size, const char *message)
{
	static const char marker[] = "does not match the parameters (";
	const char *at = strstr(message, marker);
	char sum[32];
	json_t *root;
	char *fixed;

	if (!at || sscanf(at + strlen(marker), "%31[^)]", sum) != 1)
		return;
	root = json_loadb(text, size, JSON_REJECT_DUPLICATES, NULL);
	if (!json_is_object(root) || json_object_set_new(root, "checksum", json_string(sum)) != 0) {
		json_decref(root);
		return;
	}
	fixed = json_dumps(root, JSON_REAL_PRECISION(17));
	json_decref(root);
	if (fixed) {
		struct error_info err;

		FUZZ_NOTE("retrying with checksum %s", sum);
		check_text(fixed, strlen(fixed), &err);
		free(fixed);
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct error_info err;
	char *text = fuzz_exact(data, size);

	if (check_text(text, size, &err) == -EINVAL)
		retry_with_checksum(text, size, err.text);
	free(text);
	return 0;
}
