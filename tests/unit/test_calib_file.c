/* test_calib_file: the calibration JSON round trip, and the refusals: checksum mismatch
 * (edited parameter), foreign JSON, wrong version, not JSON, missing file. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "headingd/calib/calib_file.h"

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
	return check_exit();
}
