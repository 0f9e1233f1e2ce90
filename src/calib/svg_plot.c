/* svg_plot: SVG drawing primitives over fprintf (see svg_plot.h). */
#include "headingd/calib/svg_plot.h"

#include <math.h>
#include <stdarg.h>
#include <string.h>

/* The escaper over the first len bytes of text: a wrapped line is a piece of a longer
 * string, written in place instead of copied out to a buffer of some fixed size. */
static void write_escaped_len(FILE *out, const char *text, size_t len)
{
	for (const unsigned char *p = (const unsigned char *)text; p < (const unsigned char *)text + len; p++) {
		switch (*p) {
		case '&': fputs("&amp;", out); break;
		case '<': fputs("&lt;", out); break;
		case '>': fputs("&gt;", out); break;
		case '"': fputs("&quot;", out); break;
		case '\'': fputs("&apos;", out); break;
		default:
			/* XML 1.0 forbids most C0 controls even as references: a stray byte from
			 * a message must not make the whole report unreadable. */
			if (*p < 0x20 && *p != '\t' && *p != '\n' && *p != '\r')
				fputc(' ', out);
			else
				fputc(*p, out);
		}
	}
}

void svg_plot_write_escaped(FILE *out, const char *text)
{
	if (text)
		write_escaped_len(out, text, strlen(text));
}

double svg_plot_px_x(const struct svg_plot_frame *f, double x)
{
	return f->x_px + (x - f->x_min) / (f->x_max - f->x_min) * f->width_px;
}

double svg_plot_px_y(const struct svg_plot_frame *f, double y)
{
	return f->y_px + (f->y_max - y) / (f->y_max - f->y_min) * f->height_px;
}

void svg_plot_frame_fit_equal(struct svg_plot_frame *f, double x_lo, double x_hi, double y_lo, double y_hi,
			      double margin_frac)
{
	double xc = 0.5 * (x_lo + x_hi), yc = 0.5 * (y_lo + y_hi);
	double per_px = fmax((x_hi - x_lo) / f->width_px, (y_hi - y_lo) / f->height_px);

	if (!(per_px > 0.0) || !isfinite(per_px))
		per_px = 1.0 / fmax(f->width_px, f->height_px);
	per_px *= 1.0 + 2.0 * margin_frac;
	f->x_min = xc - 0.5 * per_px * f->width_px;
	f->x_max = xc + 0.5 * per_px * f->width_px;
	f->y_min = yc - 0.5 * per_px * f->height_px;
	f->y_max = yc + 0.5 * per_px * f->height_px;
}

double svg_plot_nice_step(double span, int target_ticks)
{
	double raw, mag, norm;

	if (!(span > 0.0) || !isfinite(span) || target_ticks < 1)
		return 1.0;
	raw = span / target_ticks;
	mag = pow(10.0, floor(log10(raw)));
	norm = raw / mag;
	if (norm < 1.5)
		return mag;
	if (norm < 3.5)
		return 2.0 * mag;
	if (norm < 7.5)
		return 5.0 * mag;
	return 10.0 * mag;
}

static int tick_decimals(double step)
{
	return step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
}

/* Tick values v = k * step inside [lo, hi]; the callback draws one. */
static double first_tick(double lo, double step)
{
	return ceil(lo / step - 1e-9) * step;
}

static double tick_clean(double v, double step)
{
	return fabs(v) < 1e-9 * step ? 0.0 : v;  /* no "-0" labels */
}

void svg_plot_axes(FILE *out, const struct svg_plot_frame *f, const char *x_label, const char *y_label)
{
	double xs = svg_plot_nice_step(f->x_max - f->x_min, 6), ys = svg_plot_nice_step(f->y_max - f->y_min, 6);
	double bottom = f->y_px + f->height_px;
	int xd = tick_decimals(xs), yd = tick_decimals(ys);

	fprintf(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"#ffffff\" stroke=\"none\"/>\n",
		f->x_px, f->y_px, f->width_px, f->height_px);
	fputs("<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n", out);
	for (double v = first_tick(f->x_min, xs); v <= f->x_max + 1e-9 * xs; v += xs)
		fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", svg_plot_px_x(f, v), f->y_px,
			svg_plot_px_x(f, v), bottom);
	for (double v = first_tick(f->y_min, ys); v <= f->y_max + 1e-9 * ys; v += ys)
		fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", f->x_px, svg_plot_px_y(f, v),
			f->x_px + f->width_px, svg_plot_px_y(f, v));
	fputs("</g>\n<g stroke=\"#333333\" stroke-width=\"1\">\n", out);
	for (double v = first_tick(f->x_min, xs); v <= f->x_max + 1e-9 * xs; v += xs)
		fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", svg_plot_px_x(f, v), bottom,
			svg_plot_px_x(f, v), bottom + 5.0);
	for (double v = first_tick(f->y_min, ys); v <= f->y_max + 1e-9 * ys; v += ys)
		fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", f->x_px - 5.0,
			svg_plot_px_y(f, v), f->x_px, svg_plot_px_y(f, v));
	fputs("</g>\n<g font-size=\"11\" fill=\"#333333\">\n", out);
	for (double v = first_tick(f->x_min, xs); v <= f->x_max + 1e-9 * xs; v += xs)
		svg_plot_textf(out, svg_plot_px_x(f, v), bottom + 17.0, "text-anchor=\"middle\"", "%.*f", xd,
			       tick_clean(v, xs));
	for (double v = first_tick(f->y_min, ys); v <= f->y_max + 1e-9 * ys; v += ys)
		svg_plot_textf(out, f->x_px - 8.0, svg_plot_px_y(f, v) + 4.0, "text-anchor=\"end\"", "%.*f", yd,
			       tick_clean(v, ys));
	fputs("</g>\n", out);
	fprintf(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"#333333\"/>\n",
		f->x_px, f->y_px, f->width_px, f->height_px);
	if (x_label)
		svg_plot_text(out, f->x_px + 0.5 * f->width_px, bottom + 35.0,
			      "font-size=\"12\" text-anchor=\"middle\" fill=\"#222222\"", x_label);
	if (y_label) {
		double lx = f->x_px - 44.0, ly = f->y_px + 0.5 * f->height_px;

		fprintf(out, "<text x=\"%.1f\" y=\"%.1f\" transform=\"rotate(-90 %.1f %.1f)\" font-size=\"12\" "
			     "text-anchor=\"middle\" fill=\"#222222\">",
			lx, ly, lx, ly);
		svg_plot_write_escaped(out, y_label);
		fputs("</text>\n", out);
	}
}

void svg_plot_axis_top(FILE *out, const struct svg_plot_frame *f, double top_per_x, const char *label)
{
	double lo = f->x_min * top_per_x, hi = f->x_max * top_per_x;
	double step, top = f->y_px;
	int d;

	if (!(top_per_x > 0.0) || !isfinite(top_per_x))
		return;
	step = svg_plot_nice_step(hi - lo, 6);
	d = tick_decimals(step);
	fputs("<g stroke=\"#333333\" stroke-width=\"1\">\n", out);
	for (double v = first_tick(lo, step); v <= hi + 1e-9 * step; v += step)
		fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n",
			svg_plot_px_x(f, v / top_per_x), top - 5.0, svg_plot_px_x(f, v / top_per_x), top);
	fputs("</g>\n<g font-size=\"11\" fill=\"#333333\">\n", out);
	for (double v = first_tick(lo, step); v <= hi + 1e-9 * step; v += step)
		svg_plot_textf(out, svg_plot_px_x(f, v / top_per_x), top - 9.0, "text-anchor=\"middle\"", "%.*f", d,
			       tick_clean(v, step));
	fputs("</g>\n", out);
	if (label)
		svg_plot_text(out, f->x_px + 0.5 * f->width_px, top - 26.0,
			      "font-size=\"12\" text-anchor=\"middle\" fill=\"#222222\"", label);
}

static void text_len(FILE *out, double x_px, double y_px, const char *attrs, const char *text, size_t len)
{
	fprintf(out, "<text x=\"%.1f\" y=\"%.1f\" %s>", x_px, y_px, attrs ? attrs : "");
	write_escaped_len(out, text, len);
	fputs("</text>\n", out);
}

void svg_plot_text(FILE *out, double x_px, double y_px, const char *attrs, const char *text)
{
	text_len(out, x_px, y_px, attrs, text, text ? strlen(text) : 0);
}

void svg_plot_textf(FILE *out, double x_px, double y_px, const char *attrs, const char *fmt, ...)
{
	char buf[1024];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(buf, sizeof(buf), fmt, ap);
	va_end(ap);
	svg_plot_text(out, x_px, y_px, attrs, buf);
}

/* Length of the next line of text: at most max_chars bytes, broken after the last space
 * that fits (or at a newline), else cut before a UTF-8 sequence that would not fit whole.
 * *skip gets the separator bytes (the space or newline) that no line shows. */
static size_t wrap_line_len(const char *text, size_t max_chars, size_t *skip)
{
	size_t len = 0, last_space = 0;

	if (max_chars < 1)
		max_chars = 1;  /* every line takes a byte at least, so wrapping ends */
	*skip = 0;
	while (text[len] && text[len] != '\n' && len < max_chars) {
		if (text[len] == ' ')
			last_space = len;
		len++;
	}
	if (text[len] == '\n' || !text[len]) {
		*skip = text[len] == '\n';
		return len;
	}
	if (last_space > 0) {
		*skip = 1;
		return last_space;
	}
	while (len > 1 && ((unsigned char)text[len] & 0xC0) == 0x80)
		len--;
	return len;
}

size_t svg_plot_wrap_count(const char *text, size_t max_chars)
{
	size_t lines = 0, skip;

	do {
		text += wrap_line_len(text, max_chars, &skip) + skip;
		lines++;
	} while (*text);
	return lines;
}

double svg_plot_text_wrapped(FILE *out, double x_px, double y_px, double line_px, const char *attrs, const char *text,
			     size_t max_chars)
{
	size_t len, skip;

	do {
		len = wrap_line_len(text, max_chars, &skip);
		text_len(out, x_px, y_px, attrs, text, len);
		text += len + skip;
		y_px += line_px;
	} while (*text);
	return y_px;
}

void svg_plot_clip_begin(FILE *out, const struct svg_plot_frame *f, const char *id)
{
	fprintf(out, "<clipPath id=\"%s\"><rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"/></clipPath>\n",
		id, f->x_px, f->y_px, f->width_px, f->height_px);
	fprintf(out, "<g clip-path=\"url(#%s)\">\n", id);
}

void svg_plot_clip_end(FILE *out)
{
	fputs("</g>\n", out);
}

void svg_plot_scatter(FILE *out, const struct svg_plot_frame *f, const double (*xy)[2], size_t n,
		      const char *colour, double dot_px, double opacity)
{
	size_t written = 0;

	if (n == 0)
		return;
	fprintf(out, "<path fill=\"none\" stroke=\"%s\" stroke-width=\"%.1f\" stroke-linecap=\"round\" "
		     "stroke-opacity=\"%.2f\" d=\"",
		colour, dot_px, opacity);
	for (size_t k = 0; k < n; k++) {
		if (!isfinite(xy[k][0]) || !isfinite(xy[k][1]))
			continue;
		fprintf(out, "M%.1f %.1fh0%s", svg_plot_px_x(f, xy[k][0]), svg_plot_px_y(f, xy[k][1]),
			++written % 10 == 0 ? "\n" : "");
	}
	if (written == 0)
		fputs("M0 0", out);  /* an empty d is an error for some renderers */
	fputs("\"/>\n", out);
}

void svg_plot_polyline(FILE *out, const struct svg_plot_frame *f, const double (*xy)[2], size_t n, bool closed,
		       const char *attrs)
{
	size_t written = 0;

	if (n == 0)
		return;
	fprintf(out, "<%s fill=\"none\" %s points=\"", closed ? "polygon" : "polyline", attrs ? attrs : "");
	for (size_t k = 0; k < n; k++) {
		if (!isfinite(xy[k][0]) || !isfinite(xy[k][1]))
			continue;
		fprintf(out, "%s%.1f,%.1f", written ? (written % 12 == 0 ? "\n" : " ") : "", svg_plot_px_x(f, xy[k][0]),
			svg_plot_px_y(f, xy[k][1]));
		written++;
	}
	fputs("\"/>\n", out);
}

void svg_plot_bars(FILE *out, const struct svg_plot_frame *f, double lo, double bin_width, const size_t *counts,
		   size_t nbins, const char *attrs)
{
	fprintf(out, "<g %s>\n", attrs ? attrs : "");
	for (size_t k = 0; k < nbins; k++) {
		double x0, x1, y0, y1;

		if (counts[k] == 0)
			continue;
		x0 = svg_plot_px_x(f, lo + (double)k * bin_width);
		x1 = svg_plot_px_x(f, lo + (double)(k + 1) * bin_width);
		y0 = svg_plot_px_y(f, 0.0);
		y1 = svg_plot_px_y(f, (double)counts[k]);
		fprintf(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"/>\n", x0, y1, x1 - x0, y0 - y1);
	}
	fputs("</g>\n", out);
}

void svg_plot_vline(FILE *out, const struct svg_plot_frame *f, double x, const char *attrs)
{
	fprintf(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" %s/>\n", svg_plot_px_x(f, x), f->y_px,
		svg_plot_px_x(f, x), f->y_px + f->height_px, attrs ? attrs : "");
}
