/* test_calib_real: the fits on the real recordings in HEADINGD_SHARED_DIR/data/real.
 *
 * Ground truth here is the README's plain algebraic-fit spread, std|m|/mean|m| (population
 * std, all rows): the fits must do at least as well. PX4's own test asserts its centre.
 * The planar recordings must fall back (not fail), and their 2-D radial spread must beat
 * the README's circle fit.
 * The ladder falls through on real data: a 400-row stretch of the AstroPi tumble where the
 * ellipsoid (chosen on the direction eigenvalue) diverges to a 91 uT field and is rejected;
 * the next rung must be tried and must land on the field and offset that the whole
 * 3034-row full-sphere recording gives (the ground truth for this sensor). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_fit.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/recording/raw_csv_file.h"
#include "headingd/base/vec3.h"

static double (*load_mag(const char *name, size_t *n))[3]
{
	char path[512];
	struct raw_recording rec;
	struct error_info err;
	double (*rows)[3];

	snprintf(path, sizeof(path), "%s/data/real/%s", HEADINGD_SHARED_DIR, name);
	if (raw_csv_read_file(path, &rec, &err) != 0) {
		fprintf(stderr, "cannot read %s: %s\n", path, err.text);
		*n = 0;
		return NULL;
	}
	rows = malloc((rec.count ? rec.count : 1) * sizeof(*rows));
	*n = calib_fit_rows_mag(rec.samples, rec.count, rows);
	raw_recording_free(&rec);
	return rows;
}

/* std(|W(m-b)|) / mean(|W(m-b)|) * 100 over all rows; planar: in-plane part only. */
static double spread_pct(const double (*m)[3], size_t n, const struct calib_fit_result *res)
{
	double sum = 0.0, sum2 = 0.0;

	for (size_t i = 0; i < n; i++) {
		double c[3], r;

		calib_model_apply(&res->model, m[i], c);
		if (res->has_plane) {
			double along = vec3_dot(c, res->plane_normal);

			for (int a = 0; a < 3; a++)
				c[a] -= along * res->plane_normal[a];
		}
		r = vec3_norm(c);
		sum += r;
		sum2 += r * r;
	}
	sum /= (double)n;
	return 100.0 * sqrt(fmax(0.0, sum2 / (double)n - sum * sum)) / sum;
}

static void check_full(const char *name, double readme_pct, enum calib_method expect)
{
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct error_info err;
	size_t n;
	double (*m)[3] = load_mag(name, &n);
	int rc;

	CHECK_MSG(m && n > 100, "%s: %zu rows", name, n);
	if (!m || n < 100) {
		free(m);
		return;
	}
	calib_fit_options_defaults(&opt);
	rc = calib_fit_auto((const double (*)[3])m, n, &opt, &res, &err);
	CHECK_MSG(rc == 0, "%s: %s", name, err.text);
	if (rc == 0) {
		double spread = spread_pct((const double (*)[3])m, n, &res);

		printf("%s: %s, spread %.3f %% (README ellipsoid %.2f %%), b = (%.2f, %.2f, %.2f), "
		       "R %.2f, outliers %zu, %s\n", name, calib_method_name(res.method), spread, readme_pct,
		       res.model.offset[0], res.model.offset[1], res.model.offset[2], res.radius,
		       res.outlier_count, res.reason);
		CHECK_INT_EQ(res.method, expect);
		CHECK_MSG(spread <= readme_pct, "%s: spread %.3f %% > README %.2f %%", name, spread, readme_pct);
		if (strcmp(name, "px4_mag_231.csv") == 0) {
			/* PX4 MagCalTest asserts offset (-18, 5, -58) +- 1 uT and radius 40 +- 10 uT. */
			CHECK_NEAR(res.model.offset[0], -18.0, 1.0);
			CHECK_NEAR(res.model.offset[1], 5.0, 1.0);
			CHECK_NEAR(res.model.offset[2], -58.0, 1.0);
			CHECK_NEAR(res.radius, 40.0, 10.0);
		}
	}
	free(m);
}

static void check_planar(const char *name, double circle_pct)
{
	struct calib_fit_options opt;
	struct calib_fit_result res;
	struct error_info err;
	size_t n;
	double (*m)[3] = load_mag(name, &n);
	int rc;

	CHECK_MSG(m && n > 100, "%s: %zu rows", name, n);
	if (!m || n < 100) {
		free(m);
		return;
	}
	calib_fit_options_defaults(&opt);
	rc = calib_fit_auto((const double (*)[3])m, n, &opt, &res, &err);
	CHECK_MSG(rc == 0, "%s must fall back, not fail: %s", name, err.text);
	if (rc == 0) {
		double spread = spread_pct((const double (*)[3])m, n, &res);

		printf("%s: %s, 2-D spread %.3f %% (README circle %.2f %%), normal (%.3f, %.3f, %.3f), "
		       "outliers %zu, %s\n", name, calib_method_name(res.method), spread, circle_pct,
		       res.plane_normal[0], res.plane_normal[1], res.plane_normal[2], res.outlier_count, res.reason);
		CHECK_INT_EQ(res.method, CALIB_METHOD_PLANAR);
		CHECK(strstr(res.reason, "plane") != NULL);
		CHECK_MSG(spread <= circle_pct, "%s: 2-D spread %.3f %% > README circle fit %.2f %%", name, spread,
			  circle_pct);
		/* z is the unobservable axis on both recordings: left alone. */
		CHECK(fabs(res.plane_normal[2]) > 0.95);
		CHECK_NEAR(res.model.matrix[2][2], 1.0, 0.1);
	}
	free(m);
}

static void check_ladder_falls_through(void)
{
	char path[512];
	struct raw_recording rec;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *whole = calloc(1, sizeof(*whole)), *part = calloc(1, sizeof(*part));
	struct error_info err;

	snprintf(path, sizeof(path), "%s/data/real/astropi_lsm9ds1_3034.csv", HEADINGD_SHARED_DIR);
	CHECK_MSG(raw_csv_read_file(path, &rec, &err) == 0, "%s", err.text);
	if (rec.count < 2025 || !whole || !part) {
		free(whole), free(part);
		return;
	}
	calib_pipeline_options_defaults(&opt);
	opt.align = false;
	CHECK(calib_pipeline_run(rec.samples, rec.count, &opt, whole, &err) == 0);
	CHECK(whole->quality.accepted && whole->fit.method == CALIB_METHOD_ELLIPSOID);
	CHECK(calib_pipeline_run(rec.samples + 1625, 400, &opt, part, &err) == 0);
	printf("astropi rows 1625-2024: %s (%s), field %.2f uT vs %.2f, b = (%.2f, %.2f, %.2f) vs "
	       "(%.2f, %.2f, %.2f)\n  %s\n", calib_method_name(part->fit.method),
	       part->quality.accepted ? "accepted" : "rejected", part->quality.fitted_field,
	       whole->quality.fitted_field, part->fit.model.offset[0], part->fit.model.offset[1],
	       part->fit.model.offset[2], whole->fit.model.offset[0], whole->fit.model.offset[1],
	       whole->fit.model.offset[2], part->fit.reason);
	CHECK(strstr(part->fit.reason, "ellipsoid rejected: fitted field") != NULL);
	CHECK(part->quality.accepted);
	CHECK(part->fit.method == CALIB_METHOD_DIAGONAL || part->fit.method == CALIB_METHOD_SPHERE);
	CHECK(strstr(part->fit.reason, "; used ") != NULL);
	/* A third of the sphere against all of it: 3 % of the field, 3 uT per axis. */
	CHECK_NEAR(part->quality.fitted_field, whole->quality.fitted_field, 0.03 * whole->quality.fitted_field);
	for (int a = 0; a < 3; a++)
		CHECK_NEAR(part->fit.model.offset[a], whole->fit.model.offset[a], 3.0);
	raw_recording_free(&rec);
	free(whole), free(part);
}

int main(void)
{
	check_ladder_falls_through();
	check_full("ck_explorer_acc_mag.csv", 1.27, CALIB_METHOD_ELLIPSOID);
	check_full("px4_mag_231.csv", 3.23, CALIB_METHOD_ELLIPSOID);
	check_full("astropi_lsm9ds1_3034.csv", 3.80, CALIB_METHOD_ELLIPSOID);
	check_planar("lsm303_pi_planar.csv", 7.67);
	check_planar("nliaudat_planar_243.csv", 2.22);
	return check_exit();
}
