/* wmm_convert_tool: NOAA's WMM coefficient file (WMM2025.COF) -> GeographicLib's magnetic
 * model format, so MagneticModel can load the model the project ships.
 *
 * usage: wmm_convert_tool --input WMM2025.COF --output-dir DIR [--name wmm2025]
 * writes DIR/NAME.wmm (text metadata) and DIR/NAME.wmm.cof (binary, little-endian).
 *
 * NOAA's file (WMM report, section "coefficient file"): a header "epoch model release-date",
 * then one line per (n, m) for n = 1..N, m = 0..n: n m g h dg dh, Schmidt semi-normalised,
 * g/h in nT at the epoch, dg/dh in nT/yr; two lines of 9s end it.
 *
 * GeographicLib's format (documentation section "magneticformat"): the .cof starts with the
 * 8-character ID repeated from the metadata, then NumModels + 1 coefficient sets. With
 * NumModels = 1 (a linear model like WMM) set 0 is the field at Epoch and set 1 its rate
 * of change per year, i.e. g,h then dg,dh. Each set is int32 N, int32 M, then the cosine
 * array C and the sine array S as little-endian doubles in column-major order: m outer,
 * n = m..N inner, C including the (0,0) term (which must be 0) and S starting at m = 1. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WMM_MAX_DEGREE 24
#define WMM_ID_LENGTH 8
#define WMM_VALIDITY_YEARS 5.0   /* every WMM is valid for five years from its epoch */
#define WMM_REFERENCE_RADIUS_M 6371200.0 /* WMM report: geomagnetic reference radius */

struct wmm_coefficients {
	double epoch_year;
	char label[32];          /* "WMM-2025" */
	char release_date[16];   /* ISO: "2024-11-13" */
	int degree;              /* N = M */
	/* [n][m], nT and nT/yr */
	double g[WMM_MAX_DEGREE + 1][WMM_MAX_DEGREE + 1], h[WMM_MAX_DEGREE + 1][WMM_MAX_DEGREE + 1];
	double dg[WMM_MAX_DEGREE + 1][WMM_MAX_DEGREE + 1], dh[WMM_MAX_DEGREE + 1][WMM_MAX_DEGREE + 1];
};

static int fail(const char *path, int line, const char *what)
{
	if (line > 0)
		fprintf(stderr, "wmm_convert_tool: %s:%d: %s\n", path, line, what);
	else
		fprintf(stderr, "wmm_convert_tool: %s: %s\n", path, what);
	return -EINVAL;
}

static int parse_header(const char *path, const char *line, struct wmm_coefficients *c)
{
	char date[32];
	int month, day, year;

	if (sscanf(line, "%lf %31s %31s", &c->epoch_year, c->label, date) != 3)
		return fail(path, 1, "header is not 'epoch model release-date' (is this a WMM .COF?)");
	if (!(c->epoch_year > 1900.0 && c->epoch_year < 2500.0))
		return fail(path, 1, "epoch year out of range");
	if (strncmp(c->label, "WMM-", 4) != 0 || strlen(c->label) != 8)
		return fail(path, 1, "model label is not WMM-YYYY (only the WMM main-field format is understood)");
	if (sscanf(date, "%d/%d/%d", &month, &day, &year) != 3 || month < 1 || month > 12 ||
	    day < 1 || day > 31)
		return fail(path, 1, "release date is not MM/DD/YYYY");
	snprintf(c->release_date, sizeof(c->release_date), "%04d-%02d-%02d", year, month, day);
	return 0;
}

/* Rows must come in NOAA's order (n = 1.., m = 0..n) with nothing missing: a shuffled or
 * truncated file would otherwise convert "successfully" into a wrong model. */
static int parse_coefficients(const char *path, FILE *in, struct wmm_coefficients *c)
{
	char line[256];
	int lineno = 1, want_n = 1, want_m = 0;
	int ended = 0;

	c->degree = 0;
	while (fgets(line, sizeof(line), in)) {
		int n, m, used = 0;
		double g, h, dg, dh;

		lineno++;
		if (strspn(line, " \t\r\n") == strlen(line))
			continue;
		if (strncmp(line + strspn(line, " \t"), "9999", 4) == 0) {
			ended = 1;
			break;
		}
		if (sscanf(line, "%d %d %lf %lf %lf %lf %n", &n, &m, &g, &h, &dg, &dh, &used) != 6 ||
		    line[used] != '\0')
			return fail(path, lineno, "expected 'n m g h dg dh'");
		if (n != want_n || m != want_m)
			return fail(path, lineno, "coefficients out of order or missing (want n, m in NOAA order)");
		if (n > WMM_MAX_DEGREE)
			return fail(path, lineno, "degree too high for this converter");
		if (m == 0 && (h != 0.0 || dh != 0.0))
			return fail(path, lineno, "h and dh must be 0 for m = 0");
		if (!isfinite(g) || !isfinite(h) || !isfinite(dg) || !isfinite(dh))
			return fail(path, lineno, "non-finite coefficient");
		c->g[n][m] = g;
		c->h[n][m] = h;
		c->dg[n][m] = dg;
		c->dh[n][m] = dh;
		c->degree = n;
		if (++want_m > want_n) {
			want_n++;
			want_m = 0;
		}
	}
	if (!ended)
		return fail(path, lineno, "missing the 9999... end marker (file truncated?)");
	if (c->degree < 1 || want_m != 0)
		return fail(path, lineno, "last degree incomplete");
	return 0;
}

static void put_le(FILE *out, uint64_t v, int bytes)
{
	for (int i = 0; i < bytes; i++)
		fputc((int)((v >> (8 * i)) & 0xffu), out);
}

static void put_double(FILE *out, double v)
{
	uint64_t bits;

	memcpy(&bits, &v, sizeof(bits));
	put_le(out, bits, 8);
}

static void put_int32(FILE *out, int32_t v)
{
	put_le(out, (uint64_t)(uint32_t)v, 4);
}

/* One coefficient set in GeographicLib's column-major layout. */
static void write_set(FILE *out, int degree, const double g[][WMM_MAX_DEGREE + 1],
		      const double h[][WMM_MAX_DEGREE + 1])
{
	put_int32(out, degree);
	put_int32(out, degree);
	for (int m = 0; m <= degree; m++)
		for (int n = m; n <= degree; n++)
			put_double(out, n == 0 ? 0.0 : g[n][m]);
	for (int m = 1; m <= degree; m++)
		for (int n = m; n <= degree; n++)
			put_double(out, h[n][m]);
}

static void model_id(const struct wmm_coefficients *c, char id[WMM_ID_LENGTH + 1])
{
	/* "WMM-2025" -> "WMM2025A", the pattern of GeographicLib's own wmm files */
	snprintf(id, WMM_ID_LENGTH + 1, "WMM%.4sA", c->label + 4);
}

static int finish_file(FILE *f, const char *tmp, const char *final_path)
{
	int bad = ferror(f);

	if (fclose(f) != 0 || bad) {
		remove(tmp);
		fprintf(stderr, "wmm_convert_tool: writing %s failed: %s\n", tmp, strerror(errno));
		return -EIO;
	}
	if (rename(tmp, final_path) != 0) {
		fprintf(stderr, "wmm_convert_tool: rename %s -> %s: %s\n", tmp, final_path,
			strerror(errno));
		remove(tmp);
		return -EIO;
	}
	return 0;
}

static int write_model(const struct wmm_coefficients *c, const char *source, const char *dir,
		       const char *name)
{
	char path[4096], tmp[4200], id[WMM_ID_LENGTH + 1];
	FILE *f;
	int rc;

	model_id(c, id);

	/* The coefficients first: the .wmm is what MagneticModel looks for, so it appears last. */
	snprintf(path, sizeof(path), "%s/%s.wmm.cof", dir, name);
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	f = fopen(tmp, "wb");
	if (!f) {
		fprintf(stderr, "wmm_convert_tool: cannot create %s: %s (does the directory exist?)\n",
			tmp, strerror(errno));
		return -errno;
	}
	fwrite(id, 1, WMM_ID_LENGTH, f);
	write_set(f, c->degree, c->g, c->h);
	write_set(f, c->degree, c->dg, c->dh);
	rc = finish_file(f, tmp, path);
	if (rc < 0)
		return rc;

	snprintf(path, sizeof(path), "%s/%s.wmm", dir, name);
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	f = fopen(tmp, "w");
	if (!f) {
		fprintf(stderr, "wmm_convert_tool: cannot create %s: %s\n", tmp, strerror(errno));
		return -errno;
	}
	/* No conversion timestamp: the same input gives byte-identical output. */
	fprintf(f, "WMMF-1\n");
	fprintf(f, "# %s (epoch %.1f), converted by headingd's wmm_convert_tool from NOAA's\n",
		c->label, c->epoch_year);
	fprintf(f, "# %s (public domain). Coefficients: %s.cof\n", source, name);
	fprintf(f, "Name            %s\n", name);
	fprintf(f, "Description     World Magnetic Model %.4s\n", c->label + 4);
	fprintf(f, "URL             https://www.ncei.noaa.gov/products/world-magnetic-model\n");
	fprintf(f, "Publisher       National Oceanic and Atmospheric Administration\n");
	fprintf(f, "ReleaseDate     %s\n", c->release_date);
	fprintf(f, "DataVersion     1\n");
	fprintf(f, "Radius          %.1f\n", WMM_REFERENCE_RADIUS_M);
	fprintf(f, "NumModels       1\n");
	fprintf(f, "Epoch           %.1f\n", c->epoch_year);
	fprintf(f, "MinTime         %.1f\n", c->epoch_year);
	fprintf(f, "MaxTime         %.1f\n", c->epoch_year + WMM_VALIDITY_YEARS);
	/* WMM report: valid from 1 km below to 850 km above the ellipsoid */
	fprintf(f, "MinHeight       -1000\n");
	fprintf(f, "MaxHeight       850000\n");
	fprintf(f, "Type            Linear\n");
	fprintf(f, "Normalization   Schmidt\n");
	fprintf(f, "ByteOrder       Little\n");
	fprintf(f, "ID              %s\n", id);
	return finish_file(f, tmp, path);
}

static void usage(FILE *out)
{
	fprintf(out, "usage: wmm_convert_tool --input WMM2025.COF --output-dir DIR [--name wmm2025]\n"
		     "Converts NOAA's WMM coefficient file into GeographicLib's DIR/NAME.wmm and\n"
		     "DIR/NAME.wmm.cof.\n");
}

int main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "input", required_argument, NULL, 'i' },
		{ "output-dir", required_argument, NULL, 'o' },
		{ "name", required_argument, NULL, 'n' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	const char *input = NULL, *outdir = NULL, *name = "wmm2025";
	static struct wmm_coefficients coef;
	char header[256];
	const char *base;
	FILE *in;
	int opt, rc;

	while ((opt = getopt_long(argc, argv, "i:o:n:h", options, NULL)) != -1) {
		switch (opt) {
		case 'i': input = optarg; break;
		case 'o': outdir = optarg; break;
		case 'n': name = optarg; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 2;
		}
	}
	if (!input || !outdir || optind != argc || !*name || strchr(name, '/')) {
		usage(stderr);
		return 2;
	}
	in = fopen(input, "r");
	if (!in) {
		fprintf(stderr, "wmm_convert_tool: cannot open %s: %s\n", input, strerror(errno));
		return 1;
	}
	if (!fgets(header, sizeof(header), in)) {
		fclose(in);
		fail(input, 1, "empty file");
		return 1;
	}
	rc = parse_header(input, header, &coef);
	if (rc == 0)
		rc = parse_coefficients(input, in, &coef);
	fclose(in);
	if (rc < 0)
		return 1;
	base = strrchr(input, '/');
	base = base ? base + 1 : input;
	if (write_model(&coef, base, outdir, name) < 0)
		return 1;
	printf("wmm_convert_tool: %s (degree %d, epoch %.1f) -> %s/%s.wmm(.cof)\n", coef.label,
	       coef.degree, coef.epoch_year, outdir, name);
	return 0;
}
