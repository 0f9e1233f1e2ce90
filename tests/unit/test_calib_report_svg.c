/* test_calib_report_svg: the SVG calibration report.
 *
 * Ground truth: a sphere of radius 48 uT shifted by b = (30, -20, 10) and squashed by a
 * known symmetric W (raw = b + W^-1 m). Checked: the fitted-ellipse outline lies on the
 * true projection of that ellipsoid (1 % of the radius) and on the outline of the raw
 * samples themselves; the file is well-formed XML (a tag-balance parser here, and
 * Python's minidom when python3 exists); it holds the panel titles, verdict, method and the
 * numbers with their values; text is escaped; panels are downsampled; error paths. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "headingd/calib/calib_report_svg.h"
#include "headingd/base/vec3.h"

#define FIELD_UT 48.0

static const double B_TRUE[3] = {30.0, -20.0, 10.0};

/* W = R diag(w) R^T: a rotated soft iron, so the ellipse axes are not the plot axes. */
static void true_w(double w[3][3], double w_inv[3][3])
{
	static const double diag[3] = {0.80, 1.18, 0.95};
	double r[3][3];

	mat3_from_euler_zyx(0.35, -0.25, 0.6, r);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			w[i][j] = 0.0;
			w_inv[i][j] = 0.0;
			for (int k = 0; k < 3; k++) {
				w[i][j] += r[i][k] * diag[k] * r[j][k];
				w_inv[i][j] += r[i][k] / diag[k] * r[j][k];
			}
		}
}

static void make_calibration(struct calibration *cal, bool with_alignment)
{
	double w_inv[3][3];

	calibration_identity(cal);
	cal->has_mag = true;
	memcpy(cal->mag.offset, B_TRUE, sizeof(B_TRUE));
	true_w(cal->mag.matrix, w_inv);
	if (with_alignment)  /* a rotation after W must not change the raw-space ellipse */
		mat3_from_euler_zyx(0.03, -0.02, 0.04, cal->mag_alignment);
	cal->field_reference_ut = FIELD_UT;
}

/* Fibonacci-sphere directions (even coverage, deterministic), raw = b + W^-1 * 48 u + noise. */
static double (*make_raw(size_t n, double noise_ut))[3]
{
	double w[3][3], w_inv[3][3], (*raw)[3] = calloc(n, sizeof(*raw));
	unsigned seed = 12345u;

	true_w(w, w_inv);
	for (size_t k = 0; k < n; k++) {
		double z = 1.0 - 2.0 * ((double)k + 0.5) / (double)n, rho = sqrt(1.0 - z * z);
		double phi = (double)k * M_PI * (3.0 - sqrt(5.0));
		double m[3] = {FIELD_UT * rho * cos(phi), FIELD_UT * rho * sin(phi), FIELD_UT * z}, d[3];

		mat3_mul_vec(w_inv, m, d);
		for (int i = 0; i < 3; i++) {
			seed = seed * 1103515245u + 12345u;
			raw[k][i] = B_TRUE[i] + d[i] + noise_ut * (((double)(seed >> 8) / (double)(1u << 24)) - 0.5) * 3.46;
		}
	}
	return raw;
}

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	long len;
	char *buf;

	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	len = ftell(f);
	rewind(f);
	buf = calloc((size_t)len + 1, 1);
	if (buf && fread(buf, 1, (size_t)len, f) != (size_t)len) {
		free(buf);
		buf = NULL;
	}
	fclose(f);
	return buf;
}

/* Minimal well-formedness: balanced, properly nested tags, quoted attributes, and every
 * '&' starting one of the five predefined entities (or a numeric reference). */
static bool xml_balanced(const char *s, char *why, size_t why_len)
{
	char stack[64][32];
	int depth = 0, roots = 0;

	for (const char *p = s; *p; p++) {
		if (*p == '&') {
			static const char *const ent[] = {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;", "&#"};
			bool ok = false;

			for (size_t e = 0; e < 6; e++)
				ok = ok || strncmp(p, ent[e], strlen(ent[e])) == 0;
			if (!ok) {
				snprintf(why, why_len, "bare & at offset %td", p - s);
				return false;
			}
		} else if (*p == '>' ) {
			snprintf(why, why_len, "bare > in text at offset %td", p - s);
			return false;
		} else if (*p == '<') {
			const char *q = p + 1;
			bool closing = *q == '/', self_closing = false;
			char name[32];
			size_t len = 0;

			if (*q == '?') {  /* the XML declaration */
				const char *end = strstr(q, "?>");

				if (!end)
					return false;
				p = end + 1;
				continue;
			}
			if (closing)
				q++;
			while (*q && *q != ' ' && *q != '>' && *q != '/' && *q != '\n' && len < sizeof(name) - 1)
				name[len++] = *q++;
			name[len] = '\0';
			if (len == 0) {
				snprintf(why, why_len, "empty tag name at offset %td", p - s);
				return false;
			}
			/* attributes: skip quoted values, find the end of the tag */
			while (*q && *q != '>') {
				if (*q == '"') {
					q++;
					while (*q && *q != '"') {
						if (*q == '<') {
							snprintf(why, why_len, "'<' inside an attribute at offset %td", q - s);
							return false;
						}
						q++;
					}
					if (!*q)
						return false;
				} else if (*q == '\'') {
					snprintf(why, why_len, "unexpected single-quoted attribute at offset %td", q - s);
					return false;
				}
				q++;
			}
			if (!*q)
				return false;
			self_closing = q[-1] == '/';
			if (closing) {
				if (depth == 0 || strcmp(stack[depth - 1], name) != 0) {
					snprintf(why, why_len, "</%s> closes <%s>", name, depth ? stack[depth - 1] : "(nothing)");
					return false;
				}
				depth--;
			} else if (!self_closing) {
				if (depth == 0)
					roots++;
				if (depth == 64)
					return false;
				memcpy(stack[depth++], name, len + 1);
			} else if (depth == 0) {
				roots++;
			}
			p = q;
		}
	}
	if (depth != 0 || roots != 1) {
		snprintf(why, why_len, "depth %d at the end, %d root elements", depth, roots);
		return false;
	}
	return true;
}

static int python_parses(const char *path)
{
	char cmd[1024];

	if (system("command -v python3 >/dev/null 2>&1") != 0)
		return -1;  /* not available: the C check above still ran */
	snprintf(cmd, sizeof(cmd), "python3 -c \"import xml.dom.minidom,sys; xml.dom.minidom.parse(sys.argv[1])\" '%s'",
		 path);
	return system(cmd) == 0;
}

static size_t count_substr(const char *s, const char *needle)
{
	size_t c = 0;

	for (const char *p = strstr(s, needle); p; p = strstr(p + 1, needle))
		c++;
	return c;
}

static void default_summary(struct calib_report_summary *s)
{
	memset(s, 0, sizeof(*s));
	s->method = "ellipsoid";
	s->reason = "samples cover the sphere (coverage 96 %): all 9 parameters identifiable";
	s->residual_rms_pct = 0.42;
	s->coverage_pct = 96.9;
	s->largest_gap_deg = 17.3;
	s->expected_error_deg = 0.37;
	s->field_reference_ut = FIELD_UT;
	s->fitted_field_ut = 47.81;
	s->expected_field_ut = 48.50;
	s->alignment_deg = NAN;
	s->accepted = true;
	s->verdict = "accepted";
	s->sample_count = 3000;
	s->outlier_count = 4;
}

/* Write the report to a temporary file and return its text (path kept in path_out). */
static char *write_report(const double (*raw)[3], size_t n, const struct calibration *cal,
			  const struct calib_report_summary *s, int *rc, char *path_out, size_t path_len)
{
	struct error_info err;
	const char *tmp = getenv("TMPDIR");
	FILE *f;
	int fd;

	snprintf(path_out, path_len, "%s/test_calib_report_XXXXXX", tmp && *tmp ? tmp : "/tmp");
	fd = mkstemp(path_out);
	if (fd < 0)
		return NULL;
	f = fdopen(fd, "w");
	error_info_clear(&err);
	*rc = calib_report_svg_write(f, raw, n, cal, s, &err);
	if (*rc < 0)
		fprintf(stderr, "calib_report_svg_write: %s\n", err.text);
	fclose(f);
	return slurp(path_out);
}

/* The helper's outline against the true projection: S = r^2 [W^-2]_(i,j), every point
 * x must satisfy sqrt((x-c)^T S^-1 (x-c)) = 1, i.e. lie on the boundary within 1 %. */
static void test_ellipse_on_true_boundary(void)
{
	static const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
	double w[3][3], w_inv[3][3], w_inv2[3][3], pts[90][2];
	struct calibration cal;
	size_t dense_n = 60000;
	double (*dense)[3];

	true_w(w, w_inv);
	mat3_mul(w_inv, w_inv, w_inv2);
	make_calibration(&cal, true);
	dense = make_raw(dense_n, 0.0);
	for (int p = 0; p < 3; p++) {
		int i = axes[p][0], j = axes[p][1];
		double s00 = FIELD_UT * FIELD_UT * w_inv2[i][i], s01 = FIELD_UT * FIELD_UT * w_inv2[i][j];
		double s11 = FIELD_UT * FIELD_UT * w_inv2[j][j], det = s00 * s11 - s01 * s01;
		double worst = 0.0, worst_dense = 0.0;

		CHECK_INT_EQ(calib_report_ellipse_points(&cal, FIELD_UT, i, j, 90, pts), 0);
		for (size_t k = 0; k < 90; k++) {
			double dx = pts[k][0] - B_TRUE[i], dy = pts[k][1] - B_TRUE[j];
			double q = (s11 * dx * dx - 2.0 * s01 * dx * dy + s00 * dy * dy) / det;

			worst = fmax(worst, fabs(sqrt(q) - 1.0));
		}
		CHECK_MSG(worst < 0.01, "panel %d: outline off the true ellipse by %.3f %%", p, 100.0 * worst);
		/* And against the data: at every 30th outline point, the farthest raw sample in a
		 * 1-degree wedge around that direction reaches the outline radius within 1 %. */
		for (size_t k = 0; k < 90; k += 30) {
			double dx = pts[k][0] - B_TRUE[i], dy = pts[k][1] - B_TRUE[j];
			double ang = atan2(dy, dx), r_outline = hypot(dx, dy), r_max = 0.0;

			for (size_t s = 0; s < dense_n; s++) {
				double ex = dense[s][i] - B_TRUE[i], ey = dense[s][j] - B_TRUE[j];

				if (fabs(angle_diff_deg(atan2(ey, ex) * DEG_PER_RAD, ang * DEG_PER_RAD)) < 0.5)
					r_max = fmax(r_max, hypot(ex, ey));
			}
			worst_dense = fmax(worst_dense, fabs(r_max / r_outline - 1.0));
		}
		CHECK_MSG(worst_dense < 0.01, "panel %d: raw samples reach %.3f %% off the outline", p,
			  100.0 * worst_dense);
	}
	free(dense);

	/* Without a magnetometer calibration: the circle of the radius around the origin. */
	calibration_identity(&cal);
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, 50.0, 0, 1, 90, pts), 0);
	CHECK_NEAR(hypot(pts[17][0], pts[17][1]), 50.0, 1e-9);
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, 50.0, 1, 1, 90, pts), -EINVAL);
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, 0.0, 0, 1, 90, pts), -EINVAL);
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, 50.0, 0, 3, 90, pts), -EINVAL);
	cal.has_mag = true;
	memset(cal.mag.matrix, 0, sizeof(cal.mag.matrix));
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, 50.0, 0, 1, 90, pts), -EDOM);
}

/* Parse "x,y x,y ..." of the first <polygon ... class="fitted-ellipse" ...> (the XY panel). */
static size_t first_polygon_points(const char *svg, double (*xy)[2], size_t max)
{
	const char *p = strstr(svg, "class=\"fitted-ellipse\"");
	size_t n = 0;
	char *end;

	if (!p || !(p = strstr(p, "points=\"")))
		return 0;
	p += strlen("points=\"");
	while (*p != '"' && n < max) {
		xy[n][0] = strtod(p, &end);
		if (end == p || *end != ',')
			break;
		xy[n][1] = strtod(end + 1, &end);
		n++;
		p = end;
		while (*p == ' ' || *p == '\n')
			p++;
	}
	return n;
}

static void test_report_content(void)
{
	struct calibration cal;
	struct calib_report_summary s;
	size_t n = 5000;
	double (*raw)[3] = make_raw(n, 0.2), sum2 = 0.0, helper[181][2], px[200][2];
	char path[512], needle[128];
	char *svg;
	int rc = -1;
	const char *keep = getenv("CALIB_REPORT_SVG_OUT");

	make_calibration(&cal, false);
	default_summary(&s);
	s.sample_count = n;
	svg = write_report((const double (*)[3])raw, n, &cal, &s, &rc, path, sizeof(path));
	CHECK_INT_EQ(rc, 0);
	CHECK(svg != NULL);
	if (!svg)
		return;
	if (keep) {
		FILE *k = fopen(keep, "w");

		if (k) {
			fputs(svg, k);
			fclose(k);
		}
	}
	{
		char why[160] = "";
		bool ok = xml_balanced(svg, why, sizeof(why));

		CHECK_MSG(ok, "%s", why);
	}
	CHECK(python_parses(path) != 0);
	CHECK(strstr(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\"") != NULL);
	CHECK(strstr(svg, ">XY plane<") && strstr(svg, ">XZ plane<") && strstr(svg, ">YZ plane<"));
	CHECK(strstr(svg, ">ACCEPTED<") != NULL);
	CHECK(strstr(svg, "REJECTED") == NULL);
	CHECK(strstr(svg, "method: ellipsoid. why: samples cover the sphere") != NULL);
	CHECK(strstr(svg, ">0.42 % (0.20 uT)<") != NULL);           /* residual, % and uT */
	CHECK(strstr(svg, "RMS 0.20 uT (0.42 %)") != NULL);           /* marked on the histogram */
	CHECK(strstr(svg, ">96.9 %, largest gap 17.3 deg<") != NULL);
	CHECK(strstr(svg, ">47.81 uT vs 48.50 uT expected (-1.4 %)<") != NULL);
	CHECK(strstr(svg, ">0.37 deg (1 sigma)<") != NULL);
	CHECK(strstr(svg, ">5000 / 4<") != NULL);
	CHECK(strstr(svg, ">none estimated<") != NULL);
	CHECK(strstr(svg, ">30.00<") && strstr(svg, ">-20.00<") && strstr(svg, ">10.00<"));
	snprintf(needle, sizeof(needle), ">%.4f<", cal.mag.matrix[0][1]);
	CHECK_MSG(strstr(svg, needle) != NULL, "W[0][1] %s not printed", needle);

	/* The histogram's all-sample RMS, recomputed here from the ground truth. */
	for (size_t k = 0; k < n; k++) {
		double m[3];

		calibration_apply_mag(&cal, raw[k], m);
		sum2 += (vec3_norm(m) - FIELD_UT) * (vec3_norm(m) - FIELD_UT);
	}
	snprintf(needle, sizeof(needle), "%zu samples, RMS of all %.2f uT", n, sqrt(sum2 / (double)n));
	CHECK_MSG(strstr(svg, needle) != NULL, "'%s' not in the report", needle);

	/* Downsampled: 5000 rows -> every 3rd, 1667 dots per set, 2 sets x 3 panels. */
	CHECK_INT_EQ(count_substr(svg, "h0"), 6 * 1667);
	CHECK(strstr(svg, "every 3rd sample (1667 of 5000)") != NULL);
	CHECK_INT_EQ(count_substr(svg, "class=\"reference-circle\""), 3);
	CHECK(strlen(svg) < 600000);

	/* The XY outline in pixels is the helper's outline under one scale (equal axes) and a
	 * y flip: distances between points scale by the same factor in every direction. */
	CHECK_INT_EQ(calib_report_ellipse_points(&cal, FIELD_UT, 0, 1, 181, helper), 0);
	CHECK_INT_EQ(first_polygon_points(svg, px, 200), 181);
	{
		double k_ref = hypot(px[90][0] - px[0][0], px[90][1] - px[0][1]) /
			       hypot(helper[90][0] - helper[0][0], helper[90][1] - helper[0][1]);
		double worst = 0.0;

		for (size_t a = 0; a < 181; a += 15) {
			size_t b = (a + 45) % 181;
			double dpx = hypot(px[b][0] - px[a][0], px[b][1] - px[a][1]);
			double dut = hypot(helper[b][0] - helper[a][0], helper[b][1] - helper[a][1]);

			worst = fmax(worst, fabs(dpx / dut / k_ref - 1.0));
			/* y flipped: data y up is pixel y down */
			CHECK((helper[b][1] - helper[a][1]) * (px[b][1] - px[a][1]) <= 1e-9 ||
			      fabs(helper[b][1] - helper[a][1]) < 0.2);
		}
		CHECK_MSG(worst < 0.01, "pixel/uT scale varies by %.3f %% around the outline", 100.0 * worst);
	}
	free(svg);
	unlink(path);
	free(raw);
}

static void test_escaping_and_rejected(void)
{
	struct calibration cal;
	struct calib_report_summary s;
	size_t n = 300;
	double (*raw)[3] = make_raw(n, 0.5);
	char path[512], why[160] = "";
	char *svg;
	int rc = -1;

	make_calibration(&cal, true);
	default_summary(&s);
	s.accepted = false;
	s.method = "minmax <fallback>";
	s.verdict = "residual 7.1 % > 5 % & field \"odd\" for 'site' <check the mount>";
	s.reason = NULL;
	s.alignment_deg = 2.5;
	s.expected_field_ut = 0.0;
	s.expected_error_deg = NAN;
	svg = write_report((const double (*)[3])raw, n, &cal, &s, &rc, path, sizeof(path));
	CHECK_INT_EQ(rc, 0);
	CHECK(svg != NULL);
	if (!svg)
		return;
	CHECK_MSG(xml_balanced(svg, why, sizeof(why)), "%s", why);
	CHECK(python_parses(path) != 0);
	CHECK(strstr(svg, ">REJECTED<") != NULL);
	CHECK(strstr(svg, "ACCEPTED") == NULL);
	CHECK(strstr(svg, "residual 7.1 % &gt; 5 % &amp; field &quot;odd&quot; for &apos;site&apos; &lt;check the mount&gt;") !=
	      NULL);
	CHECK(strstr(svg, "minmax &lt;fallback&gt;") != NULL);
	CHECK(strstr(svg, "<check the mount>") == NULL);
	CHECK(strstr(svg, "(expected field unknown)") != NULL);
	CHECK(strstr(svg, ">unknown (1 sigma)<") != NULL);
	CHECK(strstr(svg, ">2.50 deg<") != NULL);
	CHECK(strstr(svg, ">Alignment A<") != NULL);
	CHECK_INT_EQ(count_substr(svg, "h0"), 6 * 300);  /* no downsampling below the limit */
	free(svg);
	unlink(path);
	free(raw);
}

static void test_edges_and_errors(void)
{
	struct calibration cal;
	struct calib_report_summary s;
	struct error_info err;
	double (*raw)[3] = make_raw(50, 0.0);
	char path[512], why[160] = "";
	char *svg;
	int rc = -1;
	FILE *full;

	default_summary(&s);
	/* No samples at all, uncalibrated: still a valid picture. */
	calibration_identity(&cal);
	svg = write_report(NULL, 0, &cal, &s, &rc, path, sizeof(path));
	CHECK_INT_EQ(rc, 0);
	CHECK(svg && xml_balanced(svg, why, sizeof(why)));
	CHECK(svg && strstr(svg, "no magnetometer calibration") != NULL);
	free(svg);
	unlink(path);

	/* A non-finite row is skipped, not printed as "nan" coordinates. */
	make_calibration(&cal, false);
	raw[7][1] = NAN;
	svg = write_report((const double (*)[3])raw, 50, &cal, &s, &rc, path, sizeof(path));
	CHECK_INT_EQ(rc, 0);
	CHECK(svg && strstr(svg, "nan") == NULL);
	CHECK(svg && xml_balanced(svg, why, sizeof(why)));
	free(svg);
	unlink(path);

	error_info_clear(&err);
	CHECK_INT_EQ(calib_report_svg_write(NULL, (const double (*)[3])raw, 50, &cal, &s, &err), -EINVAL);
	CHECK(err.text[0] != '\0');

	memset(cal.mag.matrix, 0, sizeof(cal.mag.matrix));
	error_info_clear(&err);
	CHECK_INT_EQ(calib_report_svg_write(stdout, (const double (*)[3])raw, 50, &cal, &s, &err), -EDOM);
	CHECK(strstr(err.text, "singular") != NULL);

	full = fopen("/dev/full", "w");
	if (full) {
		make_calibration(&cal, false);
		error_info_clear(&err);
		CHECK_INT_EQ(calib_report_svg_write(full, (const double (*)[3])raw, 50, &cal, &s, &err), -EIO);
		CHECK(strstr(err.text, "disk space") != NULL);
		fclose(full);
	}
	free(raw);
}

int main(void)
{
	test_ellipse_on_true_boundary();
	test_report_content();
	test_escaping_and_rejected();
	test_edges_and_errors();
	return check_exit();
}
