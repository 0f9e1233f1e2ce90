/* calib_pipeline: from raw samples to a complete calibration, the one sequence that
 * `headingd fit`, `headingd calibrate` (through the daemon) and the benchmarks share:
 *
 *   magnetometer fit (method or the ladder) -> quality report and verdict
 *   -> accelerometer fit (optional) -> magnetometer-to-accelerometer alignment
 *   -> struct calibration + file metadata + the heading error it should give.
 *
 * Pure: no I/O, no globals. */
#ifndef HEADINGD_CALIB_PIPELINE_H
#define HEADINGD_CALIB_PIPELINE_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

#include "headingd/calib/calib_file.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/engine/calib_model.h"
#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"

struct calib_pipeline_options {
	enum calib_method method;      /* AUTO = the ladder */
	double expected_field_ut;      /* WMM total field at the site, 0 = unknown */
	double inclination_deg;        /* WMM inclination for the error estimate; NAN = unknown */
	double range_ut;               /* sensor full scale, 0 = unchecked */
	double max_residual_pct;       /* default 5 */
	double min_coverage;           /* share of the sphere a non-planar fit needs, default 0.4:
	                                  an ellipsoid from one side of the sphere extrapolates */
	bool accel;                    /* also fit the accelerometer */
	bool align;                    /* estimate the mag-to-accel rotation (default true) */
	const char *sensor_part;       /* for the file, "" unknown */
};

struct calib_pipeline_result {
	struct calib_fit_result fit;
	struct calib_quality quality;
	bool has_accel_fit;
	struct calib_fit_result accel_fit;
	char accel_note[ERROR_INFO_TEXT_MAX];  /* why the accelerometer was not calibrated */
	bool aligned;
	struct calib_alignment alignment;
	char align_note[ERROR_INFO_TEXT_MAX];  /* why no alignment was estimated */
	double expected_error_deg;     /* heading error the residual implies (1 sigma) */
	const char *planar_reference;  /* planar fits: "wmm" (offset along the normal from the
	                                  site's vertical field) or "recording" (gate references
	                                  from the recording); NULL otherwise */
	struct calib_planar_coupling planar_coupling;  /* planar fits: the horizontal field's
	                                                  coupling into the vertical, fitted and
	                                                  applied (or why not, in its verdict) */
	struct calibration calibration;
	struct calib_file_meta meta;
};

void calib_pipeline_options_defaults(struct calib_pipeline_options *opt);

/* Run it all on n samples (rows without mag are skipped; accel only where present).
 * 0 with out filled (out->quality.accepted says whether to use it), or a negative errno
 * when no fit could be made at all. */
int calib_pipeline_run(const struct sample *samples, size_t n, const struct calib_pipeline_options *opt,
		       struct calib_pipeline_result *out, struct error_info *err);

/* The report as a JSON object (new reference): what `fit --json` prints and the daemon
 * sends to `headingd calibrate`. written may be NULL. */
json_t *calib_pipeline_report_json(const struct calib_pipeline_result *res, const char *written);

#endif
