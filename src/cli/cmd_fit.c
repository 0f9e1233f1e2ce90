/* cmd_fit: `headingd fit` - calibrate offline from a raw CSV recording or an LCM log.
 *
 *   headingd fit --input RAW.csv|LOG.lcmlog [--channel NAME] --output CAL.json
 *                [--method auto|ellipsoid|diagonal|sphere|planar|minmax] [--expected-field UT]
 *                [--range UT] [--max-residual PCT]
 *                [--sensor-part NAME] [--accel] [--no-align] [--force] [--json]
 *
 * Imperative shell over the pure fits: read, fit, judge, align, write, report. A rejected fit
 * is not written (exit 2) unless --force; errors exit 1. */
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
#include "headingd/base/vec3.h"

struct fit_args {
	const char *input, *output, *sensor_part, *config, *date;
	const char *channel;   /* --channel: the raw samples' channel in an LCM log */
	enum calib_method method;
	double expected_field_ut, range_ut, max_residual_pct;
	bool json, accel, align, force;
	bool max_residual_given;  /* --max-residual on the command line outranks --config's */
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
		"  --force           write the file even when the quality checks reject the fit\n");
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
		{"channel", required_argument, NULL, 'C'},
		{NULL, 0, NULL, 0},
	};
	int c;

	memset(a, 0, sizeof(*a));
	a->method = CALIB_METHOD_AUTO;
	a->max_residual_pct = 5.0;
	a->align = true;
	a->sensor_part = "";
	optind = 1;
	while ((c = getopt_long(argc, argv, "i:o:m:e:r:R:p:anfjhc:d:C:", opts, NULL)) != -1) {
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

static void print_human(const struct calib_pipeline_result *res, const char *written)
{
	const struct calib_fit_result *fit = &res->fit;
	const struct calib_quality *q = &res->quality;
	const struct calibration *cal = &res->calibration;
	const struct calib_alignment *al = &res->alignment;

	printf("method: %s\n  why: %s\n", calib_method_name(fit->method), fit->reason);
	printf("samples: %zu (%zu outliers rejected)\n", q->sample_count, q->outlier_count);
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

int cmd_fit_main(int argc, char **argv)
{
	struct fit_args a;
	struct raw_recording rec;
	struct error_info err;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *res = NULL;
	const char *written = NULL;
	int rc = parse_args(argc, argv, &a), status = 1;

	if (rc)
		return rc > 0 ? 0 : 1;
	if (raw_input_read(a.input, a.channel, a.config, &rec, NULL, &err) != 0) {
		fprintf(stderr, "headingd fit: %s\n", err.text);
		return 1;
	}
	if (!rec.has_mag) {
		fprintf(stderr, "headingd fit: %s has no mx,my,mz columns: record with `headingd record`\n", a.input);
		goto out;
	}
	if (rec.rows_without_mag)
		fprintf(stderr, "headingd fit: %s: skipped %zu of %zu rows without a magnetometer reading "
			"(mx,my,mz empty)\n", a.input, rec.rows_without_mag, rec.count);
	if (a.accel && !rec.has_accel)
		fprintf(stderr, "headingd fit: %s has no ax,ay,az columns: accelerometer not calibrated\n", a.input);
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
	if (calib_pipeline_run(rec.samples, rec.count, &opt, res, &err) != 0) {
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

		json_dumpf(o, stdout, JSON_COMPACT | JSON_REAL_PRECISION(10));
		putchar('\n');
		json_decref(o);
	} else {
		print_human(res, written);
	}
	if (!res->quality.accepted && !written)
		fprintf(stderr, "headingd fit: the fit was rejected (%s); %s not written (use --force to write it anyway)\n",
			res->quality.reasons, a.output);
	status = res->quality.accepted ? 0 : 2;
out:
	free(res);
	raw_recording_free(&rec);
	return status;
}
