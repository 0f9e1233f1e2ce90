/* calib_report_svg: the calibration report as one SVG file (see calib_report_svg.h).
 *
 * Layout (pixels): header with the verdict and the method, a legend, three projection
 * panels side by side, then the residual histogram and the numbers table. Every panel
 * uses equal axis scaling, because the whole point of the picture is to show whether the
 * calibrated cloud is round: a stretched axis would lie about exactly that. */
#include "headingd/calib/calib_report_svg.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/calib/svg_plot.h"
#include "headingd/base/vec3.h"

#define REPORT_WIDTH_PX 1280.0
#define ELLIPSE_POINTS 181
#define HIST_BINS 40
#define WRAP_CHARS 165

#define COLOUR_RAW "#f28e2b"
#define COLOUR_ELLIPSE "#b03a00"
#define COLOUR_CAL "#4e79a7"
#define COLOUR_CIRCLE "#1e3a8a"
#define COLOUR_ACCEPTED "#1a7f37"
#define COLOUR_REJECTED "#c62828"

static const char *str_or_empty(const char *s)
{
	return s ? s : "";
}

int calib_report_ellipse_points(const struct calibration *cal, double radius_ut, int axis_i, int axis_j,
				size_t n, double (*out_xy)[2])
{
	double m[3][3], centre[3] = {0.0, 0.0, 0.0};
	double s00 = 0.0, s01 = 0.0, s11 = 0.0, l00, l10, l11;

	if (!cal || !out_xy || n < 3 || axis_i < 0 || axis_i > 2 || axis_j < 0 || axis_j > 2 || axis_i == axis_j ||
	    !(radius_ut > 0.0) || !isfinite(radius_ut))
		return -EINVAL;
	if (cal->has_mag) {
		double w_inv[3][3], a_t[3][3];

		/* raw = b + W^-1 A^-1 m and A is a rotation, so A^-1 = A^T. */
		if (mat3_invert(cal->mag.matrix, w_inv) < 0)
			return -EDOM;
		mat3_transpose(cal->mag_alignment, a_t);
		mat3_mul(w_inv, a_t, m);
		memcpy(centre, cal->mag.offset, sizeof(centre));
	} else {
		mat3_identity(m);
	}
	/* The ellipsoid b + r M u (|u| = 1) projects onto the plane (i, j) as the ellipse
	 * b_ij + P u with P the rows i, j of r M: the set {L v : |v| = 1} for any L with
	 * L L^T = P P^T. The 2x2 Cholesky factor is the simplest such L. */
	for (int k = 0; k < 3; k++) {
		double pi = radius_ut * m[axis_i][k], pj = radius_ut * m[axis_j][k];

		s00 += pi * pi;
		s01 += pi * pj;
		s11 += pj * pj;
	}
	if (!(s00 > 0.0) || !isfinite(s00) || !isfinite(s01) || !isfinite(s11))
		return -EDOM;
	l00 = sqrt(s00);
	l10 = s01 / l00;
	l11 = sqrt(fmax(0.0, s11 - l10 * l10));
	for (size_t k = 0; k < n; k++) {
		double t = 2.0 * M_PI * (double)k / (double)n;

		out_xy[k][0] = centre[axis_i] + l00 * cos(t);
		out_xy[k][1] = centre[axis_j] + l10 * cos(t) + l11 * sin(t);
	}
	return 0;
}

/* ---- text helpers ---- */

/* "12.34 uT" or "unknown" for a non-finite value. */
static const char *fmt_num(char *buf, size_t size, double v, int decimals, const char *unit)
{
	if (!isfinite(v))
		snprintf(buf, size, "unknown");
	else
		snprintf(buf, size, "%.*f%s%s", decimals, v, unit && *unit ? " " : "", unit ? unit : "");
	return buf;
}

/* ---- the pieces of the page ---- */

struct report_data {
	size_t n_sel;                  /* samples drawn in the panels */
	double (*sel_raw)[3], (*sel_cal)[3];
	double (*xy_raw)[2], (*xy_cal)[2];
	double ellipse[3][ELLIPSE_POINTS][2];
	bool has_ellipse;
	double ref_ut;                 /* circle radius and histogram zero */
};

static void bbox_add(double box[4], double x, double y)
{
	if (!isfinite(x) || !isfinite(y))
		return;
	box[0] = fmin(box[0], x);
	box[1] = fmax(box[1], x);
	box[2] = fmin(box[2], y);
	box[3] = fmax(box[3], y);
}

static bool in_box(const double box[4], double x, double y)
{
	return x >= box[0] && x <= box[1] && y >= box[2] && y <= box[3];
}

static void write_panel(FILE *out, const struct report_data *d, int panel, double x_px, double y_px, double size_px)
{
	static const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
	static const char *const names = "XYZ";
	int ai = axes[panel][0], aj = axes[panel][1];
	struct svg_plot_frame f = {.x_px = x_px, .y_px = y_px, .width_px = size_px, .height_px = size_px};
	double model_box[4] = {INFINITY, -INFINITY, INFINITY, -INFINITY}, limit[4], box[4];
	char xl[32], yl[32], id[16];
	size_t off_panel = 0;

	/* The frame is set by the model (ellipse and circle), widened for samples only up to
	 * 50 % beyond it: one glitched 1000 uT reading must not shrink the picture to a dot. */
	bbox_add(model_box, -d->ref_ut, -d->ref_ut);
	bbox_add(model_box, d->ref_ut, d->ref_ut);
	for (size_t k = 0; d->has_ellipse && k < ELLIPSE_POINTS; k++)
		bbox_add(model_box, d->ellipse[panel][k][0], d->ellipse[panel][k][1]);
	memcpy(box, model_box, sizeof(box));
	limit[0] = model_box[0] - 0.5 * (model_box[1] - model_box[0]);
	limit[1] = model_box[1] + 0.5 * (model_box[1] - model_box[0]);
	limit[2] = model_box[2] - 0.5 * (model_box[3] - model_box[2]);
	limit[3] = model_box[3] + 0.5 * (model_box[3] - model_box[2]);
	for (size_t k = 0; k < d->n_sel; k++) {
		const double *pts[2] = {d->xy_raw[k], d->xy_cal[k]};

		for (int s = 0; s < 2; s++) {
			if (!isfinite(pts[s][0]) || !isfinite(pts[s][1]))
				continue;
			if (in_box(limit, pts[s][0], pts[s][1]))
				bbox_add(box, pts[s][0], pts[s][1]);
			else
				off_panel++;
		}
	}
	svg_plot_frame_fit_equal(&f, box[0], box[1], box[2], box[3], 0.04);

	svg_plot_textf(out, x_px + 0.5 * size_px, y_px - 12.0,
		       "font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"#222222\"", "%c%c plane",
		       names[ai], names[aj]);
	snprintf(xl, sizeof(xl), "%c (uT)", names[ai]);
	snprintf(yl, sizeof(yl), "%c (uT)", names[aj]);
	svg_plot_axes(out, &f, xl, yl);
	snprintf(id, sizeof(id), "clip%c%c", names[ai], names[aj]);
	svg_plot_clip_begin(out, &f, id);
	/* origin and the hard-iron centre, so the offset is visible as the distance between them */
	fprintf(out, "<g stroke=\"#888888\" stroke-width=\"1\"><line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>"
		     "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/></g>\n",
		svg_plot_px_x(&f, 0.0) - 6.0, svg_plot_px_y(&f, 0.0), svg_plot_px_x(&f, 0.0) + 6.0,
		svg_plot_px_y(&f, 0.0), svg_plot_px_x(&f, 0.0), svg_plot_px_y(&f, 0.0) - 6.0, svg_plot_px_x(&f, 0.0),
		svg_plot_px_y(&f, 0.0) + 6.0);
	svg_plot_scatter(out, &f, (const double (*)[2])d->xy_raw, d->n_sel, COLOUR_RAW, 2.6, 0.55);
	svg_plot_scatter(out, &f, (const double (*)[2])d->xy_cal, d->n_sel, COLOUR_CAL, 2.6, 0.55);
	if (d->has_ellipse) {
		double cx = 0.0, cy = 0.0;

		svg_plot_polyline(out, &f, (const double (*)[2])d->ellipse[panel], ELLIPSE_POINTS, true,
				  "stroke=\"" COLOUR_ELLIPSE "\" stroke-width=\"2\" class=\"fitted-ellipse\"");
		for (size_t k = 0; k < ELLIPSE_POINTS; k++) {
			cx += d->ellipse[panel][k][0] / ELLIPSE_POINTS;
			cy += d->ellipse[panel][k][1] / ELLIPSE_POINTS;
		}
		fprintf(out, "<g stroke=\"" COLOUR_ELLIPSE "\" stroke-width=\"1.5\"><line x1=\"%.1f\" y1=\"%.1f\" "
			     "x2=\"%.1f\" y2=\"%.1f\"/><line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/></g>\n",
			svg_plot_px_x(&f, cx) - 5.0, svg_plot_px_y(&f, cy) - 5.0, svg_plot_px_x(&f, cx) + 5.0,
			svg_plot_px_y(&f, cy) + 5.0, svg_plot_px_x(&f, cx) - 5.0, svg_plot_px_y(&f, cy) + 5.0,
			svg_plot_px_x(&f, cx) + 5.0, svg_plot_px_y(&f, cy) - 5.0);
	}
	fprintf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"" COLOUR_CIRCLE "\" "
		     "stroke-width=\"2\" stroke-dasharray=\"7 4\" class=\"reference-circle\"/>\n",
		svg_plot_px_x(&f, 0.0), svg_plot_px_y(&f, 0.0), d->ref_ut * f.width_px / (f.x_max - f.x_min));
	svg_plot_clip_end(out);
	if (off_panel)
		svg_plot_textf(out, x_px + size_px, y_px + size_px + 35.0,
			       "font-size=\"11\" text-anchor=\"end\" fill=\"" COLOUR_REJECTED "\"",
			       "%zu points off the panel", off_panel);
}

static void write_legend(FILE *out, double x, double y, double ref_ut)
{
	char buf[96];

	fprintf(out, "<g font-size=\"13\" fill=\"#222222\">\n");
	fprintf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"" COLOUR_RAW "\"/>\n", x, y - 4.0);
	svg_plot_text(out, x + 10.0, y, "", "raw samples");
	fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"" COLOUR_ELLIPSE
		     "\" stroke-width=\"2\"/>\n",
		x + 110.0, y - 4.0, x + 140.0, y - 4.0);
	svg_plot_text(out, x + 146.0, y, "", "fitted ellipse (raw readings that calibrate to the reference field), x its centre");
	fprintf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"" COLOUR_CAL "\"/>\n", x + 680.0, y - 4.0);
	svg_plot_text(out, x + 690.0, y, "", "calibrated samples");
	fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"" COLOUR_CIRCLE
		     "\" stroke-width=\"2\" stroke-dasharray=\"7 4\"/>\n",
		x + 820.0, y - 4.0, x + 850.0, y - 4.0);
	svg_plot_textf(out, x + 856.0, y, "", "reference circle, r = %s, + the origin",
		       fmt_num(buf, sizeof(buf), ref_ut, 1, "uT"));
	fputs("</g>\n", out);
}

/* Residual histogram: |m_cal| - ref over every finite sample. */
static void write_histogram(FILE *out, const double *resid, size_t n_resid, double ref_ut, double rms_ut,
			    bool planar, double x_px, double y_px, double w_px, double h_px)
{
	struct svg_plot_frame f = {.x_px = x_px, .y_px = y_px, .width_px = w_px, .height_px = h_px};
	size_t counts[HIST_BINS] = {0}, max_count = 0, clamped = 0;
	double max_abs = 0.0, sum2 = 0.0, rms_all, lim, step, bin;
	char a[64], b[64];

	for (size_t k = 0; k < n_resid; k++) {
		max_abs = fmax(max_abs, fabs(resid[k]));
		sum2 += resid[k] * resid[k];
	}
	rms_all = n_resid ? sqrt(sum2 / (double)n_resid) : 0.0;
	/* Scale to the bulk: beyond 6 RMS (the fit's inlier RMS when known) the few remaining
	 * samples are counted in the end bins and said so, instead of flattening the shape. */
	lim = max_abs;
	{
		double spread = isfinite(rms_ut) && rms_ut > 0.0 ? rms_ut : rms_all;

		if (spread > 0.0 && lim > 6.0 * spread)
			lim = 6.0 * spread;
	}
	lim = fmax(lim, fmax(1e-3 * ref_ut, 1e-6));
	if (isfinite(rms_ut))
		lim = fmax(lim, 1.15 * rms_ut);  /* keep the RMS marks on the plot */
	step = svg_plot_nice_step(2.0 * lim, 6);
	lim = ceil(lim / step - 1e-9) * step;
	bin = 2.0 * lim / HIST_BINS;
	for (size_t k = 0; k < n_resid; k++) {
		double pos = floor((resid[k] + lim) / bin);
		size_t idx;

		if (pos < 0.0 || pos >= HIST_BINS)
			clamped++;
		idx = pos < 0.0 ? 0 : pos >= HIST_BINS ? HIST_BINS - 1 : (size_t)pos;
		counts[idx]++;
	}
	for (size_t k = 0; k < HIST_BINS; k++)
		if (counts[k] > max_count)
			max_count = counts[k];
	f.x_min = -lim;
	f.x_max = lim;
	f.y_min = 0.0;
	f.y_max = max_count ? 1.2 * (double)max_count : 1.0;

	svg_plot_text(out, x_px + 0.5 * w_px, y_px - 50.0,
		      "font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"#222222\"",
		      "Residual |m_cal| - field reference");
	svg_plot_axes(out, &f, "residual (uT)", "samples");
	svg_plot_axis_top(out, &f, ref_ut > 0.0 ? 100.0 / ref_ut : 0.0, NULL);
	svg_plot_text(out, x_px + w_px + 6.0, y_px - 9.0, "font-size=\"11\" fill=\"#333333\"", "% of field");
	svg_plot_bars(out, &f, -lim, bin, counts, HIST_BINS,
		      "fill=\"" COLOUR_CAL "\" fill-opacity=\"0.75\" stroke=\"#ffffff\" stroke-width=\"0.5\"");
	svg_plot_vline(out, &f, 0.0, "stroke=\"#555555\" stroke-width=\"1\"");
	if (isfinite(rms_ut) && rms_ut > 0.0) {
		svg_plot_vline(out, &f, -rms_ut, "stroke=\"" COLOUR_REJECTED "\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"");
		svg_plot_vline(out, &f, rms_ut, "stroke=\"" COLOUR_REJECTED "\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"");
		bool right_room = svg_plot_px_x(&f, rms_ut) < x_px + 0.65 * w_px;

		/* beside the +RMS line, on whichever side the label fits inside the frame */
		svg_plot_textf(out, svg_plot_px_x(&f, rms_ut) + (right_room ? 4.0 : -4.0), y_px + 16.0,
			       right_room ? "font-size=\"12\" fill=\"" COLOUR_REJECTED "\""
					  : "font-size=\"12\" text-anchor=\"end\" fill=\"" COLOUR_REJECTED "\"",
			       "RMS %s (%s)",
			       fmt_num(a, sizeof(a), rms_ut, 2, "uT"),
			       fmt_num(b, sizeof(b), 100.0 * rms_ut / ref_ut, 2, "%"));
	}
	/* below the axis label, where no bar can hide them */
	svg_plot_textf(out, x_px, y_px + h_px + 56.0, "font-size=\"11\" fill=\"#333333\"",
		       "%zu samples, RMS of all %s (the fit's RMS counts inliers only%s)", n_resid,
		       fmt_num(a, sizeof(a), rms_all, 2, "uT"),
		       planar ? ", and of the in-plane magnitude: a planar fit cannot pin the third axis" : "");
	if (clamped)
		svg_plot_textf(out, x_px, y_px + h_px + 71.0, "font-size=\"11\" fill=\"" COLOUR_REJECTED "\"",
			       "%zu beyond +/-%s counted in the end bins", clamped, fmt_num(a, sizeof(a), lim, 2, "uT"));
}

struct table {
	FILE *out;
	double x, y, value_x;
};

static void table_row(struct table *t, const char *label, const char *value)
{
	svg_plot_text(t->out, t->x, t->y, "font-size=\"13\" fill=\"#555555\"", label);
	svg_plot_text(t->out, t->value_x, t->y, "font-size=\"13\" fill=\"#111111\"", value);
	t->y += 20.0;
}

/* Three numbers right-aligned in columns (a matrix row or a vector). */
static void table_row3(struct table *t, const char *label, const double v[3], int decimals)
{
	svg_plot_text(t->out, t->x, t->y, "font-size=\"13\" fill=\"#555555\"", label);
	for (int c = 0; c < 3; c++)
		svg_plot_textf(t->out, t->value_x + 80.0 + 90.0 * c, t->y,
			       "font-size=\"13\" text-anchor=\"end\" font-family=\"monospace\" fill=\"#111111\"", "%.*f",
			       decimals, v[c]);
	t->y += 18.0;
}

static void write_table(FILE *out, const struct calibration *cal, const struct calib_report_summary *s,
			double ref_ut, double x_px, double y_px)
{
	struct table t = {.out = out, .x = x_px, .y = y_px, .value_x = x_px + 190.0};
	char v[256], a[64], b[64], c[64];
	double zero[3] = {0.0, 0.0, 0.0};

	svg_plot_text(out, x_px, y_px - 28.0, "font-size=\"15\" font-weight=\"bold\" fill=\"#222222\"", "The numbers");
	svg_plot_text(out, t.x, t.y, "font-size=\"13\" fill=\"#555555\"", "Verdict");
	svg_plot_text(out, t.value_x, t.y,
		      s->accepted ? "font-size=\"13\" font-weight=\"bold\" fill=\"" COLOUR_ACCEPTED "\""
				  : "font-size=\"13\" font-weight=\"bold\" fill=\"" COLOUR_REJECTED "\"",
		      s->accepted ? "ACCEPTED" : "REJECTED");
	t.y += 20.0;
	table_row(&t, "Method", str_or_empty(s->method));
	snprintf(v, sizeof(v), "%zu / %zu", s->sample_count, s->outlier_count);
	table_row(&t, "Samples / outliers", v);
	snprintf(v, sizeof(v), "%s (%s)", fmt_num(a, sizeof(a), s->residual_rms_pct, 2, "%"),
		 fmt_num(b, sizeof(b), s->residual_rms_pct * ref_ut / 100.0, 2, "uT"));
	table_row(&t, "Residual RMS", v);
	snprintf(v, sizeof(v), "%s, largest gap %s", fmt_num(a, sizeof(a), s->coverage_pct, 1, "%"),
		 fmt_num(b, sizeof(b), s->largest_gap_deg, 1, "deg"));
	table_row(&t, "Coverage", v);
	if (s->expected_field_ut > 0.0 && isfinite(s->expected_field_ut))
		snprintf(v, sizeof(v), "%s vs %s expected (%+.1f %%)", fmt_num(a, sizeof(a), s->fitted_field_ut, 2, "uT"),
			 fmt_num(b, sizeof(b), s->expected_field_ut, 2, "uT"),
			 100.0 * (s->fitted_field_ut - s->expected_field_ut) / s->expected_field_ut);
	else
		snprintf(v, sizeof(v), "%s (expected field unknown)", fmt_num(a, sizeof(a), s->fitted_field_ut, 2, "uT"));
	table_row(&t, "Fitted field", v);
	table_row(&t, "Field reference", fmt_num(c, sizeof(c), ref_ut, 2, "uT"));
	table_row(&t, "Mag-to-accel alignment",
		  isfinite(s->alignment_deg) ? fmt_num(c, sizeof(c), s->alignment_deg, 2, "deg") : "none estimated");
	snprintf(v, sizeof(v), "%s (1 sigma)", fmt_num(a, sizeof(a), s->expected_error_deg, 2, "deg"));
	table_row(&t, "Expected heading error", v);
	t.y += 6.0;
	for (int col = 0; col < 3; col++)
		svg_plot_textf(out, t.value_x + 80.0 + 90.0 * col, t.y,
			       "font-size=\"11\" text-anchor=\"end\" fill=\"#777777\"", "%c", "xyz"[col]);
	t.y += 18.0;
	table_row3(&t, "Offset b (uT)", cal->has_mag ? cal->mag.offset : zero, 2);
	for (int r = 0; r < 3; r++) {
		double identity_row[3] = {r == 0, r == 1, r == 2};

		table_row3(&t, r == 0 ? "Soft iron W" : "", cal->has_mag ? cal->mag.matrix[r] : identity_row, 4);
	}
	if (cal->has_mag && isfinite(s->alignment_deg))
		for (int r = 0; r < 3; r++)
			table_row3(&t, r == 0 ? "Alignment A" : "", cal->mag_alignment[r], 4);
	if (!cal->has_mag)
		table_row(&t, "", "no magnetometer calibration: raw = calibrated");
}

static double total_height(double header_end_px)
{
	return header_end_px + 40.0 + 420.0 + 70.0 + 270.0 + 90.0;
}

int calib_report_svg_write(FILE *out, const double (*raw_ut)[3], size_t n, const struct calibration *cal,
			   const struct calib_report_summary *summary, struct error_info *err)
{
	static const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
	struct report_data d;
	double *resid = NULL, header_end, panel_y, hist_y, rms_ut, sum_norm = 0.0, y;
	size_t stride, n_resid = 0, lines;
	char method_line[WRAP_CHARS * 4], verdict_line[WRAP_CHARS * 4];
	int rc = 0;

	if (!out || !cal || !summary || (n > 0 && !raw_ut))
		return error_info_set(err, -EINVAL, "calibration report: no output stream, calibration or summary given; "
						     "this is a bug in the caller");
	memset(&d, 0, sizeof(d));
	stride = n > CALIB_REPORT_MAX_POINTS ? (n + CALIB_REPORT_MAX_POINTS - 1) / CALIB_REPORT_MAX_POINTS : 1;
	d.n_sel = n ? (n + stride - 1) / stride : 0;
	d.sel_raw = calloc(d.n_sel + 1, sizeof(*d.sel_raw));
	d.sel_cal = calloc(d.n_sel + 1, sizeof(*d.sel_cal));
	d.xy_raw = calloc(d.n_sel + 1, sizeof(*d.xy_raw));
	d.xy_cal = calloc(d.n_sel + 1, sizeof(*d.xy_cal));
	resid = calloc(n + 1, sizeof(*resid));
	if (!d.sel_raw || !d.sel_cal || !d.xy_raw || !d.xy_cal || !resid) {
		rc = error_info_set(err, -ENOMEM, "calibration report: out of memory for %zu samples", n);
		goto done;
	}

	/* The reference the calibrated cloud should sit on: the summary's, else the fitted
	 * radius, else the mean magnitude (an uncalibrated sensor still gets a picture). */
	d.ref_ut = summary->field_reference_ut;
	if (!(d.ref_ut > 0.0) || !isfinite(d.ref_ut))
		d.ref_ut = summary->fitted_field_ut;
	for (size_t k = 0; k < n; k++) {
		double m[3];

		calibration_apply_mag(cal, raw_ut[k], m);
		if (k % stride == 0) {
			memcpy(d.sel_raw[k / stride], raw_ut[k], sizeof(d.sel_raw[0]));
			memcpy(d.sel_cal[k / stride], m, sizeof(d.sel_cal[0]));
		}
		if (isfinite(vec3_norm(m)) && isfinite(vec3_norm(raw_ut[k]))) {
			resid[n_resid++] = vec3_norm(m);
			sum_norm += vec3_norm(m);
		}
	}
	if (!(d.ref_ut > 0.0) || !isfinite(d.ref_ut))
		d.ref_ut = n_resid ? sum_norm / (double)n_resid : 50.0;
	for (size_t k = 0; k < n_resid; k++)
		resid[k] -= d.ref_ut;
	d.has_ellipse = true;
	for (int p = 0; p < 3; p++) {
		rc = calib_report_ellipse_points(cal, d.ref_ut, axes[p][0], axes[p][1], ELLIPSE_POINTS, d.ellipse[p]);
		if (rc == -EDOM) {
			rc = error_info_set(err, -EDOM, "calibration report: the soft-iron matrix W is singular, so the "
							 "calibration cannot be drawn (nor used); refit with more orientations");
			goto done;
		}
		if (rc < 0)
			d.has_ellipse = false;
		rc = 0;
	}
	rms_ut = summary->residual_rms_pct / 100.0 * d.ref_ut;

	snprintf(method_line, sizeof(method_line), "method: %s. why: %s", str_or_empty(summary->method),
		 summary->reason && *summary->reason ? summary->reason : "(not given)");
	snprintf(verdict_line, sizeof(verdict_line), "verdict: %s",
		 summary->verdict && *summary->verdict ? summary->verdict : summary->accepted ? "accepted" : "rejected");
	lines = svg_plot_wrap_count(method_line, WRAP_CHARS) + svg_plot_wrap_count(verdict_line, WRAP_CHARS);
	header_end = 62.0 + 17.0 * (double)lines + 10.0;
	panel_y = header_end + 40.0;
	hist_y = panel_y + 420.0;

	fprintf(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
		     "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" height=\"%.0f\" "
		     "viewBox=\"0 0 %.0f %.0f\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
		REPORT_WIDTH_PX, total_height(header_end), REPORT_WIDTH_PX, total_height(header_end));
	fputs("<title>", out);
	fprintf(out, "headingd magnetometer calibration report: %s, ", summary->accepted ? "ACCEPTED" : "REJECTED");
	svg_plot_write_escaped(out, str_or_empty(summary->method));
	fputs("</title>\n", out);
	fprintf(out, "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"#fafafa\"/>\n", REPORT_WIDTH_PX,
		total_height(header_end));

	fputs("<text x=\"30\" y=\"40\" font-size=\"24\" fill=\"#222222\">Magnetometer calibration: ", out);
	fprintf(out, "<tspan font-weight=\"bold\" fill=\"%s\">%s</tspan></text>\n",
		summary->accepted ? COLOUR_ACCEPTED : COLOUR_REJECTED, summary->accepted ? "ACCEPTED" : "REJECTED");
#ifdef HEADINGD_VERSION
	svg_plot_text(out, REPORT_WIDTH_PX - 30.0, 40.0, "font-size=\"11\" text-anchor=\"end\" fill=\"#888888\"",
		      "headingd " HEADINGD_VERSION);
#endif
	y = svg_plot_text_wrapped(out, 30.0, 64.0, 17.0, "font-size=\"13\" fill=\"#333333\"", method_line, WRAP_CHARS);
	svg_plot_text_wrapped(out, 30.0, y, 17.0,
		   summary->accepted ? "font-size=\"13\" fill=\"" COLOUR_ACCEPTED "\""
				     : "font-size=\"13\" fill=\"" COLOUR_REJECTED "\"",
		   verdict_line, WRAP_CHARS);
	write_legend(out, 36.0, header_end + 8.0, d.ref_ut);

	for (int p = 0; p < 3; p++) {
		for (size_t k = 0; k < d.n_sel; k++) {
			d.xy_raw[k][0] = d.sel_raw[k][axes[p][0]];
			d.xy_raw[k][1] = d.sel_raw[k][axes[p][1]];
			d.xy_cal[k][0] = d.sel_cal[k][axes[p][0]];
			d.xy_cal[k][1] = d.sel_cal[k][axes[p][1]];
		}
		write_panel(out, &d, p, 80.0 + 420.0 * p, panel_y + 30.0, 330.0);
	}
	if (d.n_sel < n)
		svg_plot_textf(out, REPORT_WIDTH_PX - 30.0, panel_y + 415.0,
			       "font-size=\"11\" text-anchor=\"end\" fill=\"#777777\"",
			       "panels show every %zu%s sample (%zu of %zu)", stride,
			       stride == 2 ? "nd" : stride == 3 ? "rd" : "th", d.n_sel, n);
	write_histogram(out, resid, n_resid, d.ref_ut, rms_ut,
			summary->method && strcmp(summary->method, "planar") == 0, 80.0, hist_y + 70.0, 560.0, 270.0);
	write_table(out, cal, summary, d.ref_ut, 760.0, hist_y + 40.0);
	fputs("</svg>\n", out);
	if (fflush(out) != 0 || ferror(out))
		rc = error_info_set(err, -EIO, "calibration report: writing the SVG failed (%s); check the disk "
						"space and that the path is writable",
				    strerror(errno));
done:
	free(d.sel_raw);
	free(d.sel_cal);
	free(d.xy_raw);
	free(d.xy_cal);
	free(resid);
	return rc;
}
