/* test_raw_csv: the raw-sample CSV parser and writer against hand-written inputs whose
 * contents are known exactly, plus the shared real recordings. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "check.h"
#include "headingd/recording/raw_csv_file.h"
#include "headingd/recording/raw_csv_reader.h"
#include "headingd/recording/raw_csv_write.h"

static unsigned long stream_compared, stream_differed;

/* The streaming reader over the same text, from a file: the same rows bit for bit, the same
 * counts, or the same error (both messages name the file); and its checking pass
 * (raw_csv_reader_check) the same verdict and row counts. */
static void stream_check(const char *text, size_t len)
{
	char path[] = "/tmp/test_raw_csv_stream_XXXXXX";
	int fd = mkstemp(path);
	struct raw_recording rec;
	struct error_info werr, serr;
	struct raw_csv_reader *r = NULL;
	bool same = true;

	if (fd < 0 || write(fd, text, len) != (ssize_t)len) {
		CHECK(!"cannot write the stream's file");
		return;
	}
	close(fd);
	int wrc = raw_csv_parse(text, len, path, &rec, &werr);
	int src = raw_csv_reader_open(path, &r, &serr);
	size_t i = 0;
	if (src == 0) {
		const struct raw_csv_columns *c = raw_csv_reader_columns(r);
		struct raw_row row;
		same = wrc != 0 || (c->has_time == rec.has_time && c->has_accel == rec.has_accel &&
				    c->has_mag == rec.has_mag && c->has_truth == rec.has_truth &&
				    c->has_motion == rec.has_motion);
		while ((src = raw_csv_reader_next(r, &row, &serr)) == 1) {
			if (wrc == 0 && i < rec.count) {
				same = same && !memcmp(&row.sample, &rec.samples[i], sizeof(row.sample));
				if (rec.has_truth)
					same = same && !memcmp(&row.truth, &rec.truth[i], sizeof(row.truth));
				if (rec.has_motion)
					same = same && !memcmp(&row.motion, &rec.motion[i], sizeof(row.motion));
			}
			i++;
		}
		const struct raw_csv_counts *k = raw_csv_reader_counts(r);
		if (wrc == 0 && src == 0)
			same = same && i == rec.count && k->rows == rec.count &&
			       k->rows_without_accel == rec.rows_without_accel &&
			       k->rows_without_mag == rec.rows_without_mag &&
			       k->rows_incomplete == raw_recording_rows_incomplete(&rec);
	}
	if (wrc != 0 || src != 0)
		same = same && wrc == src && !strcmp(werr.text, serr.text);
	/* the checking pass agrees: no error where the parse has none, the same one where it has */
	struct raw_csv_reader *c = NULL;
	struct error_info cerr;
	int crc = raw_csv_reader_open(path, &c, &cerr);
	if (crc == 0) {
		crc = raw_csv_reader_check(c, &cerr);
		if (crc == 0)
			same = same && raw_csv_reader_counts(c)->rows == (wrc == 0 ? rec.count : i) &&
			       (wrc != 0 || raw_csv_reader_counts(c)->rows_incomplete == raw_recording_rows_incomplete(&rec));
	}
	same = same && crc == wrc && (crc == 0 || !strcmp(cerr.text, werr.text));
	raw_csv_reader_close(c);
	stream_compared++;
	if (!same && stream_differed++ < 10)
		fprintf(stderr, "stream differs: parse %d '%s', stream %d '%s' after %zu rows\n", wrc,
			wrc ? werr.text : "", src, src ? serr.text : "", i);
	raw_csv_reader_close(r);
	raw_recording_free(&rec);
	unlink(path);
}

/* A field that is a plain decimal right up to its comma is parsed in one scan, any other
 * through the general path (split, trim, parse): the same text with a space after every
 * comma and newline (which trimming removes, and which sends every field the general way)
 * gives the same rows bit for bit, or the same error. */
static unsigned long padded_compared, padded_differed;

static void padded_check(const char *text, size_t len)
{
	char *padded = malloc(2 * len + 1);
	size_t n = 0;

	if (!padded)
		return;
	for (size_t i = 0; i < len; i++) {
		padded[n++] = text[i];
		if (text[i] == ',' || text[i] == '\n')
			padded[n++] = ' ';
	}
	struct raw_recording a, b;
	struct error_info ea, eb;
	int ra = raw_csv_parse(text, len, "x.csv", &a, &ea), rb = raw_csv_parse(padded, n, "x.csv", &b, &eb);
	bool same = ra == rb;
	if (same && ra == 0) {
		same = a.count == b.count && a.has_truth == b.has_truth && a.has_motion == b.has_motion &&
		       a.rows_without_accel == b.rows_without_accel && a.rows_without_mag == b.rows_without_mag;
		for (size_t i = 0; same && i < a.count; i++)
			same = !memcmp(&a.samples[i], &b.samples[i], sizeof(a.samples[i])) &&
			       (!a.has_truth || !memcmp(&a.truth[i], &b.truth[i], sizeof(a.truth[i]))) &&
			       (!a.has_motion || !memcmp(&a.motion[i], &b.motion[i], sizeof(a.motion[i])));
	} else if (same) {
		same = !strcmp(ea.text, eb.text);
	}
	padded_compared++;
	if (!same && padded_differed++ < 10)
		fprintf(stderr, "padded text differs: %d '%s' vs %d '%s'\n", ra, ra ? ea.text : "", rb, rb ? eb.text : "");
	raw_recording_free(&a);
	raw_recording_free(&b);
	free(padded);
}

static int parse(const char *text, struct raw_recording *rec, struct error_info *err)
{
	stream_check(text, strlen(text));
	padded_check(text, strlen(text));
	return raw_csv_parse(text, strlen(text), "x.csv", rec, err);
}

static void test_full_header(void)
{
	const char *text =
		"# recorded by a test\n"
		"#another comment\n"
		"\n"
		"t,ax,ay,az,mx,my,mz\n"
		"0.5,0.1,-0.2,9.8,20,1.5,-45\n"
		"  # indented comment\n"
		"0.52, 0.2 ,-0.3,9.7,21,2.5e0,-44\n";
	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(parse(text, &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 2);
	CHECK(rec.has_time && rec.has_accel && rec.has_mag && !rec.has_truth);
	CHECK(rec.truth == NULL);
	if (rec.count == 2) {
		CHECK_NEAR(rec.samples[0].t_s, 0.5, 0);
		CHECK_NEAR(rec.samples[0].accel_mps2[2], 9.8, 0);
		CHECK_NEAR(rec.samples[0].mag_ut[2], -45, 0);
		CHECK_NEAR(rec.samples[1].t_s, 0.52, 0);
		CHECK_NEAR(rec.samples[1].accel_mps2[0], 0.2, 0);
		CHECK_NEAR(rec.samples[1].mag_ut[1], 2.5, 0);
		CHECK(rec.samples[1].has_accel && rec.samples[1].has_mag);
	}
	raw_recording_free(&rec);
	CHECK(rec.samples == NULL && rec.count == 0);
}

static void test_mag_only_crlf_unknown_columns(void)
{
	/* Column order differs from the writer's, an unknown column holds text, CRLF ends, no
	 * trailing newline at the end. */
	const char *text = "mz,note,my,mx\r\n1,hello,2,3\r\n4,world,5,6";
	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(parse(text, &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 2);
	CHECK(!rec.has_time && !rec.has_accel && rec.has_mag);
	if (rec.count == 2) {
		CHECK_NEAR(rec.samples[0].mag_ut[0], 3, 0);
		CHECK_NEAR(rec.samples[0].mag_ut[1], 2, 0);
		CHECK_NEAR(rec.samples[0].mag_ut[2], 1, 0);
		CHECK_NEAR(rec.samples[1].mag_ut[2], 4, 0);
		CHECK(!rec.samples[1].has_accel);
		/* no t column: t = row index / 100 */
		CHECK_NEAR(rec.samples[1].t_s, 0.01, 1e-15);
	}
	raw_recording_free(&rec);
}

static void test_truth_columns(void)
{
	const char *text = "t,ax,ay,az,mx,my,mz,true_heading_mag,true_pitch,true_roll\n"
			   "1,0,0,9.8,20,0,45,123.5,-2,3\n"
			   "2,0,0,9.8,20,0,45,nan,,3\n";
	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(parse(text, &rec, &err), 0);
	CHECK(rec.has_truth && rec.truth != NULL);
	if (rec.count == 2 && rec.truth) {
		CHECK_NEAR(rec.truth[0].heading_mag_deg, 123.5, 0);
		CHECK_NEAR(rec.truth[0].pitch_deg, -2, 0);
		CHECK_NEAR(rec.truth[0].roll_deg, 3, 0);
		CHECK(isnan(rec.truth[1].heading_mag_deg));
		CHECK(isnan(rec.truth[1].pitch_deg));
		CHECK_NEAR(rec.truth[1].roll_deg, 3, 0);
	}
	raw_recording_free(&rec);
}

/* Each bad input must fail with -EINVAL and a message containing the expected fragment. */
static void expect_error(const char *text, const char *fragment)
{
	struct raw_recording rec;
	struct error_info err;
	int rc = parse(text, &rec, &err);
	CHECK_INT_EQ(rc, -EINVAL);
	CHECK_MSG(strstr(err.text, fragment) != NULL, "message '%s' lacks '%s'", err.text, fragment);
	CHECK(rec.samples == NULL && rec.count == 0);
}

static void test_errors(void)
{
	expect_error("t,ax,ay,az,mx,my,mz\n0,0,0,9.8,20,0,45\n# c\n1,0,0,9.8,abc,0,45\n",
		     "x.csv:4: column mx: 'abc' is not a number");
	expect_error("mx,my,mz\n1,2\n", "x.csv:2: 2 fields but the header has 3 columns");
	expect_error("mx,my,mz\n1,2,3,4\n", "x.csv:2: more fields");
	expect_error("mx,my,mz\n1,,3\n", "x.csv:2: column my is empty");
	expect_error("mx,my,mz\n1,2,3x\n", "column mz: '3x' is not a number");
	expect_error("mx,my,mz\n1,inf,3\n", "column my: 'inf' is not a finite number");
	expect_error("mx,my,mz\n1,nan,3\n", "not a finite number");
	expect_error("mx,my\n1,2\n", "x.csv:1: header has only some of mx, my, mz");
	expect_error("ax,az,mx,my,mz\n", "only some of ax, ay, az");
	expect_error("t,foo\n1,2\n", "x.csv:1: header names neither");
	expect_error("mx,my,mz,mx\n", "column 'mx' appears twice");
	expect_error("# only comments\n\n", "x.csv: no header line");
	expect_error("", "no header line");
	/* A second header (two recordings concatenated) is a bad data line. */
	expect_error("mx,my,mz\n1,2,3\nmx,my,mz\n", "x.csv:3: column mx: 'mx' is not a number");
	/* Line numbers count CRLF lines correctly. */
	expect_error("mx,my,mz\r\n1,2,3\r\n1,2,oops\r\n", "x.csv:3: column mz: 'oops'");
}

/* A magnetometer read at half the accelerometer's rate: its cells are empty on every other
 * row. Those rows carry accel only and are counted; an accel row that is empty is counted
 * the same way; the numbers that are there come through exactly. */
static void test_empty_sensor_cells(void)
{
	const char *text = "t,ax,ay,az,mx,my,mz\n"
			   "0.00,0.1,0.2,9.8,20,1,-45\n"
			   "0.01,0.1,0.2,9.8,,,\n"
			   "0.02,0.3,0.2,9.8,21,2,-44\n"
			   "0.03, , ,  ,22,3,-43\n"
			   "0.04,0.1,0.2,9.8, , , \n";
	struct raw_recording rec;
	struct error_info err;

	CHECK_MSG(parse(text, &rec, &err) == 0, "%s", err.text);
	CHECK_INT_EQ(rec.count, 5);
	CHECK_INT_EQ(rec.rows_without_mag, 2);
	CHECK_INT_EQ(rec.rows_without_accel, 1);
	if (rec.count == 5) {
		static const bool mag_here[5] = {true, false, true, true, false};
		static const bool accel_here[5] = {true, true, true, false, true};

		for (int i = 0; i < 5; i++) {
			CHECK_INT_EQ(rec.samples[i].has_mag, mag_here[i]);
			CHECK_INT_EQ(rec.samples[i].has_accel, accel_here[i]);
		}
		CHECK_NEAR(rec.samples[2].mag_ut[0], 21, 0);
		CHECK_NEAR(rec.samples[2].accel_mps2[0], 0.3, 0);
		CHECK_NEAR(rec.samples[3].mag_ut[2], -43, 0);
		CHECK_NEAR(rec.samples[1].t_s, 0.01, 0);
	}
	raw_recording_free(&rec);
	/* Part of a group empty is a damaged row, and a bad number is still an error. */
	expect_error("t,ax,ay,az,mx,my,mz\n0,0,0,9.8,20,0,45\n1,0,,9.8,,,\n",
		     "x.csv:3: column ay is empty while the other accelerometer columns have numbers");
	expect_error("t,ax,ay,az,mx,my,mz\n0,0,0,9.8,,,\n1,0,0,9.8,20,x,45\n", "x.csv:3: column my: 'x' is not a number");
	expect_error("t,ax,ay,az,mx,my,mz\n,0,0,9.8,20,0,45\n", "x.csv:2: column t is empty");
}

static void test_not_nul_terminated(void)
{
	/* The parser must respect len: the digits after it are not part of the text. */
	const char text[] = "mx,my,mz\n1,2,3\n4,5,6999";
	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(raw_csv_parse(text, strlen(text) - 3, "x.csv", &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 2);
	if (rec.count == 2)
		CHECK_NEAR(rec.samples[1].mag_ut[2], 6, 0);
	raw_recording_free(&rec);
}

static void test_many_rows(void)
{
	/* Enough rows to exercise the geometric growth several times. */
	size_t rows = 5000;
	size_t cap = 64 + rows * 32;
	char *text = malloc(cap);
	size_t len = (size_t)snprintf(text, cap, "t,mx,my,mz\n");
	for (size_t i = 0; i < rows; i++)
		len += (size_t)snprintf(text + len, cap - len, "%zu,%zu,0,-1\n", i, i * 2);
	struct raw_recording rec;
	struct error_info err;
	stream_check(text, len);
	CHECK_INT_EQ(raw_csv_parse(text, len, "big.csv", &rec, &err), 0);
	CHECK_INT_EQ(rec.count, rows);
	if (rec.count == rows) {
		CHECK_NEAR(rec.samples[rows - 1].t_s, (double)(rows - 1), 0);
		CHECK_NEAR(rec.samples[rows - 1].mag_ut[0], (double)(2 * (rows - 1)), 0);
	}
	raw_recording_free(&rec);
	free(text);
}

static void test_bom(void)
{
	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(parse("\xEF\xBB\xBFt,mx,my,mz\n2.5,1,2,3\n", &rec, &err), 0);
	CHECK(rec.has_time);
	if (rec.count == 1)
		CHECK_NEAR(rec.samples[0].t_s, 2.5, 0);
	raw_recording_free(&rec);
}

/* Deterministic mutations of a valid file: the parser either accepts the text or refuses it
 * with a "x.csv:LINE:" or "x.csv:" message; it never crashes or leaks (ASan build). */
static void test_mutations(void)
{
	const char *base = "# c\nt,ax,ay,az,mx,my,mz,true_heading_mag\n0.1,0,0,9.8,20,0,-45,10\n"
			   "0.2,0.1,0,9.8,21,1,-44,\n0.3,-1e-3,2,9.7,19,-1,-46,nan\n";
	size_t len = strlen(base);
	static const char alphabet[] = ",\n\r#-.e0123456789 \tabcxyz\0";
	uint64_t x = 0x9E3779B97F4A7C15ull;
	char buf[256];
	int accepted = 0, refused = 0;

	for (int iter = 0; iter < 3000; iter++) {
		memcpy(buf, base, len);
		size_t n = len;
		int edits = 1 + iter % 4;
		for (int e = 0; e < edits; e++) {
			x ^= x << 13;
			x ^= x >> 7;
			x ^= x << 17;
			size_t pos = (size_t)(x % n);
			char c = alphabet[(x >> 20) % (sizeof(alphabet) - 1)];
			if ((x >> 40) % 3 == 0 && n + 1 < sizeof(buf)) { /* insert */
				memmove(buf + pos + 1, buf + pos, n - pos);
				buf[pos] = c;
				n++;
			} else if ((x >> 40) % 3 == 1 && n > 1) { /* delete */
				memmove(buf + pos, buf + pos + 1, n - pos - 1);
				n--;
			} else {
				buf[pos] = c;
			}
		}
		struct raw_recording rec;
		struct error_info err;
		stream_check(buf, n);
		padded_check(buf, n);
		int rc = raw_csv_parse(buf, n, "x.csv", &rec, &err);
		if (rc == 0) {
			accepted++;
			CHECK(rec.count <= 3);
			raw_recording_free(&rec);
		} else {
			refused++;
			CHECK_MSG(rc == -EINVAL && !strncmp(err.text, "x.csv:", 6), "rc %d, '%s'", rc, err.text);
			CHECK(rec.samples == NULL);
		}
	}
	CHECK(accepted > 100 && refused > 100);
}

static void test_write_read_roundtrip(void)
{
	char path[] = "/tmp/test_raw_csv_XXXXXX";
	int fd = mkstemp(path);
	CHECK(fd >= 0);
	if (fd < 0)
		return;
	FILE *f = fdopen(fd, "w");
	struct sample s[2];
	memset(s, 0, sizeof(s));
	s[0] = (struct sample){ .t_s = 12.345678, .accel_mps2 = { 0.123456789, -0.5, 9.80665 },
				.mag_ut = { 19.9999999, -0.000123456789, 45.25 }, .has_accel = true, .has_mag = true };
	s[1] = s[0];
	s[1].t_s = 12.355678;
	struct raw_truth truth[2] = { { 10.5, -1.25, 2.5 }, { NAN, 0, 0 } };
	CHECK_INT_EQ(raw_csv_write_header(f, true), 0);
	CHECK_INT_EQ(raw_csv_write_row(f, &s[0], &truth[0]), 0);
	CHECK_INT_EQ(raw_csv_write_row(f, &s[1], &truth[1]), 0);
	fclose(f);

	struct raw_recording rec;
	struct error_info err;
	CHECK_INT_EQ(raw_csv_read_file(path, &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 2);
	CHECK(rec.has_truth && rec.has_time);
	if (rec.count == 2 && rec.truth) {
		CHECK_NEAR(rec.samples[0].t_s, s[0].t_s, 1e-6);
		for (int i = 0; i < 3; i++) {
			CHECK_NEAR(rec.samples[0].accel_mps2[i], s[0].accel_mps2[i], 1e-8 * 10);
			CHECK_NEAR(rec.samples[0].mag_ut[i], s[0].mag_ut[i], 1e-7);
		}
		CHECK_NEAR(rec.truth[0].heading_mag_deg, 10.5, 1e-9);
		CHECK(isnan(rec.truth[1].heading_mag_deg));
	}
	raw_recording_free(&rec);
	unlink(path);

	/* A missing file is an error that names it. */
	CHECK_INT_EQ(raw_csv_read_file("/nonexistent/dir/x.csv", &rec, &err), -ENOENT);
	CHECK(strstr(err.text, "/nonexistent/dir/x.csv") != NULL);
}

static void test_shared_recordings(void)
{
	/* Real files: row counts from their names / README; each must parse. */
	static const struct {
		const char *file;
		size_t rows;
		bool accel;
	} files[] = {
		{ "astropi_lsm9ds1_3034.csv", 3034, false },
		{ "ck_explorer_acc_mag.csv", 12000, true },
		{ "lsm303_pi_planar.csv", 294, true },
		{ "nliaudat_planar_243.csv", 243, false },
		{ "px4_mag_231.csv", 231, false },
	};
	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		char path[512];
		snprintf(path, sizeof(path), "%s/data/real/%s", HEADINGD_SHARED_DIR, files[i].file);
		if (access(path, R_OK) != 0) {
			fprintf(stderr, "skip %s (not present)\n", path);
			continue;
		}
		struct raw_recording rec;
		struct error_info err;
		int rc = raw_csv_read_file(path, &rec, &err);
		CHECK_MSG(rc == 0, "%s: %s", files[i].file, err.text);
		CHECK_MSG(rec.count == files[i].rows, "%s: %zu rows, expected %zu", files[i].file, rec.count,
			  files[i].rows);
		CHECK(rec.has_mag);
		CHECK(rec.has_accel == files[i].accel);
		raw_recording_free(&rec);
	}
}

/* Odometry columns: optional like the truth; empty or nan = no report on that row. */
static void test_odometry_columns(void)
{
	struct raw_recording rec;
	struct error_info err;
	const char *text = "t,ax,ay,az,mx,my,mz,speed_mps,yaw_rate_dps\n"
			   "0,0,0,9.8,20,0,-45,1.5,-12\n"
			   "0.01,0,0,9.8,20,0,-45,,\n"
			   "0.02,0,0,9.8,20,0,-45,nan,nan\n"
			   "0.03,0,0,9.8,20,0,-45,2,nan\n";

	CHECK_INT_EQ(parse(text, &rec, &err), 0);
	CHECK(rec.has_motion && rec.motion != NULL && !rec.has_truth);
	CHECK_INT_EQ(rec.count, 4);
	if (rec.count == 4 && rec.motion) {
		CHECK_NEAR(rec.motion[0].speed_mps, 1.5, 0);
		CHECK_NEAR(rec.motion[0].yaw_rate_dps, -12, 0);
		CHECK(isnan(rec.motion[1].speed_mps) && isnan(rec.motion[1].yaw_rate_dps));
		CHECK(isnan(rec.motion[2].speed_mps));
		CHECK_NEAR(rec.motion[3].speed_mps, 2, 0);
		CHECK(isnan(rec.motion[3].yaw_rate_dps));
	}
	raw_recording_free(&rec);
	/* a speed that is not a number is an error naming the column */
	CHECK_INT_EQ(parse("t,ax,ay,az,mx,my,mz,speed_mps\n0,0,0,9.8,20,0,-45,fast\n", &rec, &err), -EINVAL);
	CHECK(strstr(err.text, "x.csv:2: column speed_mps: 'fast' is not a number") != NULL);
	/* without the columns: no motion */
	CHECK_INT_EQ(parse("t,ax,ay,az,mx,my,mz\n0,0,0,9.8,20,0,-45\n", &rec, &err), 0);
	CHECK(!rec.has_motion && rec.motion == NULL);
	raw_recording_free(&rec);
}

/* Issue 13 item 7: a file over the bound is refused from its size, at once (a sparse file
 * of 1 GiB + 1 byte must not be read: max RSS stays far below it); one of exactly the
 * bound is read. */
/* disruptor_NAME columns: written by the writer, read back by name and state (the streaming
 * rows carry them); a cell other than 0 or 1, a name twice, more than the lines there can be
 * are errors naming the column or the limit. */
static void test_disruptor_columns(void)
{
	static const char *const names[2] = { "left", "pump-2" };
	char path[] = "/tmp/test_raw_csv_lines_XXXXXX";
	int fd = mkstemp(path);
	struct raw_csv_reader *r = NULL;
	struct raw_recording rec;
	struct error_info err;
	struct raw_row row;
	unsigned states[3] = { 0u, 2u, 3u };
	FILE *f;

	CHECK(fd >= 0);
	if (fd < 0)
		return;
	f = fdopen(fd, "w");
	struct sample s = { .t_s = 1.0, .accel_mps2 = { 0, 0, 9.8 }, .mag_ut = { 20, 0, -45 }, .has_accel = true,
			    .has_mag = true };
	CHECK_INT_EQ(raw_csv_write_header_lines(f, false, names, 2), 0);
	for (int i = 0; i < 3; i++) {
		s.t_s = 1.0 + 0.01 * i;
		CHECK_INT_EQ(raw_csv_write_row_lines(f, &s, NULL, states[i], 2), 0);
	}
	fclose(f);
	CHECK_INT_EQ(raw_csv_reader_open(path, &r, &err), 0);
	if (r) {
		const struct raw_csv_columns *c = raw_csv_reader_columns(r);

		CHECK_INT_EQ(c->disruptor_count, 2);
		CHECK(!strcmp(c->disruptor_names[0], "left") && !strcmp(c->disruptor_names[1], "pump-2"));
		for (int i = 0; i < 3; i++) {
			CHECK_INT_EQ(raw_csv_reader_next(r, &row, &err), 1);
			CHECK_INT_EQ(row.disruptors, states[i]);
		}
		CHECK_INT_EQ(raw_csv_reader_next(r, &row, &err), 0);
		raw_csv_reader_close(r);
	}
	unlink(path);

	/* the header the writer gives, and the same columns read whole (checked, not kept) */
	CHECK_INT_EQ(parse("t,ax,ay,az,mx,my,mz,disruptor_m\n0,0,0,9.8,20,0,-45,1\n", &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 1);
	raw_recording_free(&rec);
	CHECK_INT_EQ(parse("t,ax,ay,az,mx,my,mz,disruptor_m\n0,0,0,9.8,20,0,-45,2\n", &rec, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "x.csv:2: column disruptor_m: '2' is not 0 or 1") != NULL, "%s", err.text);
	CHECK_INT_EQ(parse("t,ax,ay,az,mx,my,mz,disruptor_m\n0,0,0,9.8,20,0,-45,\n", &rec, &err), -EINVAL);
	CHECK_INT_EQ(parse("t,mx,my,mz,disruptor_m,disruptor_m\n", &rec, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "'disruptor_m' appears twice") != NULL, "%s", err.text);
	CHECK_INT_EQ(parse("mx,my,mz,disruptor_a,disruptor_b,disruptor_c,disruptor_d,disruptor_e,disruptor_f,"
			   "disruptor_g,disruptor_h,disruptor_i\n", &rec, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "more than 8 disruptor_ columns") != NULL, "%s", err.text);
	/* "disruptor_" alone names no line: an unknown column, ignored */
	CHECK_INT_EQ(parse("mx,my,mz,disruptor_\n20,0,-45,x\n", &rec, &err), 0);
	raw_recording_free(&rec);
}

static void test_size_bound(void)
{
	const char *text = "t,ax,ay,az,mx,my,mz\n0,0,0,9.8,20,0,-45\n";
	size_t n = strlen(text);
	char path[] = "/tmp/test_raw_csv_size_XXXXXX";
	int fd = mkstemp(path);
	struct raw_recording rec;
	struct error_info err;
	struct rusage before, after;

	CHECK(fd >= 0);
	CHECK_INT_EQ(write(fd, text, n), (long long)n);
	CHECK_INT_EQ(raw_csv_read_file_max(path, n, &rec, &err), 0);
	CHECK_INT_EQ(rec.count, 1);
	raw_recording_free(&rec);
	CHECK_INT_EQ(raw_csv_read_file_max(path, n - 1, &rec, &err), -EFBIG);
	CHECK_MSG(strstr(err.text, "is larger than") != NULL, "%s", err.text);

	CHECK_INT_EQ(ftruncate(fd, (off_t)RAW_CSV_MAX_FILE_BYTES + 1), 0);
	getrusage(RUSAGE_SELF, &before);
	CHECK_INT_EQ(raw_csv_read_file(path, &rec, &err), -EFBIG);
	getrusage(RUSAGE_SELF, &after);
	long grown_kib = after.ru_maxrss - before.ru_maxrss;
	printf("1 GiB + 1 sparse file: refused, max RSS grew by %ld KiB\n", grown_kib);
	CHECK_MSG(grown_kib < 16 * 1024, "max RSS grew by %ld KiB refusing a 1 GiB file", grown_kib);
	close(fd);
	unlink(path);
}

/* Several times the streaming buffer, lines of varied length (so lines straddle every refill),
 * CRLF and blank lines and comments among them, an error near the end; and one line longer
 * than the buffer, refused with its number. */
static void test_stream_long_file(void)
{
	size_t cap = 3 * RAW_CSV_STREAM_BUFFER + 4096, len = 0;
	char *text = malloc(cap);
	size_t rows = 0;

	if (!text)
		return;
	len += (size_t)snprintf(text, cap, "\xEF\xBB\xBF# long\r\nt,ax,ay,az,mx,my,mz,true_heading_mag,note\n");
	while (len < 3 * RAW_CSV_STREAM_BUFFER) {
		/* every 7th row without a magnetometer reading, every 5th with unknown truth */
		len += (size_t)snprintf(text + len, cap - len, "%.6f,%.9g,-0.25,9.81,%s,%s,%.*s%s", rows * 0.01,
					rows * 1e-4, rows % 7 ? "20,1e-3,-45" : ",,", rows % 5 ? "12.5" : "nan",
					(int)(rows % 97), "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx",
					rows % 3 ? "\n" : "\r\n");
		if (rows % 1000 == 0)
			len += (size_t)snprintf(text + len, cap - len, "\n# comment\n");
		rows++;
	}
	/* the text is what it should be: all rows parse, the empty groups counted */
	struct raw_recording whole;
	struct error_info werr;
	CHECK_INT_EQ(raw_csv_parse(text, len, "long.csv", &whole, &werr), 0);
	CHECK_INT_EQ(whole.count, rows);
	CHECK_INT_EQ(whole.rows_without_mag, (rows + 6) / 7);
	raw_recording_free(&whole);
	stream_check(text, len);

	/* an error at the very end */
	len += (size_t)snprintf(text + len, cap - len, "1,2,3,4,5,6,oops,8,9");
	stream_check(text, len);
	free(text);

	/* a line that does not fit the buffer */
	char path[] = "/tmp/test_raw_csv_long_XXXXXX";
	int fd = mkstemp(path);
	CHECK(fd >= 0);
	if (fd < 0)
		return;
	FILE *f = fdopen(fd, "w");
	fprintf(f, "t,mx,my,mz,note\n0,1,2,3,x\n0,1,2,3,");
	for (int i = 0; i < RAW_CSV_STREAM_BUFFER; i++)
		fputc('y', f);
	fclose(f);
	struct raw_csv_reader *r = NULL;
	struct raw_row row;
	struct error_info err;
	CHECK_INT_EQ(raw_csv_reader_open(path, &r, &err), 0);
	if (r) {
		CHECK_INT_EQ(raw_csv_reader_next(r, &row, &err), 1);
		CHECK_INT_EQ(raw_csv_reader_next(r, &row, &err), -EINVAL);
		CHECK_MSG(strstr(err.text, ":3: line longer than") != NULL, "'%s'", err.text);
	}
	raw_csv_reader_close(r);
	unlink(path);
	CHECK_INT_EQ(raw_csv_reader_open("/nonexistent/dir/x.csv", &r, &err), -ENOENT);
	CHECK(r == NULL && strstr(err.text, "/nonexistent/dir/x.csv") != NULL);
}

int main(void)
{
	test_stream_long_file();
	test_full_header();
	test_mag_only_crlf_unknown_columns();
	test_truth_columns();
	test_odometry_columns();
	test_errors();
	test_empty_sensor_cells();
	test_not_nul_terminated();
	test_many_rows();
	test_bom();
	test_mutations();
	test_write_read_roundtrip();
	test_disruptor_columns();
	test_shared_recordings();
	test_size_bound();
	CHECK_MSG(padded_compared > 3000 && padded_differed == 0, "%lu of %lu texts differ from the same with spaces "
		  "after the commas", padded_differed, padded_compared);
	CHECK_MSG(stream_compared > 3000 && stream_differed == 0, "%lu of %lu texts differ between the stream and "
		  "the whole-text parser", stream_differed, stream_compared);
	return check_exit();
}
