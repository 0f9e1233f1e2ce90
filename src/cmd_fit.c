/* cmd_fit: `headingd fit` - calibrate offline from a raw CSV recording.
 *
 *   headingd fit --input RAW.csv --output CAL.json [--method auto|ellipsoid|diagonal|sphere|
 *                planar|minmax] [--expected-field UT] [--range UT] [--max-residual PCT]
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

#include "headingd/calib_file.h"
#include "headingd/calib_fit.h"
#include "headingd/commands.h"
#include "headingd/raw_csv.h"
#include "headingd/vec3.h"

struct fit_args {
	const char *input, *output, *sensor_part;
	enum calib_method method;
	double expected_field_ut, range_ut, max_residual_pct;
	bool json, accel, align, force;
};

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headingd fit --input RAW.csv --output CAL.json [--method auto|ellipsoid|diagonal|sphere|planar|minmax]\n"
		"                    [--expected-field UT] [--range UT] [--max-residual PCT] [--sensor-part NAME]\n"
		"                    [--accel] [--no-align] [--force] [--json]\n"
		"  --expected-field  WMM total field at the site (see `headingd declination`); 0 = use the fitted radius\n"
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
		{NULL, 0, NULL, 0},
	};
	int c;

	memset(a, 0, sizeof(*a));
	a->method = CALIB_METHOD_AUTO;
	a->max_residual_pct = 5.0;
	a->align = true;
	a->sensor_part = "";
	optind = 1;
	while ((c = getopt_long(argc, argv, "i:o:m:e:r:R:p:anfjh", opts, NULL)) != -1) {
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
		case 'R': if (parse_number(optarg, "--max-residual", &a->max_residual_pct)) return -EINVAL; break;
		case 'p': a->sensor_part = optarg; break;
		case 'a': a->accel = true; break;
		case 'n': a->align = false; break;
		case 'f': a->force = true; break;
		case 'j': a->json = true; break;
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

static void print_human(const struct calib_fit_result *fit, const struct calib_quality *q,
			const struct calibration *cal, const struct calib_alignment *al, bool aligned,
			const char *align_note, const struct calib_fit_result *acc, const char *written)
{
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
	printf("coverage: %.0f %% of %u equal-area regions, largest gap %.0f deg\n", 100.0 * q->coverage, 120u,
	       q->largest_gap_deg);
	printf("conditioning: %.3g; W eigenvalues %.3f %.3f %.3f\n", q->condition_number, q->w_eigenvalues[0],
	       q->w_eigenvalues[1], q->w_eigenvalues[2]);
	if (aligned)
		printf("alignment: %.3f deg (dip %.2f deg, dip spread %.3f -> %.3f deg over %zu samples)\n",
		       al->angle_deg, al->dip_reference_deg, al->dip_std_before_deg, al->dip_std_after_deg, al->used);
	else
		printf("alignment: not estimated (%s)\n", align_note);
	if (acc)
		printf("accel: %s, offset %.4f %.4f %.4f m/s^2, residual %.3f %%\n", calib_method_name(acc->method),
		       acc->model.offset[0], acc->model.offset[1], acc->model.offset[2], acc->residual_rms_pct);
	printf("verdict: %s: %s\n", q->accepted ? "ACCEPTED" : "REJECTED", q->reasons);
	if (written)
		printf("written: %s\n", written);
}

static void print_json(const struct calib_fit_result *fit, const struct calib_quality *q,
		       const struct calibration *cal, const struct calib_alignment *al, bool aligned,
		       const char *align_note, const char *written)
{
	json_t *o = json_pack("{s:s,s:s,s:I,s:I,s:[f,f,f],s:[[f,f,f],[f,f,f],[f,f,f]],s:f,s:f,s:f,s:f,s:f,s:f,"
			      "s:f,s:[f,f,f],s:b,s:s,s:o}",
			      "method", calib_method_name(fit->method), "reason", fit->reason,
			      "samples", (json_int_t)q->sample_count, "outliers", (json_int_t)q->outlier_count,
			      "offset", cal->mag.offset[0], cal->mag.offset[1], cal->mag.offset[2],
			      "matrix", cal->mag.matrix[0][0], cal->mag.matrix[0][1], cal->mag.matrix[0][2],
			      cal->mag.matrix[1][0], cal->mag.matrix[1][1], cal->mag.matrix[1][2],
			      cal->mag.matrix[2][0], cal->mag.matrix[2][1], cal->mag.matrix[2][2],
			      "fitted_field", q->fitted_field, "field_reference", cal->field_reference_ut,
			      "expected_field", q->expected_field, "residual_rms_pct", q->residual_rms_pct,
			      "coverage_pct", 100.0 * q->coverage, "largest_gap_deg", q->largest_gap_deg,
			      "condition_number", isfinite(q->condition_number) ? q->condition_number : 1e300,
			      "w_eigenvalues", q->w_eigenvalues[0], q->w_eigenvalues[1], q->w_eigenvalues[2],
			      "accepted", q->accepted, "verdict", q->reasons,
			      "output", written ? json_string(written) : json_null());

	if (o) {
		if (aligned)
			json_object_set_new(o, "alignment", json_pack("{s:f,s:f,s:f,s:f}", "angle_deg", al->angle_deg,
								      "dip_reference_deg", al->dip_reference_deg,
								      "dip_std_before_deg", al->dip_std_before_deg,
								      "dip_std_after_deg", al->dip_std_after_deg));
		else
			json_object_set_new(o, "alignment", json_pack("{s:s}", "skipped", align_note));
		json_dumpf(o, stdout, JSON_COMPACT | JSON_REAL_PRECISION(10));
		putchar('\n');
		json_decref(o);
	}
}

int cmd_fit_main(int argc, char **argv)
{
	struct fit_args a;
	struct raw_recording rec;
	struct error_info err;
	struct calib_fit_options opt;
	struct calib_fit_result fit, acc_fit;
	struct calib_quality_limits lim;
	struct calib_quality q;
	struct calib_alignment al;
	struct calibration cal;
	struct calib_file_meta meta;
	double (*mag)[3] = NULL, (*acc)[3] = NULL;
	size_t n_mag, n_pair = 0;
	bool aligned = false, have_acc_fit = false;
	const char *align_note = "--no-align";
	const char *written = NULL;
	int rc = parse_args(argc, argv, &a), status = 1;

	if (rc)
		return rc > 0 ? 0 : 1;
	if (raw_csv_read_file(a.input, &rec, &err) != 0) {
		fprintf(stderr, "headingd fit: %s\n", err.text);
		return 1;
	}
	if (!rec.has_mag) {
		fprintf(stderr, "headingd fit: %s has no mx,my,mz columns: record with `headingd record`\n", a.input);
		goto out;
	}
	mag = malloc((rec.count + 1) * sizeof(*mag));
	acc = malloc((rec.count + 1) * sizeof(*acc));
	if (!mag || !acc) {
		fprintf(stderr, "headingd fit: out of memory for %zu samples\n", rec.count);
		goto out;
	}
	n_mag = calib_fit_rows_mag(rec.samples, rec.count, mag);
	calib_fit_options_defaults(&opt);
	opt.expected_field = a.expected_field_ut;
	if (calib_fit_run(a.method, (const double (*)[3])mag, n_mag, &opt, &fit, &err) != 0) {
		fprintf(stderr, "headingd fit: %s: %s\n", a.input, err.text);
		goto out;
	}
	calib_quality_limits_defaults(&lim);
	lim.expected_field = a.expected_field_ut;
	lim.range = a.range_ut;
	lim.max_residual_pct = a.max_residual_pct;
	calib_quality_evaluate((const double (*)[3])mag, n_mag, &fit, &lim, &q);

	calibration_identity(&cal);
	cal.has_mag = true;
	cal.mag = fit.model;
	cal.field_reference_ut = fit.field_reference;

	if (a.accel && rec.has_accel) {
		size_t n_acc = calib_fit_rows_accel(rec.samples, rec.count, acc);

		if (calib_accel_fit((const double (*)[3])acc, n_acc, &opt, &acc_fit, &err) == 0) {
			cal.has_accel = true;
			cal.accel = acc_fit.model;
			have_acc_fit = true;
		} else {
			fprintf(stderr, "headingd fit: accelerometer not calibrated: %s\n", err.text);
		}
	}
	if (a.align && !rec.has_accel) {
		align_note = "no accelerometer columns";
	} else if (a.align && fit.method == CALIB_METHOD_PLANAR) {
		align_note = "planar data: without tilts the rotation is not observable";
	} else if (a.align) {
		/* Pairs of calibrated mag and (calibrated) accel from the same rows. */
		for (size_t i = 0; i < rec.count; i++) {
			const struct sample *s = &rec.samples[i];

			if (!s->has_mag || !s->has_accel || s->saturated)
				continue;
			calib_model_apply(&cal.mag, s->mag_ut, mag[n_pair]);
			calibration_apply_accel(&cal, s->accel_mps2, acc[n_pair]);
			n_pair++;
		}
		{
			struct calib_align_options aopt;

			calib_align_options_defaults(&aopt);
			if (calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, n_pair, &aopt, &al,
						 &err) == 0) {
				aligned = true;
				memcpy(cal.mag_alignment, al.matrix, sizeof(al.matrix));
				cal.has_dip_reference = true;
				cal.dip_reference_deg = al.dip_reference_deg;
				q.has_alignment = true;
				q.alignment_deg = al.angle_deg;
				q.dip_std_before_deg = al.dip_std_before_deg;
				q.dip_std_after_deg = al.dip_std_after_deg;
			} else {
				align_note = err.text;
			}
		}
	}

	if (q.accepted || a.force) {
		memset(&meta, 0, sizeof(meta));
		snprintf(meta.method, sizeof(meta.method), "%s", calib_method_name(fit.method));
		snprintf(meta.method_reason, sizeof(meta.method_reason), "%s", fit.reason);
		snprintf(meta.sensor_part, sizeof(meta.sensor_part), "%s", a.sensor_part);
		meta.sample_count = n_mag;
		meta.has_quality = true;
		meta.quality = q;
		if (calib_file_write_path(a.output, &cal, &meta, &err) != 0) {
			fprintf(stderr, "headingd fit: %s\n", err.text);
			goto out;
		}
		written = a.output;
	}
	if (a.json)
		print_json(&fit, &q, &cal, &al, aligned, align_note, written);
	else
		print_human(&fit, &q, &cal, &al, aligned, align_note, have_acc_fit ? &acc_fit : NULL, written);
	if (!q.accepted && !written)
		fprintf(stderr, "headingd fit: the fit was rejected (%s); %s not written (use --force to write it anyway)\n",
			q.reasons, a.output);
	status = q.accepted ? 0 : 2;
out:
	free(mag);
	free(acc);
	raw_recording_free(&rec);
	return status;
}
