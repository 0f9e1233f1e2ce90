/* svg_plot: the few SVG drawing primitives a report needs, written with fprintf:
 * escaped and wrapped text, a data-to-pixel frame with equal or free scaling, axes with
 * ticks, a scatter of dots, polylines, histogram bars. No state beyond the FILE* and the
 * frame.
 *
 * Attribute strings passed as `attrs` are written verbatim (they are the program's own
 * constants); every piece of text that may come from data goes through the escaper. */
#ifndef HEADINGD_SVG_PLOT_H
#define HEADINGD_SVG_PLOT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* A plot area: pixel rectangle (SVG y grows downwards) and the data range it shows. */
struct svg_plot_frame {
	double x_px, y_px, width_px, height_px;
	double x_min, x_max, y_min, y_max;
};

/* Write text with &, <, >, " and ' escaped and XML-illegal control characters replaced
 * by spaces. NULL writes nothing. */
void svg_plot_write_escaped(FILE *out, const char *text);

/* Pixel coordinates of a data point. */
double svg_plot_px_x(const struct svg_plot_frame *f, double x);
double svg_plot_px_y(const struct svg_plot_frame *f, double y);

/* Set the data range to cover [x_lo, x_hi] x [y_lo, y_hi] plus margin_frac on each side,
 * with one data unit the same length on both axes (the smaller span grows about its centre). */
void svg_plot_frame_fit_equal(struct svg_plot_frame *f, double x_lo, double x_hi, double y_lo, double y_hi,
			      double margin_frac);

/* A round tick step (1, 2 or 5 times a power of ten) giving about target_ticks ticks over span. */
double svg_plot_nice_step(double span, int target_ticks);

/* Frame, light grid, ticks with labels on the bottom and left, axis labels (escaped). */
void svg_plot_axes(FILE *out, const struct svg_plot_frame *f, const char *x_label, const char *y_label);

/* Ticks and labels along the top edge for a second x scale: top = x * top_per_x. */
void svg_plot_axis_top(FILE *out, const struct svg_plot_frame *f, double top_per_x, const char *label);

/* <text x y attrs>escaped text</text>; the printf form formats first, then escapes. */
void svg_plot_text(FILE *out, double x_px, double y_px, const char *attrs, const char *text);
void svg_plot_textf(FILE *out, double x_px, double y_px, const char *attrs, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));

/* Text wrapped to lines of at most max_chars bytes (broken at spaces and newlines, never
 * inside a UTF-8 sequence), so that a long message stays on the page: the number of lines,
 * and writing them line_px apart from y_px down, which returns the y after the last line.
 * An empty text is one empty line. */
size_t svg_plot_wrap_count(const char *text, size_t max_chars);
double svg_plot_text_wrapped(FILE *out, double x_px, double y_px, double line_px, const char *attrs, const char *text,
			     size_t max_chars);

/* Start/end a group clipped to the frame (id must be unique in the document). */
void svg_plot_clip_begin(FILE *out, const struct svg_plot_frame *f, const char *id);
void svg_plot_clip_end(FILE *out);

/* Dots at the n data points (one path of zero-length round-capped strokes, which keeps
 * the file small); non-finite points are skipped. */
void svg_plot_scatter(FILE *out, const struct svg_plot_frame *f, const double (*xy)[2], size_t n,
		      const char *colour, double dot_px, double opacity);

/* Polyline through the n data points (closed: back to the first), attrs for stroke style. */
void svg_plot_polyline(FILE *out, const struct svg_plot_frame *f, const double (*xy)[2], size_t n, bool closed,
		       const char *attrs);

/* Histogram bars: bin k spans [lo + k*width, lo + (k+1)*width] with height counts[k]. */
void svg_plot_bars(FILE *out, const struct svg_plot_frame *f, double lo, double bin_width, const size_t *counts,
		   size_t nbins, const char *attrs);

/* Vertical line at data x across the frame. */
void svg_plot_vline(FILE *out, const struct svg_plot_frame *f, double x, const char *attrs);

#endif
