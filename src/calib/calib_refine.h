/* calib_refine: the geometric refinement the fits with an offset and a symmetric W share
 * (calib_refine.c), and the residual and robust scale the algebraic start also uses.
 *
 * Private to src/calib/: these work in the fits' normalised units and change with the
 * fits, so the rest of the tree sees only the fits themselves (headingd/calib/calib_fit.h).
 * Unit tests that need them include this file by its path. */
#ifndef HEADINGD_SRC_CALIB_REFINE_H
#define HEADINGD_SRC_CALIB_REFINE_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/calib/calib_fit.h"

struct calib_refine_report {
	int iterations;
	bool converged;
	double rms;                 /* RMS residual over rows with non-zero weight */
	size_t outliers;            /* rows with zero final weight */
	double condition_number;
};

/* Free parameters of a model (ellipsoid 9, diagonal 6, sphere 4, planar 5), 0 for minmax. */
int calib_fit_parameter_count(enum calib_method model);

/* Geometric residual |W (x - b)| - 1 of one normalised row. */
double calib_fit_residual(enum calib_method model, const double b[3], const double w[3][3], const double x[3]);

/* Robust scale of n absolute residuals: 1.4826 x their median, floored; NAN when out of memory. */
double calib_fit_robust_sigma(const double *abs_residuals, size_t n);

/* Fits |W (x_i - b)| = 1 in normalised units for the given model (ELLIPSOID 9, DIAGONAL 6,
 * SPHERE 4 free parameters; PLANAR: x_i[2] must be 0, frees b[0..1], W00, W11, W01). b and W
 * hold the start on entry and the solution on return. weights_out (n entries, may be NULL)
 * receives the final robust weights. Returns 0 or -EDOM (singular normal matrix, non-finite
 * step). */
int calib_fit_refine(const double (*x)[3], size_t n, enum calib_method model,
		     const struct calib_fit_options *opt, double b[3], double w[3][3],
		     double *weights_out, struct calib_refine_report *rep);

#endif
