/* cmd_fit: `headingd fit` - calibrate offline from a raw CSV recording or an LCM log.
 *
 *   headingd fit --input RAW.csv|LOG.lcmlog [--channel NAME] --output CAL.json
 *                [--method auto|ellipsoid|diagonal|sphere|planar|minmax] [--expected-field UT]
 *                [--range UT] [--max-residual PCT]
 *                [--sensor-part NAME] [--accel] [--no-align] [--force] [--json] [--max-samples N]
 *
 * Imperative shell over the pure fits: read, fit, judge, align, write, report. A rejected fit
 * is not written (exit 2) unless --force; errors exit 1. The input is streamed into a
 * sample_reservoir of at most --max-samples samples (default FIT_MAX_SAMPLES_DEFAULT): a
 * longer recording is fitted on a seeded random choice of whole 1-s blocks of it (the same
 * choice every run), which the report says; memory is then independent of its length. */
#include <errno.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "headingd/calib/calib_file.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/cli/commands.h"
#include "headingd/config/config.h"
#include "headingd/geo/geomag.h"
#include "headingd/config/site_reference.h"
#include "headingd/cli/raw_input.h"
#include "headingd/recording/raw_csv.h"
#include "headingd/calib/sphere_coverage.h"
#include "headingd/base/sample_reservoir.h"
#include "headingd/base/vec3.h"

/* 50 k samples (over 8 min at 100 Hz, several tumbles) keep fit's peak memory near 20 MB
 * (measured: 19.8 MB at 50 k, 31 MB at 100 k) and its time well under a second; rows are
 * kept in blocks of 100 (1 s at 100 Hz) so that neighbouring rows stay neighbours. The seed
 * is fixed: a fit of the same file is the same fit. */
#define FIT_MAX_SAMPLES_DEFAULT 50000
#define FIT_BLOCK_ROWS 100
#define FIT_RESERVOIR_SEED 14u

struct fit_args {
	const char *input, *output, *sensor_part, *config, *date;
	const char *channel;   /* --channel: the raw samples' channel in an LCM log */
	enum calib_method method;
	double expected_field_ut, range_ut, max_residual_pct;
	bool json, accel, align, force;
	bool max_residual_given;  /* --max-residual on the command line outranks --config's */
	size_t max_samples;       /* --max-samples */
};

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headingd fit --input RAW.csv|LOG.lcmlog [--channel NAME] --output CAL.json\n"
		"                    [--method auto|ellipsoid|diagonal|sphere|planar|minmax]\n"
		"                    [--expected-field UT] [--range UT] [--max-residual PCT] [--sensor-part NAME]\n"
		"                    [--accel] [--no-align] [--force] [--json] [--config CONF [--date YYYY-MM-DD]]\n"
		"  --input           a raw CSV (headingd record) or an LCM log (lcm-logger), told apart by content\n"
		"  --channel         the log's channel of headingd.raw_sample_t (default: CONF's [lcm] raw_channel,\n"
		"                    else HEADING_RAW)\n"
		"  --expected-field  WMM total field at the site (see `headingd declination`); 0 = use the fitted radius\n"
		"  --config          take the site from CONF's [location]: the WMM total field (scale and check) and\n"
		"                    inclination (expected heading error) at --date (default today), and the\n"
		"                    residual limit from its [calibration] max_residual_pct (the daemon's)\n"
		"  --max-residual    reject a fit whose residual RMS exceeds PCT %% of the field (default 5,\n"
		"                    or CONF's max_residual_pct)\n"
		"  --range           sensor full scale in uT (offsets beyond it are rejected)\n"
		"  --accel           also calibrate the accelerometer (tumble or six-position data)\n"
		"  --no-align        skip the magnetometer-to-accelerometer alignment\n"
		"  --force           write the file even when the quality checks reject the fit\n"
		"  --max-samples N   fit at most N samples (default %d): a longer recording is fitted on a\n"
		"                    seeded random choice of 1-s blocks of it, and the report says so\n",
		FIT_MAX_SAMPLES_DEFAULT);
}

static int parse_number(const char *text, const char *what, double *out)
{
	char *end;

	errno = 0;
	*out = strtod(text, &end);
	if (errno || end == text || *end || !isfinite(*out) || *out < 0.0) {
		fprintf(stderr, "headingd fit: %s '%s' is not a non-negative number\n", what, text);
		return -EINVAL;
	}
	return 0;
}

static int parse_args(int argc, char **argv, struct fit_args *a)
{
	static const struct option opts[] = {
		{"input", required_argument, NULL, 'i'},      {"output", required_argument, NULL, 'o'},
		{"method", required_argument, NULL, 'm'},     {"expected-field", required_argument, NULL, 'e'},
		{"range", required_argument, NULL, 'r'},      {"max-residual", required_argument, NULL, 'R'},
		{"sensor-part", required_argument, NULL, 'p'}, {"accel", no_argument, NULL, 'a'},
		{"no-align", no_argument, NULL, 'n'},         {"force", no_argument, NULL, 'f'},
		{"json", no_argument, NULL, 'j'},             {"help", no_argument, NULL, 'h'},
		{"config", required_argument, NULL, 'c'},     {"date", required_argument, NULL, 'd'},
		{"channel", required_argument, NULL, 'C'},   {"max-samples", required_argument, NULL, 'M'},
		{NULL, 0, NULL, 0},
	};
	int c;

	memset(a, 0, sizeof(*a));
	a->method = CALIB_METHOD_AUTO;
	a->max_residual_pct = 5.0;
	a->align = true;
	a->sensor_part = "";
	a->max_samples = FIT_MAX_SAMPLES_DEFAULT;
	optind = 1;
	while ((c = getopt_long(argc, argv, "i:o:m:e:r:R:p:anfjhc:d:C:M:", opts, NULL)) != -1) {
		switch (c) {
		case 'i': a->input = optarg; break;
		case 'o': a->output = optarg; break;
		case 'm':
			if (calib_method_parse(optarg, &a->method) != 0) {
				fprintf(stderr, "headingd fit: unknown --method '%s' (auto, ellipsoid, diagonal, "
					"sphere, planar, minmax)\n", optarg);
				return -EINVAL;
			}
			break;
		case 'e': if (parse_number(optarg, "--expected-field", &a->expected_field_ut)) return -EINVAL; break;
		case 'r': if (parse_number(optarg, "--range", &a->range_ut)) return -EINVAL; break;
		case 'R':
			if (parse_number(optarg, "--max-residual", &a->max_residual_pct))
				return -EINVAL;
			a->max_residual_given = true;
			break;
		case 'p': a->sensor_part = optarg; break;
		case 'a': a->accel = true; break;
		case 'n': a->align = false; break;
		case 'f': a->force = true; break;
		case 'j': a->json = true; break;
		case 'c': a->config = optarg; break;
		case 'd': a->date = optarg; break;
		case 'C': a->channel = optarg; break;
		case 'M': {
			double n;
			if (parse_number(optarg, "--max-samples", &n))
				return -EINVAL;
			if (n < FIT_BLOCK_ROWS || n > 1e8 || n != floor(n)) {
				fprintf(stderr, "headingd fit: --max-samples %s: give a whole number from %d to "
					"100000000\n", optarg, FIT_BLOCK_ROWS);
				return -EINVAL;
			}
			a->max_samples = (size_t)n;
			break;
		}
		case 'h': usage(stdout); return 1;
		default: usage(stderr); return -EINVAL;
		}
	}
	if (!a->input || !a->output || optind < argc) {
		fprintf(stderr, "headingd fit: --input and --output are required\n");
		usage(stderr);
		return -EINVAL;
	}
	return 0;
}

/* What the fit saw of the input: every row, or a reservoir's subsample. */
struct fit_input {
	size_t rows;        /* rows in the file */
	size_t kept;        /* handed to the fit */
	size_t rows_without_mag, rows_without_accel;  /* their cells empty: skipped by that fit */
	size_t max_samples;
	bool subsampled;
};

static void print_human(const struct calib_pipeline_result *res, const struct fit_input *in, const char *written)
{
	const struct calib_fit_result *fit = &res->fit;
	const struct calib_quality *q = &res->quality;
	const struct calibration *cal = &res->calibration;
	const struct calib_alignment *al = &res->alignment;

	printf("method: %s\n  why: %s\n", calib_method_name(fit->method), fit->reason);
	printf("samples: %zu (%zu outliers rejected)\n", q->sample_count, q->outlier_count);
	if (in->subsampled)
		printf("subsampled: %zu of the %zu rows, whole 1-s blocks chosen at random (seeded; "
		       "--max-samples %zu)\n", in->kept, in->rows, in->max_samples);
	printf("offset: %.3f %.3f %.3f\n", cal->mag.offset[0], cal->mag.offset[1], cal->mag.offset[2]);
	for (int r = 0; r < 3; r++)
		printf("%s %.6f %.6f %.6f\n", r ? "       " : "matrix:", cal->mag.matrix[r][0], cal->mag.matrix[r][1],
		       cal->mag.matrix[r][2]);
	printf("field: fitted %.2f, output reference %.2f", q->fitted_field, cal->field_reference_ut);
	if (q->expected_field > 0.0)
		printf(", expected %.2f (%+.1f %%)", q->expected_field, q->field_error_pct);
	printf("\nresidual: %.3f %% of the field\n", q->residual_rms_pct);
	printf("coverage: %.0f %% of %u equal-area regions, largest gap %.0f deg\n", 100.0 * q->coverage,
	       SPHERE_COVERAGE_DEFAULT_CELLS, q->largest_gap_deg);
	printf("conditioning: %.3g; W eigenvalues %.3f %.3f %.3f\n", q->condition_number, q->w_eigenvalues[0],
	       q->w_eigenvalues[1], q->w_eigenvalues[2]);
	if (res->quality.has_alignment)
		printf("alignment: %s (dip %.2f deg over %zu quasi-static samples)\n", al->verdict,
		       al->dip_reference_deg, al->used);
	else
		printf("alignment: not estimated (%s)\n", res->align_note);
	if (res->has_accel_fit)
		printf("accel: %s, offset %.4f %.4f %.4f m/s^2, residual %.3f %%\n", calib_method_name(res->accel_fit.method),
		       res->accel_fit.model.offset[0], res->accel_fit.model.offset[1], res->accel_fit.model.offset[2],
		       res->accel_fit.residual_rms_pct);
	printf("expected heading error: about %.2f deg (1 sigma)\n", res->expected_error_deg);
	printf("verdict: %s: %s\n", q->accepted ? "ACCEPTED" : "REJECTED", q->reasons);
	if (written)
		printf("written: %s\n", written);
}

/* --config: the site's WMM total field and inclination, unless --expected-field was given,
 * and the residual limit the daemon's `calibrate` applies, unless --max-residual was given:
 * one limit for a calibration whichever way it is made. */
static int site_options(const struct fit_args *a, struct calib_pipeline_options *opt)
{
	static struct headingd_config cfg;
	struct heading_reference ref;
	struct error_info err;
	struct geomag *model = NULL;
	double year = geomag_decimal_year((double)time(NULL));
	int rc;

	if (config_load_file(a->config, &cfg, &err) < 0) {
		fprintf(stderr, "headingd fit: %s\n", err.text);
		return -EINVAL;
	}
	if (!a->max_residual_given)
		opt->max_residual_pct = cfg.calibration.max_residual_pct;
	if (!cfg.location.has_location) {
		fprintf(stderr, "headingd fit: %s has no [location]: the fitted radius sets the scale\n", a->config);
		return 0;
	}
	if (a->date && geomag_decimal_year_parse(a->date, &year) < 0) {
		fprintf(stderr, "headingd fit: --date '%s' is not YYYY-MM-DD\n", a->date);
		return -EINVAL;
	}
	model = site_reference_open_model(&cfg.location, &err);
	rc = model ? site_reference_compute(model, &cfg.location, year, &ref, &err) : -ENOENT;
	geomag_close(model);
	if (rc < 0) {
		fprintf(stderr, "headingd fit: magnetic model: %s\n", err.text);
		return rc;
	}
	if (opt->expected_field_ut <= 0.0)
		opt->expected_field_ut = ref.total_field_ut;
	opt->inclination_deg = ref.inclination_deg;
	return 0;
}

/* Stream the input into the reservoir: 0 with the kept samples at *samples, or 1 (said). */
static int input_collect(const struct fit_args *a, struct sample_reservoir *res, struct fit_input *in,
			 const struct sample **samples)
{
	struct raw_input input;
	struct raw_input_row row;
	struct error_info err;
	int rc;

	if (sample_reservoir_init(res, a->max_samples, FIT_BLOCK_ROWS, FIT_RESERVOIR_SEED) < 0) {
		fprintf(stderr, "headingd fit: out of memory for %zu samples; lower --max-samples\n", a->max_samples);
		return 1;
	}
	if (raw_input_open(a->input, a->channel, a->config, &input, &err) != 0) {
		fprintf(stderr, "headingd fit: %s\n", err.text);
		return 1;
	}
	const struct raw_csv_columns cols = *raw_input_columns(&input);
	/* every row, as the pipeline wants them: rows without mag still carry accel */
	while ((rc = raw_input_next(&input, &row, &err)) == 1)
		sample_reservoir_add(res, &row.row.sample);
	const struct raw_csv_counts counts = *raw_input_counts(&input);
	raw_input_close(&input);
	if (rc < 0) {
		fprintf(stderr, "headingd fit: %s\n", err.text);
		return 1;
	}
	if (!cols.has_mag) {
		fprintf(stderr, "headingd fit: %s has no mx,my,mz columns: record with `headingd record`\n", a->input);
		return 1;
	}
	if (counts.rows_without_mag)
		fprintf(stderr, "headingd fit: %s: skipped %zu of %zu rows without a magnetometer reading "
			"(mx,my,mz empty)\n", a->input, counts.rows_without_mag, counts.rows);
	if (a->accel && !cols.has_accel)
		fprintf(stderr, "headingd fit: %s has no ax,ay,az columns: accelerometer not calibrated\n", a->input);
	else if (a->accel && counts.rows_without_accel)
		fprintf(stderr, "headingd fit: %s: the accelerometer fit skipped %zu of %zu rows without an "
			"accelerometer reading (ax,ay,az empty)\n", a->input, counts.rows_without_accel, counts.rows);
	in->rows = counts.rows;
	in->rows_without_mag = counts.rows_without_mag;
	in->rows_without_accel = counts.rows_without_accel;
	in->kept = sample_reservoir_finish(res, samples);
	in->max_samples = a->max_samples;
	in->subsampled = sample_reservoir_subsampled(res);
	if (in->subsampled)
		fprintf(stderr, "headingd fit: %s: %zu rows, more than --max-samples %zu: fitting %zu of them "
			"(whole 1-s blocks chosen at random, the same every run)\n",
			a->input, counts.rows, a->max_samples, in->kept);
	return 0;
}

int cmd_fit_main(int argc, char **argv)
{
	struct fit_args a;
	struct sample_reservoir reservoir = { 0 };
	struct fit_input in = { 0 };
	const struct sample *samples = NULL;
	struct error_info err;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *res = NULL;
	const char *written = NULL;
	int rc = parse_args(argc, argv, &a), status = 1;

	if (rc)
		return rc > 0 ? 0 : 1;
	if (input_collect(&a, &reservoir, &in, &samples) != 0)
		goto out;
	res = calloc(1, sizeof(*res));
	if (!res) {
		fprintf(stderr, "headingd fit: out of memory\n");
		goto out;
	}
	calib_pipeline_options_defaults(&opt);
	opt.method = a.method;
	opt.expected_field_ut = a.expected_field_ut;
	opt.range_ut = a.range_ut;
	opt.max_residual_pct = a.max_residual_pct;
	opt.accel = a.accel;
	opt.align = a.align;
	opt.sensor_part = a.sensor_part;
	if (a.config && site_options(&a, &opt) < 0)
		goto out;
	if (calib_pipeline_run(samples, in.kept, &opt, res, &err) != 0) {
		fprintf(stderr, "headingd fit: %s: %s\n", a.input, err.text);
		goto out;
	}
	if (res->quality.accepted || a.force) {
		if (calib_file_write_path(a.output, &res->calibration, &res->meta, &err) != 0) {
			fprintf(stderr, "headingd fit: %s\n", err.text);
			goto out;
		}
		written = a.output;
	}
	if (a.json) {
		json_t *o = calib_pipeline_report_json(res, written);

		if (o) {
			json_object_set_new(o, "input_rows", json_integer((json_int_t)in.rows));
			json_object_set_new(o, "subsampled", json_boolean(in.subsampled));
			json_object_set_new(o, "rows_without_mag", json_integer((json_int_t)in.rows_without_mag));
			json_object_set_new(o, "rows_without_accel", json_integer((json_int_t)in.rows_without_accel));
		}
		json_dumpf(o, stdout, JSON_COMPACT | JSON_REAL_PRECISION(10));
		putchar('\n');
		json_decref(o);
	} else {
		print_human(res, &in, written);
	}
	if (!res->quality.accepted && !written)
		fprintf(stderr, "headingd fit: the fit was rejected (%s); %s not written (use --force to write it anyway)\n",
			res->quality.reasons, a.output);
	status = res->quality.accepted ? 0 : 2;
out:
	free(res);
	sample_reservoir_free(&reservoir);
	return status;
}
