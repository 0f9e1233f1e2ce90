/* calib_file: the calibration file, JSON (jansson), versioned and checksummed.
 *
 *   { "format": "headingd-calibration", "version": 1, "created": "2026-01-02T03:04:05Z",
 *     "sensor_part": "lsm303dlhc", "sample_count": 5000, "method": "ellipsoid",
 *     "method_reason": "...",
 *     "mag": { "offset_ut": [3], "matrix": [[3],[3],[3]], "alignment": [[3],[3],[3]],
 *              "field_reference_ut": 50.1, "dip_reference_deg": 66.0 | null },
 *     "accel": { "offset_mps2": [3], "matrix": [[3],[3],[3]] } | null,
 *     "quality": { ... report, informational ... },
 *     "checksum": "fnv1a64:<16 hex digits>" }
 *
 * The checksum is FNV-1a 64 over a canonical text of the version, method and every
 * parameter (each number printed with %.17g, so it survives the JSON round trip exactly).
 * A mismatch means the parameters were edited or damaged: the file is refused.
 * Writing goes to a FILE or a path (not atomic: the recalibration module owns atomic save). */
#ifndef HEADINGD_CALIB_FILE_H
#define HEADINGD_CALIB_FILE_H

#include <stddef.h>
#include <stdio.h>

#include "headingd/calib/calib_fit.h"
#include "headingd/engine/calib_model.h"
#include "headingd/base/error_info.h"

#define CALIB_FILE_FORMAT "headingd-calibration"
#define CALIB_FILE_VERSION 1

struct calib_file_meta {
	char method[32];          /* calib_method_name() of the mag fit */
	char method_reason[CALIB_FIT_REASON_SIZE];  /* the fit's reason (calib_fit.h) */
	char sensor_part[32];     /* e.g. "lsm303dlhc", "" unknown */
	char created[32];         /* ISO 8601 UTC; empty = now when writing */
	size_t sample_count;
	int version;              /* filled by parse */
	bool has_quality;         /* write: include quality; parse: the file had one (its
	                             contents are informational: read back for status, outside the checksum) */
	struct calib_quality quality;
};

/* Serialise to JSON text; returns 0 or -ENOMEM / -EIO. */
int calib_file_write(FILE *out, const struct calibration *cal, const struct calib_file_meta *meta,
		     struct error_info *err);
int calib_file_write_path(const char *path, const struct calibration *cal,
			  const struct calib_file_meta *meta, struct error_info *err);

/* Parse text (len bytes) named `name` in messages. Errors (-EINVAL) say which file, what is
 * wrong (not JSON, not a headingd calibration, unsupported version, damaged: checksum
 * mismatch, missing field) and what to do (run `headingd fit` / `headingd calibrate` again).
 * meta may be NULL. */
int calib_file_parse(const char *text, size_t len, const char *name, struct calibration *cal,
		     struct calib_file_meta *meta, struct error_info *err);
int calib_file_read_path(const char *path, struct calibration *cal, struct calib_file_meta *meta,
			 struct error_info *err);

/* The checksum string ("fnv1a64:...") for these parameters. */
void calib_file_checksum(const struct calibration *cal, const char *method, char out[32]);

#endif
