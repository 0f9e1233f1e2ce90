/* calib_pipeline: fit, judge, align and package a calibration (see calib_pipeline.h). */
#include "headingd/calib/calib_pipeline.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/base/vec3.h"

void calib_pipeline_options_defaults(struct calib_pipeline_options *opt)
{
	memset(opt, 0, sizeof(*opt));
	opt->method = CALIB_METHOD_AUTO;
	opt->inclination_deg = NAN;
	opt->max_residual_pct = 5.0;
	opt->min_coverage = 0.4;
	opt->align = true;
	opt->sensor_part = "";
}

/* A residual of p % of |B| moves the horizontal field's direction by about
 * atan(p/100 / cos I): the steeper the field, the smaller its horizontal part. */
static double expected_heading_error_deg(double residual_pct, double inclination_deg)
{
	double cos_i = cos((isfinite(inclination_deg) ? inclination_deg : 60.0) * RAD_PER_DEG);

	if (cos_i < 0.1)
		cos_i = 0.1;
	return atan(residual_pct / 100.0 / cos_i) * DEG_PER_RAD;
}

static void align(const struct sample *samples, size_t n, struct calib_pipeline_result *out,
		  double (*mag)[3], double (*acc)[3])
{
	struct calib_align_options aopt;
	struct error_info err;
	size_t pairs = 0;

	for (size_t i = 0; i < n; i++) {
		const struct sample *s = &samples[i];

		if (!s->has_mag || !s->has_accel || s->saturated)
			continue;
		calib_model_apply(&out->calibration.mag, s->mag_ut, mag[pairs]);
		calibration_apply_accel(&out->calibration, s->accel_mps2, acc[pairs]);
		pairs++;
	}
	calib_align_options_defaults(&aopt);
	if (calib_align_estimate((const double (*)[3])mag, (const double (*)[3])acc, pairs, &aopt, &out->alignment,
				 &err) != 0) {
		snprintf(out->align_note, sizeof(out->align_note), "%s", err.text);
		return;
	}
	/* Estimated: the dip reference (of quasi-static samples) holds either way; the rotation
	 * only when it helped samples it was not fitted to. */
	out->calibration.has_dip_reference = true;
	out->calibration.dip_reference_deg = out->alignment.dip_reference_deg;
	out->quality.has_alignment = true;
	out->quality.alignment_deg = out->alignment.apply ? out->alignment.angle_deg : 0.0;
	out->quality.dip_std_before_deg = out->alignment.cv_dip_std_before_deg;
	out->quality.dip_std_after_deg = out->alignment.apply ? out->alignment.cv_dip_std_after_deg
							      : out->alignment.cv_dip_std_before_deg;
	if (!out->alignment.apply) {
		snprintf(out->align_note, sizeof(out->align_note), "%s", out->alignment.verdict);
		return;
	}
	out->aligned = true;
	memcpy(out->calibration.mag_alignment, out->alignment.matrix, sizeof(out->alignment.matrix));
}

static void judge(const double (*mag)[3], size_t n, const struct calib_fit_result *fit,
		  const struct calib_pipeline_options *opt, struct calib_quality *q)
{
	struct calib_quality_limits lim;

	calib_quality_limits_defaults(&lim);
	lim.expected_field = opt->expected_field_ut;
	lim.range = opt->range_ut;
	lim.max_residual_pct = opt->max_residual_pct;
	/* A planar fit covers a ring by design: coverage of the sphere is not its measure. */
	lim.min_coverage = fit->method == CALIB_METHOD_PLANAR ? 0.0 : opt->min_coverage;
	calib_quality_evaluate(mag, n, fit, &lim, q);
}

/* The rungs' quality verdicts and the planar coupling's are quoted whole: CALIB_FIT_REASON_SIZE
 * counts each at this length. */
_Static_assert(sizeof(((struct calib_quality *)0)->reasons) <= CALIB_REASON_STEP_MAX,
	       "a rung's verdict fits its entry of the reason");
_Static_assert(sizeof(((struct calib_planar_coupling *)0)->verdict) <= CALIB_REASON_STEP_MAX,
	       "the coupling's verdict fits the planar part of the reason");

/* The ladder with the verdict in the loop: a rung whose fit fails, is implausible or is
 * rejected by the quality checks hands over to the next one, and the reason lists each rung
 * tried and why it was left. When no rung is accepted, the first fit made is kept (with its
 * rejection), so `fit --force` writes the richest model the data allowed. */
static int fit_ladder(const double (*mag)[3], size_t n, const struct calib_fit_options *fopt,
		      const struct calib_pipeline_options *opt, struct calib_pipeline_result *out,
		      struct error_info *err)
{
	struct calib_identifiability id;
	struct calib_fit_result *fit = malloc(sizeof(*fit));
	struct calib_quality *q = malloc(sizeof(*q));
	char *why = malloc(sizeof(out->fit.reason));
	bool kept = false;
	enum calib_method method;

	if (!fit || !q || !why) {
		free(fit), free(q), free(why);
		return error_info_set(err, -ENOMEM, "out of memory for the calibration ladder");
	}
	if (n < 12) {
		free(fit), free(q), free(why);
		return error_info_set(err, -EINVAL, "only %zu samples: record at least a few hundred while "
				      "rotating the sensor through all orientations", n);
	}
	calib_fit_identifiability(mag, n, &id);
	snprintf(why, sizeof(out->fit.reason), "%s", id.reason);
	for (method = id.richest; method != CALIB_METHOD_AUTO; method = calib_fit_rung_next(&id, method)) {
		struct error_info step_err;

		error_info_clear(&step_err);
		if (calib_fit_rung(method, mag, n, fopt, fit, &step_err) != 0) {
			calib_fit_reason_append(why, sizeof(out->fit.reason), "; %s failed: %s",
						calib_method_name(method), step_err.text);
			continue;
		}
		judge(mag, n, fit, opt, q);
		if (q->accepted || !kept) {
			out->fit = *fit;
			out->quality = *q;
			kept = true;
		}
		if (q->accepted)
			break;
		calib_fit_reason_append(why, sizeof(out->fit.reason), "; %s rejected: %s",
					calib_method_name(method), q->reasons);
	}
	if (!kept) {
		/* the fix first: the rungs' story may not fit the message, and is cut visibly */
		error_info_set(err, -EDOM, "no calibration model fits these %zu samples: record again, rotating "
			       "through every orientation the robot allows", n);
		if (err)
			calib_fit_reason_append(err->text, sizeof(err->text), " (%s)", why);
		free(fit), free(q), free(why);
		return -EDOM;
	}
	if (method != CALIB_METHOD_AUTO)
		calib_fit_reason_append(why, sizeof(out->fit.reason), "; used %s", calib_method_name(method));
	else
		calib_fit_reason_append(why, sizeof(out->fit.reason), "; no rung accepted, kept %s",
					calib_method_name(out->fit.method));
	memcpy(out->fit.reason, why, sizeof(out->fit.reason));
	free(fit), free(q), free(why);
	return 0;
}

/* Mean specific force over the rows with an unsaturated accelerometer (zero when none). */
static void mean_accel(const struct sample *samples, size_t n, double up[3])
{
	size_t k = 0;

	up[0] = up[1] = up[2] = 0.0;
	for (size_t i = 0; i < n; i++) {
		if (!samples[i].has_accel || (samples[i].saturated & SAMPLE_SAT_ACCEL_ANY))
			continue;
		vec3_add(up, samples[i].accel_mps2, up);
		k++;
	}
	if (k)
		vec3_scale(up, 1.0 / (double)k, up);
}

/* Planar: with the site's field and inclination the offset along the plane normal comes from
 * the WMM's vertical field; otherwise (or when the robot was not level) the gates' references
 * are taken from the recording itself once the calibration is known (recording_reference). */
static void planar_vertical(const double (*mag)[3], size_t n, const struct sample *samples, size_t n_samples,
			    const struct calib_pipeline_options *opt, struct calib_pipeline_result *out)
{
	struct error_info verr;
	double up[3];

	mean_accel(samples, n_samples, up);
	error_info_clear(&verr);
	if (opt->expected_field_ut > 0.0 && isfinite(opt->inclination_deg) &&
	    calib_fit_planar_set_vertical(&out->fit, mag, n, up, opt->expected_field_ut, opt->inclination_deg,
					  &verr) == 0) {
		out->planar_reference = "wmm";
		return;
	}
	out->planar_reference = "recording";
	calib_fit_reason_append(out->fit.reason, sizeof(out->fit.reason),
				"; offset along the plane normal left at 0 (%s): the field and dip references for "
				"the gates are taken from the recording",
				verr.text[0] ? verr.text : "no [location]: the site's vertical field is unknown");
}

/* Planar: the coupling of the horizontal field into the vertical, fitted over the rows with
 * both sensors (calib_fit_planar_couple); towards the WMM's vertical when the site gave the
 * offset, else keeping the recording's. A refusal is said in the reason and changes nothing. */
static void planar_couple(const struct sample *samples, size_t n, const struct calib_pipeline_options *opt,
			  struct calib_pipeline_result *out)
{
	double (*mag)[3] = malloc((n + 1) * sizeof(*mag)), (*acc)[3] = malloc((n + 1) * sizeof(*acc));
	double vertical_up_ut = NAN;
	struct error_info cerr;
	size_t pairs = 0;

	if (!mag || !acc) {
		free(mag), free(acc);
		calib_fit_reason_append(out->fit.reason, sizeof(out->fit.reason),
					"; horizontal-to-vertical coupling not fitted: out of memory");
		return;
	}
	for (size_t i = 0; i < n; i++) {
		const struct sample *s = &samples[i];

		if (!s->has_mag || !s->has_accel || s->saturated)
			continue;
		memcpy(mag[pairs], s->mag_ut, sizeof(mag[pairs]));
		memcpy(acc[pairs], s->accel_mps2, sizeof(acc[pairs]));
		pairs++;
	}
	if (out->planar_reference && !strcmp(out->planar_reference, "wmm"))
		vertical_up_ut = -opt->expected_field_ut * sin(opt->inclination_deg * RAD_PER_DEG);
	error_info_clear(&cerr);
	if (calib_fit_planar_couple(&out->fit, (const double (*)[3])mag, (const double (*)[3])acc, pairs,
				    vertical_up_ut, &out->planar_coupling, &cerr) != 0)
		calib_fit_reason_append(out->fit.reason, sizeof(out->fit.reason),
					"; horizontal-to-vertical coupling not fitted: %s", cerr.text);
	free(mag), free(acc);
}

/* The recording's own gate references for a planar calibration: the mean |B| and mean dip of
 * the calibrated samples, measured the way the engine measures them. */
static void recording_reference(const struct sample *samples, size_t n, struct calib_pipeline_result *out)
{
	double dip_sum = 0.0, field_sum = 0.0;
	size_t pairs = 0;

	for (size_t i = 0; i < n; i++) {
		const struct sample *s = &samples[i];
		double m[3], a[3], dip;

		if (!s->has_mag || !s->has_accel || s->saturated)
			continue;
		calibration_apply_mag(&out->calibration, s->mag_ut, m);
		calibration_apply_accel(&out->calibration, s->accel_mps2, a);
		dip = calib_dip_deg(m, a);
		if (!isfinite(dip))
			continue;
		dip_sum += dip;
		field_sum += vec3_norm(m);
		pairs++;
	}
	if (!pairs)
		return;
	out->calibration.has_dip_reference = true;
	out->calibration.dip_reference_deg = dip_sum / (double)pairs;
	out->calibration.field_reference_ut = field_sum / (double)pairs;
	calib_fit_reason_append(out->fit.reason, sizeof(out->fit.reason),
				" (field %.2f uT, dip %.2f deg over %zu samples)", out->calibration.field_reference_ut,
				out->calibration.dip_reference_deg, pairs);
}

int calib_pipeline_run(const struct sample *samples, size_t n, const struct calib_pipeline_options *opt,
		       struct calib_pipeline_result *out, struct error_info *err)
{
	struct calib_fit_options fopt;
	double (*mag)[3] = malloc((n + 1) * sizeof(*mag));
	double (*acc)[3] = malloc((n + 1) * sizeof(*acc));
	bool has_accel = false;
	size_t n_mag;
	int rc;

	memset(out, 0, sizeof(*out));
	if (!mag || !acc) {
		free(mag);
		free(acc);
		return error_info_set(err, -ENOMEM, "out of memory for %zu samples", n);
	}
	n_mag = calib_fit_rows_mag(samples, n, mag);
	calib_fit_options_defaults(&fopt);
	fopt.expected_field = opt->expected_field_ut;
	if (opt->method == CALIB_METHOD_AUTO) {
		rc = fit_ladder((const double (*)[3])mag, n_mag, &fopt, opt, out, err);
	} else {
		rc = calib_fit_run(opt->method, (const double (*)[3])mag, n_mag, &fopt, &out->fit, err);
		if (rc == 0)
			judge((const double (*)[3])mag, n_mag, &out->fit, opt, &out->quality);
	}
	if (rc != 0)
		goto done;
	if (out->fit.method == CALIB_METHOD_PLANAR) {
		planar_vertical((const double (*)[3])mag, n_mag, samples, n, opt, out);
		planar_couple(samples, n, opt, out);
		judge((const double (*)[3])mag, n_mag, &out->fit, opt, &out->quality);
	}

	calibration_identity(&out->calibration);
	out->calibration.has_mag = true;
	out->calibration.mag = out->fit.model;
	out->calibration.field_reference_ut = out->fit.field_reference;

	for (size_t i = 0; i < n && !has_accel; i++)
		has_accel = samples[i].has_accel;
	snprintf(out->accel_note, sizeof(out->accel_note), "%s", opt->accel ? "" : "not requested");
	if (opt->accel && has_accel) {
		size_t n_acc = calib_fit_rows_accel(samples, n, acc);
		struct error_info aerr;

		if (calib_accel_fit((const double (*)[3])acc, n_acc, &fopt, &out->accel_fit, &aerr) == 0) {
			out->has_accel_fit = true;
			out->calibration.has_accel = true;
			out->calibration.accel = out->accel_fit.model;
		} else {
			snprintf(out->accel_note, sizeof(out->accel_note), "%s", aerr.text);
		}
	} else if (opt->accel) {
		snprintf(out->accel_note, sizeof(out->accel_note), "no accelerometer data");
	}

	if (!opt->align)
		snprintf(out->align_note, sizeof(out->align_note), "not requested");
	else if (!has_accel)
		snprintf(out->align_note, sizeof(out->align_note), "no accelerometer data");
	else if (out->fit.method == CALIB_METHOD_PLANAR)
		snprintf(out->align_note, sizeof(out->align_note),
			 "planar data: without tilts the rotation is not observable");
	else
		align(samples, n, out, mag, acc);
	if (out->planar_reference && !strcmp(out->planar_reference, "recording"))
		recording_reference(samples, n, out);

	out->expected_error_deg = expected_heading_error_deg(out->quality.residual_rms_pct, opt->inclination_deg);
	snprintf(out->meta.method, sizeof(out->meta.method), "%s", calib_method_name(out->fit.method));
	snprintf(out->meta.method_reason, sizeof(out->meta.method_reason), "%s", out->fit.reason);
	snprintf(out->meta.sensor_part, sizeof(out->meta.sensor_part), "%s", opt->sensor_part ? opt->sensor_part : "");
	out->meta.sample_count = n_mag;
	out->meta.has_quality = true;
	out->meta.quality = out->quality;
done:
	free(mag);
	free(acc);
	return rc;
}

json_t *calib_pipeline_report_json(const struct calib_pipeline_result *res, const char *written)
{
	const struct calib_quality *q = &res->quality;
	const struct calibration *cal = &res->calibration;
	json_t *o = json_pack("{s:s,s:s,s:I,s:I,s:[f,f,f],s:[[f,f,f],[f,f,f],[f,f,f]],s:f,s:f,s:f,s:f,s:f,s:f,"
			      "s:f,s:[f,f,f],s:f,s:b,s:s,s:o}",
			      "method", calib_method_name(res->fit.method), "reason", res->fit.reason,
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
			      "expected_error_deg", res->expected_error_deg, "accepted", q->accepted,
			      "verdict", q->reasons, "output", written ? json_string(written) : json_null());

	if (!o)
		return NULL;
	if (res->quality.has_alignment)
		json_object_set_new(o, "alignment",
				    json_pack("{s:f,s:f,s:b,s:s,s:f,s:f,s:f,s:I}", "angle_deg", res->alignment.angle_deg,
					      "uncertainty_deg", res->alignment.uncertainty_deg, "applied",
					      res->alignment.apply, "verdict", res->alignment.verdict,
					      "dip_reference_deg", res->alignment.dip_reference_deg,
					      "dip_std_before_deg", res->alignment.cv_dip_std_before_deg,
					      "dip_std_after_deg", res->alignment.cv_dip_std_after_deg, "samples",
					      (json_int_t)res->alignment.used));
	else
		json_object_set_new(o, "alignment", json_pack("{s:s}", "skipped", res->align_note));
	if (res->has_accel_fit)
		json_object_set_new(o, "accel",
				    json_pack("{s:s,s:[f,f,f],s:f}", "method", calib_method_name(res->accel_fit.method),
					      "offset", res->accel_fit.model.offset[0], res->accel_fit.model.offset[1],
					      res->accel_fit.model.offset[2], "residual_rms_pct",
					      res->accel_fit.residual_rms_pct));
	else
		json_object_set_new(o, "accel", json_pack("{s:s}", "skipped", res->accel_note));
	if (res->planar_reference)
		json_object_set_new(o, "planar_reference", json_string(res->planar_reference));
	if (res->fit.method == CALIB_METHOD_PLANAR) {
		const struct calib_planar_coupling *pc = &res->planar_coupling;

		json_object_set_new(o, "planar_coupling",
				    json_pack("{s:b,s:[f,f,f],s:[f,f],s:f,s:f,s:I,s:s}", "applied", pc->applied, "coupling",
					      pc->coupling[0], pc->coupling[1], pc->coupling[2], "sigma", pc->sigma[0],
					      pc->sigma[1], "vertical_std_before_ut", pc->vertical_std_before_ut,
					      "vertical_std_after_ut", pc->vertical_std_after_ut, "samples",
					      (json_int_t)pc->used, "verdict", pc->verdict));
	}
	return o;
}
