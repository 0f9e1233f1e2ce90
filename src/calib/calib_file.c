/* calib_file: calibration JSON writer and parser (see include/headingd/calib/calib_file.h). */
#include "headingd/calib/calib_file.h"

#include <errno.h>
#include <inttypes.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/base/atomic_file.h"
#include "headingd/calib/calib_plausible.h"

#define FIX_HINT "run `headingd fit` (or `headingd calibrate`) again to make a new one"

struct fnv {
	uint64_t h;
};

static void fnv_text(struct fnv *f, const char *s)
{
	for (; *s; s++) {
		f->h ^= (unsigned char)*s;
		f->h *= 1099511628211ull;
	}
}

static void fnv_number(struct fnv *f, double v)
{
	char buf[40];

	snprintf(buf, sizeof(buf), "%.17g;", v);
	fnv_text(f, buf);
}

static void fnv_matrix(struct fnv *f, const double m[3][3])
{
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			fnv_number(f, m[r][c]);
}

void calib_file_checksum(const struct calibration *cal, const char *method, char out[32])
{
	struct fnv f = {14695981039346656037ull};
	char head[96];

	snprintf(head, sizeof(head), "v%d|%s|mag%d|acc%d|dip%d|", CALIB_FILE_VERSION, method ? method : "",
		 cal->has_mag, cal->has_accel, cal->has_dip_reference);
	fnv_text(&f, head);
	if (cal->has_mag) {
		for (int a = 0; a < 3; a++)
			fnv_number(&f, cal->mag.offset[a]);
		fnv_matrix(&f, cal->mag.matrix);
		fnv_matrix(&f, cal->mag_alignment);
		fnv_number(&f, cal->field_reference_ut);
		if (cal->has_dip_reference)
			fnv_number(&f, cal->dip_reference_deg);
	}
	if (cal->has_accel) {
		for (int a = 0; a < 3; a++)
			fnv_number(&f, cal->accel.offset[a]);
		fnv_matrix(&f, cal->accel.matrix);
	}
	snprintf(out, 32, "fnv1a64:%016" PRIx64, f.h);
}

static json_t *vector_json(const double v[3])
{
	return json_pack("[f,f,f]", v[0], v[1], v[2]);
}

static json_t *matrix_json(const double m[3][3])
{
	return json_pack("[o,o,o]", vector_json(m[0]), vector_json(m[1]), vector_json(m[2]));
}

static json_t *quality_json(const struct calib_quality *q)
{
	return json_pack("{s:s,s:I,s:I,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:o,s:f,s:o,s:b,s:s}",
			 "method", calib_method_name(q->method),
			 "samples", (json_int_t)q->sample_count, "outliers", (json_int_t)q->outlier_count,
			 "residual_rms_pct", q->residual_rms_pct, "coverage_pct", 100.0 * q->coverage,
			 "largest_gap_deg", q->largest_gap_deg,
			 "condition_number", isfinite(q->condition_number) ? q->condition_number : 1e300,
			 "fitted_field", q->fitted_field, "expected_field", q->expected_field,
			 "field_error_pct", q->field_error_pct, "w_eigenvalues", vector_json(q->w_eigenvalues),
			 "max_abs_offset", q->max_abs_offset,
			 "alignment_deg", q->has_alignment ? json_real(q->alignment_deg) : json_null(),
			 "accepted", q->accepted, "reasons", q->reasons);
}

/* The informational numbers status and the report show (outside the checksum: they do not
 * change what is applied). Missing or malformed entries read as NAN. */
/* A text field, whole or not at all: cutting it could split a UTF-8 character, and then the
 * file could be read but never written back. Absent fields stay empty. */
static int copy_text_field(const json_t *root, const char *key, char *dst, size_t size, const char *name,
			   struct error_info *err)
{
	const json_t *v = json_object_get(root, key);

	if (!json_is_string(v))
		return 0;
	if (json_string_length(v) >= size)
		return error_info_set(err, -EINVAL, "%s: \"%s\" is longer than %zu bytes: " FIX_HINT, name, key,
				      size - 1);
	memcpy(dst, json_string_value(v), json_string_length(v) + 1);
	return 0;
}

static double number_or_nan(const json_t *obj, const char *key)
{
	const json_t *v = json_object_get(obj, key);

	return json_is_number(v) ? json_number_value(v) : NAN;
}

static void quality_from_json(const json_t *q_json, struct calib_quality *q)
{
	const json_t *alignment = json_object_get(q_json, "alignment_deg");

	memset(q, 0, sizeof(*q));
	calib_method_parse(json_string_value(json_object_get(q_json, "method")) ?: "auto", &q->method);
	q->sample_count = (size_t)json_integer_value(json_object_get(q_json, "samples"));
	q->outlier_count = (size_t)json_integer_value(json_object_get(q_json, "outliers"));
	q->residual_rms_pct = number_or_nan(q_json, "residual_rms_pct");
	q->coverage = number_or_nan(q_json, "coverage_pct") / 100.0;
	q->largest_gap_deg = number_or_nan(q_json, "largest_gap_deg");
	q->condition_number = number_or_nan(q_json, "condition_number");
	q->fitted_field = number_or_nan(q_json, "fitted_field");
	q->expected_field = number_or_nan(q_json, "expected_field");
	q->field_error_pct = number_or_nan(q_json, "field_error_pct");
	q->max_abs_offset = number_or_nan(q_json, "max_abs_offset");
	q->has_alignment = json_is_number(alignment);
	q->alignment_deg = q->has_alignment ? json_number_value(alignment) : NAN;
	q->accepted = json_is_true(json_object_get(q_json, "accepted"));
	snprintf(q->reasons, sizeof(q->reasons), "%s", json_string_value(json_object_get(q_json, "reasons")) ?: "");
}

static json_t *calibration_json(const struct calibration *cal, const struct calib_file_meta *meta)
{
	char created[32], checksum[32];
	json_t *root, *mag = json_null(), *accel = json_null();

	if (meta->created[0]) {
		snprintf(created, sizeof(created), "%s", meta->created);
	} else {
		time_t now = time(NULL);
		struct tm tm;

		gmtime_r(&now, &tm);
		strftime(created, sizeof(created), "%Y-%m-%dT%H:%M:%SZ", &tm);
	}
	calib_file_checksum(cal, meta->method, checksum);
	if (cal->has_mag)
		mag = json_pack("{s:o,s:o,s:o,s:f,s:o}", "offset_ut", vector_json(cal->mag.offset),
				"matrix", matrix_json(cal->mag.matrix), "alignment", matrix_json(cal->mag_alignment),
				"field_reference_ut", cal->field_reference_ut, "dip_reference_deg",
				cal->has_dip_reference ? json_real(cal->dip_reference_deg) : json_null());
	if (cal->has_accel)
		accel = json_pack("{s:o,s:o}", "offset_mps2", vector_json(cal->accel.offset), "matrix",
				  matrix_json(cal->accel.matrix));
	root = json_pack("{s:s,s:i,s:s,s:s,s:I,s:s,s:s,s:o,s:o,s:o,s:s}", "format", CALIB_FILE_FORMAT,
			 "version", CALIB_FILE_VERSION, "created", created, "sensor_part", meta->sensor_part,
			 "sample_count", (json_int_t)meta->sample_count, "method", meta->method,
			 "method_reason", meta->method_reason, "mag", mag, "accel", accel,
			 "quality", meta->has_quality ? quality_json(&meta->quality) : json_null(),
			 "checksum", checksum);
	return root;
}

int calib_file_write(FILE *out, const struct calibration *cal, const struct calib_file_meta *meta,
		     struct error_info *err)
{
	json_t *root = calibration_json(cal, meta);
	int rc;

	if (!root)
		return error_info_set(err, -ENOMEM, "cannot build the calibration JSON (out of memory or a "
				      "non-finite parameter): refit");
	rc = json_dumpf(root, out, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
	json_decref(root);
	if (rc != 0 || fputc('\n', out) == EOF || fflush(out) != 0)
		return error_info_set(err, -EIO, "writing the calibration failed: check disk space and permissions");
	return 0;
}

int calib_file_write_path(const char *path, const struct calibration *cal,
			  const struct calib_file_meta *meta, struct error_info *err)
{
	FILE *f = fopen(path, "w");
	int rc;

	if (!f)
		return error_info_set(err, -errno, "cannot create %s: %s; check the directory exists and is writable",
				      path, strerror(errno));
	rc = calib_file_write(f, cal, meta, err);
	if (fclose(f) != 0 && rc == 0)
		rc = error_info_set(err, -EIO, "closing %s failed: check disk space", path);
	if (rc)
		error_info_prefix(err, "%s", path);
	return rc;
}

static int read_vector(json_t *arr, double out[3])
{
	if (!json_is_array(arr) || json_array_size(arr) != 3)
		return -1;
	for (size_t i = 0; i < 3; i++) {
		json_t *v = json_array_get(arr, i);

		if (!json_is_number(v))
			return -1;
		out[i] = json_number_value(v);
	}
	return 0;
}

static int read_matrix(json_t *arr, double out[3][3])
{
	if (!json_is_array(arr) || json_array_size(arr) != 3)
		return -1;
	for (size_t r = 0; r < 3; r++)
		if (read_vector(json_array_get(arr, r), out[r]) != 0)
			return -1;
	return 0;
}

static int parse_root(json_t *root, const char *name, struct calibration *cal, struct calib_file_meta *meta,
		      struct error_info *err)
{
	json_t *fmt = json_object_get(root, "format"), *ver = json_object_get(root, "version");
	json_t *mag, *accel, *sum, *method;
	char expect[32], why[200];

	if (!json_is_string(fmt) || strcmp(json_string_value(fmt), CALIB_FILE_FORMAT) != 0)
		return error_info_set(err, -EINVAL, "%s is not a headingd calibration file (no \"format\": \"%s\"): "
				      "point the configuration at the file written by `headingd fit`", name,
				      CALIB_FILE_FORMAT);
	if (!ver)
		return error_info_set(err, -EINVAL, "%s has no calibration format \"version\"; this headingd reads "
				      "version %d: " FIX_HINT, name, CALIB_FILE_VERSION);
	if (!json_is_integer(ver))
		return error_info_set(err, -EINVAL, "%s: \"version\" must be an integer (this headingd reads version "
				      "%d): " FIX_HINT, name, CALIB_FILE_VERSION);
	if (json_integer_value(ver) != CALIB_FILE_VERSION)
		return error_info_set(err, -EINVAL, "%s has calibration format version %" JSON_INTEGER_FORMAT ", this "
				      "headingd reads version %d: " FIX_HINT, name, json_integer_value(ver),
				      CALIB_FILE_VERSION);
	meta->version = (int)json_integer_value(ver);
	method = json_object_get(root, "method");
	if (!json_is_string(method))
		return error_info_set(err, -EINVAL, "%s: \"method\" is missing: " FIX_HINT, name);
	if (copy_text_field(root, "method", meta->method, sizeof(meta->method), name, err) < 0 ||
	    copy_text_field(root, "method_reason", meta->method_reason, sizeof(meta->method_reason), name, err) < 0 ||
	    copy_text_field(root, "sensor_part", meta->sensor_part, sizeof(meta->sensor_part), name, err) < 0 ||
	    copy_text_field(root, "created", meta->created, sizeof(meta->created), name, err) < 0)
		return -EINVAL;
	if (json_is_integer(json_object_get(root, "sample_count")))
		meta->sample_count = (size_t)json_integer_value(json_object_get(root, "sample_count"));
	meta->has_quality = json_is_object(json_object_get(root, "quality"));
	if (meta->has_quality)
		quality_from_json(json_object_get(root, "quality"), &meta->quality);

	calibration_identity(cal);
	mag = json_object_get(root, "mag");
	if (json_is_object(mag)) {
		json_t *dip = json_object_get(mag, "dip_reference_deg"), *ref = json_object_get(mag, "field_reference_ut");

		if (read_vector(json_object_get(mag, "offset_ut"), cal->mag.offset) ||
		    read_matrix(json_object_get(mag, "matrix"), cal->mag.matrix) ||
		    read_matrix(json_object_get(mag, "alignment"), cal->mag_alignment) || !json_is_number(ref))
			return error_info_set(err, -EINVAL, "%s: the \"mag\" section is incomplete (offset_ut, matrix, "
					      "alignment, field_reference_ut): the file is damaged; " FIX_HINT, name);
		cal->has_mag = true;
		cal->field_reference_ut = json_number_value(ref);
		if (json_is_number(dip)) {
			cal->has_dip_reference = true;
			cal->dip_reference_deg = json_number_value(dip);
		}
	} else if (!json_is_null(mag)) {
		return error_info_set(err, -EINVAL, "%s: \"mag\" must be an object or null: " FIX_HINT, name);
	}
	accel = json_object_get(root, "accel");
	if (json_is_object(accel)) {
		if (read_vector(json_object_get(accel, "offset_mps2"), cal->accel.offset) ||
		    read_matrix(json_object_get(accel, "matrix"), cal->accel.matrix))
			return error_info_set(err, -EINVAL, "%s: the \"accel\" section is incomplete: the file is "
					      "damaged; " FIX_HINT, name);
		cal->has_accel = true;
	}
	sum = json_object_get(root, "checksum");
	calib_file_checksum(cal, meta->method, expect);
	/* The file's own checksum is not quoted: a message never repeats what a file holds (it
	 * may be any file, and the message reaches every status client). */
	if (!json_is_string(sum) || strcmp(json_string_value(sum), expect) != 0)
		return error_info_set(err, -EINVAL, "%s is damaged: its checksum %s the parameters; it was edited "
				      "or corrupted. " FIX_HINT, name,
				      json_is_string(sum) ? "does not match" : "is missing, so nothing vouches for");
	if (calib_plausible_check(cal, strcmp(meta->method, "planar") == 0, why, sizeof(why)) < 0)
		return error_info_set(err, -EINVAL, "%s is not a plausible calibration: %s. " FIX_HINT, name, why);
	return 0;
}

int calib_file_parse(const char *text, size_t len, const char *name, struct calibration *cal,
		     struct calib_file_meta *meta, struct error_info *err)
{
	struct calib_file_meta scratch;
	json_error_t jerr;
	json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
	int rc;

	if (!meta)
		meta = &scratch;
	memset(meta, 0, sizeof(*meta));
	if (!root) {
		/* jansson's text ends "near '<token>'": cut it, the token is the file's content */
		char *near = strstr(jerr.text, " near ");

		if (near)
			*near = '\0';
		return error_info_set(err, -EINVAL, "%s is not valid JSON (line %d, column %d: %s): the file is damaged; "
				      FIX_HINT, name, jerr.line, jerr.column, jerr.text);
	}
	if (!json_is_object(root)) {
		json_decref(root);
		return error_info_set(err, -EINVAL, "%s is not a headingd calibration file (top level is not an "
				      "object): " FIX_HINT, name);
	}
	rc = parse_root(root, name, cal, meta, err);
	json_decref(root);
	if (rc)
		calibration_identity(cal);
	return rc;
}

int calib_file_read_path(const char *path, struct calibration *cal, struct calib_file_meta *meta,
			 struct error_info *err)
{
	char *text = NULL;
	size_t len = 0;
	int rc = atomic_file_read(path, ATOMIC_FILE_STATE_MAX_BYTES, &text, &len, err);

	if (rc == -ENOENT || rc == -EACCES)
		return error_info_set(err, rc, "cannot open calibration %s: %s; run `headingd fit` or fix the path",
				      path, strerror(-rc));
	if (rc < 0)
		return rc;
	rc = calib_file_parse(text, len, path, cal, meta, err);
	free(text);
	return rc;
}
