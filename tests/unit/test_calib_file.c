/* test_calib_file: the calibration JSON round trip, and the refusals: checksum mismatch
 * (edited parameter), foreign JSON, wrong version, not JSON, missing file. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "headingd/calib/calib_file.h"
#include "headingd/calib/calib_plausible.h"

static void sample_calibration(struct calibration *cal, struct calib_file_meta *meta)
{
	calibration_identity(cal);
	cal->has_mag = true;
	cal->mag.offset[0] = 12.345678901234567;
	cal->mag.offset[1] = -80.1;
	cal->mag.offset[2] = 1e-7;
	cal->mag.matrix[0][1] = cal->mag.matrix[1][0] = 0.0312;
	cal->mag.matrix[2][2] = 1.0 / 3.0;
	cal->mag_alignment[0][1] = -0.0087;
	cal->mag_alignment[1][0] = 0.0087;
	cal->field_reference_ut = 49.87;
	cal->has_dip_reference = true;
	cal->dip_reference_deg = 66.04;
	cal->has_accel = true;
	cal->accel.offset[2] = 0.12;
	cal->accel.matrix[0][0] = 1.003;
	memset(meta, 0, sizeof(*meta));
	snprintf(meta->method, sizeof(meta->method), "ellipsoid");
	snprintf(meta->sensor_part, sizeof(meta->sensor_part), "lsm303agr");
	snprintf(meta->created, sizeof(meta->created), "2026-02-03T04:05:06Z");
	meta->sample_count = 5000;
	meta->has_quality = true;
	meta->quality.accepted = true;
	snprintf(meta->quality.reasons, sizeof(meta->quality.reasons), "accepted");
}

static char *to_text(const struct calibration *cal, const struct calib_file_meta *meta, size_t *len)
{
	char *buf = NULL;
	FILE *f = open_memstream(&buf, len);

	CHECK_INT_EQ(calib_file_write(f, cal, meta, NULL), 0);
	fclose(f);
	return buf;
}

/* Replace the first occurrence of from with to (same length) in text. */
static int patch(char *text, const char *from, const char *to)
{
	char *p = strstr(text, from);

	if (!p || strlen(from) != strlen(to))
		return -1;
	memcpy(p, to, strlen(to));
	return 0;
}

/* A well-formed, correctly checksummed file of cal: refused at parse with the reason. */
static void expect_implausible(const struct calibration *cal, const struct calib_file_meta *meta, const char *reason)
{
	struct calibration back;
	struct error_info err;
	size_t len = 0;
	char *text = to_text(cal, meta, &len);

	CHECK_MSG(calib_file_parse(text, len, "absurd.json", &back, NULL, &err) == -EINVAL, "accepted (%s)", reason);
	CHECK_MSG(strstr(err.text, "not a plausible calibration") && strstr(err.text, reason), "'%s' lacks '%s'",
		  err.text, reason);
	CHECK(!back.has_mag); /* identity after a refusal */
	free(text);
}

/* Issue 13 item 6: the fit's physical limits at load, not only at accept time. */
static void test_implausible(void)
{
	struct calibration good, cal;
	struct calib_file_meta meta;

	sample_calibration(&good, &meta);
	cal = good;
	memset(cal.mag.matrix, 0, sizeof(cal.mag.matrix));
	expect_implausible(&cal, &meta, "magnetometer matrix scales by 0..0");
	cal = good;
	cal.mag.matrix[0][0] = -1.0; /* a mirror: singular values fine, det < 0 */
	expect_implausible(&cal, &meta, "magnetometer matrix is a mirror");
	cal = good;
	cal.mag.matrix[1][1] = 1e300;
	expect_implausible(&cal, &meta, "outside the fit's [0.2, 5.0]");
	cal = good;
	cal.mag.offset[2] = 1e308;
	expect_implausible(&cal, &meta, "magnetometer offset 1e+308 uT is beyond the sensor's full scale");
	cal = good;
	cal.field_reference_ut = 0.0;
	expect_implausible(&cal, &meta, "field_reference_ut 0 is outside");
	cal.field_reference_ut = -50.0;
	expect_implausible(&cal, &meta, "field_reference_ut -50 is outside");
	cal = good;
	cal.dip_reference_deg = 1e308;
	expect_implausible(&cal, &meta, "dip_reference_deg 1e+308 is not an angle");
	cal = good;
	memset(cal.mag_alignment, 0, sizeof(cal.mag_alignment));
	expect_implausible(&cal, &meta, "alignment is not a rotation");
	cal = good;
	cal.mag_alignment[2][2] = -1.0; /* orthonormal but a mirror */
	expect_implausible(&cal, &meta, "alignment is a mirror");
	cal = good;
	memset(cal.accel.matrix, 0, sizeof(cal.accel.matrix));
	expect_implausible(&cal, &meta, "accelerometer matrix scales by 0..0");
	cal = good;
	cal.accel.offset[0] = 1e308;
	expect_implausible(&cal, &meta, "accelerometer offset");

	/* At the limits the fit accepts, still loaded: W eigenvalues 0.2 and 5, an offset of
	 * the AGR's full scale, a planar fit's small horizontal field. */
	struct calibration back;
	struct error_info err;
	size_t len;
	char *text;

	cal = good;
	memset(cal.mag.matrix, 0, sizeof(cal.mag.matrix));
	cal.mag.matrix[0][0] = 0.2;
	cal.mag.matrix[1][1] = 5.0;
	cal.mag.matrix[2][2] = 1.0;
	cal.mag.offset[0] = -CALIB_PLAUSIBLE_MAX_MAG_OFFSET_UT;
	text = to_text(&cal, &meta, &len);
	CHECK_MSG(calib_file_parse(text, len, "edge.json", &back, NULL, &err) == 0, "%s", err.text);
	free(text);
	cal = good;
	cal.field_reference_ut = 5.0;
	text = to_text(&cal, &meta, &len);
	CHECK(calib_file_parse(text, len, "low.json", &back, NULL, &err) == -EINVAL);
	free(text);
	snprintf(meta.method, sizeof(meta.method), "planar");
	text = to_text(&cal, &meta, &len);
	CHECK_MSG(calib_file_parse(text, len, "planar.json", &back, NULL, &err) == 0, "%s", err.text);
	free(text);
}

/* Issue 13 "also" and item 5: what the message says about a file, never what it holds. */
static void test_messages(void)
{
	struct calibration cal, back;
	struct calib_file_meta meta;
	struct error_info err;
	size_t len = 0;
	char *text;

	sample_calibration(&cal, &meta);
	text = to_text(&cal, &meta, &len);
	CHECK(patch(text, "\"version\": 1,", "\"version\": 1.0,") == -1); /* lengths differ: rebuild */
	{
		char *p = strstr(text, "\"version\": 1,");
		size_t n = strlen(text) + 3;
		char *copy = malloc(n);

		CHECK(p != NULL);
		snprintf(copy, n, "%.*s\"version\": 1.0,%s", (int)(p - text), text, p + strlen("\"version\": 1,"));
		CHECK(calib_file_parse(copy, strlen(copy), "v.json", &back, NULL, &err) == -EINVAL);
		CHECK_MSG(strstr(err.text, "\"version\" must be an integer") != NULL, "%s", err.text);
		free(copy);
	}
	free(text);

	/* Not JSON: jansson's "near '<token>'" quotes the file; the message must not. */
	const char *secret = "root:x:0:0:root:/root:/bin/bash\n";
	CHECK(calib_file_parse(secret, strlen(secret), "passwd", &back, NULL, &err) == -EINVAL);
	CHECK_MSG(strstr(err.text, "not valid JSON") && !strstr(err.text, "root"), "%s", err.text);
	/* A wrong checksum is not quoted either. */
	text = to_text(&cal, &meta, &len);
	char *sum = strstr(text, "fnv1a64:");
	CHECK(sum != NULL);
	memcpy(sum + 8, "deadbeefdeadbeef", 16);
	CHECK(calib_file_parse(text, len, "sum.json", &back, NULL, &err) == -EINVAL);
	CHECK_MSG(strstr(err.text, "checksum does not match") && !strstr(err.text, "deadbeef"), "%s", err.text);
	free(text);

	/* A directory and a FIFO given as the file: said what they are, and the FIFO does not
	 * block (no writer ever opens it). */
	char dir[] = "/tmp/test_calib_file.XXXXXX", fifo[64];
	CHECK(mkdtemp(dir) != NULL);
	CHECK_INT_EQ(calib_file_read_path(dir, &back, NULL, &err), -EISDIR);
	CHECK_MSG(strstr(err.text, "is a directory, not a file") != NULL, "%s", err.text);
	snprintf(fifo, sizeof(fifo), "%s/fifo", dir);
	CHECK_INT_EQ(mkfifo(fifo, 0600), 0);
	CHECK_INT_EQ(calib_file_read_path(fifo, &back, NULL, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "is a FIFO, not a regular file") != NULL, "%s", err.text);
	unlink(fifo);
	rmdir(dir);
}

int main(void)
{
	struct calibration cal, back;
	struct calib_file_meta meta, meta_back;
	struct error_info err;
	size_t len;
	char *text = NULL, path[256];

	sample_calibration(&cal, &meta);
	text = to_text(&cal, &meta, &len);
	CHECK_INT_EQ(calib_file_parse(text, len, "cal.json", &back, &meta_back, &err), 0);
	/* Exact: %.17g survives the JSON round trip bit for bit. */
	CHECK(memcmp(&back, &cal, sizeof(cal)) == 0);
	CHECK(strcmp(meta_back.method, "ellipsoid") == 0);
	CHECK(strcmp(meta_back.sensor_part, "lsm303agr") == 0);
	CHECK(strcmp(meta_back.created, "2026-02-03T04:05:06Z") == 0);
	CHECK_INT_EQ(meta_back.sample_count, 5000);
	CHECK_INT_EQ(meta_back.version, CALIB_FILE_VERSION);
	CHECK(meta_back.has_quality);

	/* An edited offset: damaged. */
	CHECK_INT_EQ(patch(text, "-80.0", "-81.0"), 0);
	CHECK(calib_file_parse(text, len, "cal.json", &back, NULL, &err) == -EINVAL);
	CHECK(strstr(err.text, "cal.json") && strstr(err.text, "damaged") && strstr(err.text, "headingd fit"));
	CHECK(!back.has_mag); /* refused files leave an identity calibration */
	free(text);

	/* Wrong version. */
	text = to_text(&cal, &meta, &len);
	CHECK_INT_EQ(patch(text, "\"version\": 1", "\"version\": 7"), 0);
	CHECK(calib_file_parse(text, len, "v7.json", &back, NULL, &err) == -EINVAL);
	CHECK(strstr(err.text, "v7.json") && strstr(err.text, "version"));
	free(text);

	/* Foreign JSON and not JSON. */
	{
		const char *foreign = "{\"offset\": [1, 2, 3], \"matrix\": [[1,0,0],[0,1,0],[0,0,1]]}";
		const char *garbage = "headingd calibration\x01\x02";

		CHECK(calib_file_parse(foreign, strlen(foreign), "other.json", &back, NULL, &err) == -EINVAL);
		CHECK(strstr(err.text, "other.json") && strstr(err.text, "not a headingd calibration"));
		CHECK(calib_file_parse(garbage, strlen(garbage), "junk.json", &back, NULL, &err) == -EINVAL);
		CHECK(strstr(err.text, "not valid JSON"));
		CHECK(calib_file_parse("[1,2]", 5, "arr.json", &back, NULL, &err) == -EINVAL);
	}

	/* Through a path, and without accel / dip. */
	cal.has_accel = false;
	cal.has_dip_reference = false;
	snprintf(path, sizeof(path), "/tmp/test_calib_file.%d.json", (int)getpid());
	CHECK_INT_EQ(calib_file_write_path(path, &cal, &meta, &err), 0);
	CHECK_INT_EQ(calib_file_read_path(path, &back, &meta_back, &err), 0);
	CHECK(!back.has_accel && !back.has_dip_reference && back.has_mag);
	CHECK_NEAR(back.mag.offset[0], cal.mag.offset[0], 0.0);
	unlink(path);
	CHECK(calib_file_read_path(path, &back, NULL, &err) == -ENOENT);
	CHECK(strstr(err.text, path) != NULL);
	test_implausible();
	test_messages();
	return check_exit();
}
