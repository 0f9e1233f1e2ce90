/* test_daemon_status: the one-line summary (systemd's STATUS=) in each state a user meets,
 * from the same read-only sources the daemon passes. The expected texts are the product's
 * words: a change of wording must be a change of this test too. */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "headingd/daemon/daemon_status.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/sensor_link.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/sensor/lsm303_part.h"

static struct sensor_link sensor;
static struct daemon_calibration calibration;
static struct lcm_publisher lcm;

static const char *line_now(void)
{
	static char line[256];
	struct daemon_status_sources src = { .sensor = &sensor, .calibration = &calibration, .lcm = &lcm };

	daemon_status_line_format(&src, line, sizeof(line));
	return line;
}

#define CHECK_LINE(expected)                                                                      \
	do {                                                                                      \
		const char *got_ = line_now();                                                    \
		CHECK_MSG(strcmp(got_, expected) == 0, "expected \"%s\", got \"%s\"", expected, got_); \
	} while (0)

int main(void)
{
	sensor.state = SENSOR_LINK_OK;
	sensor.dev.part = lsm303_part_get(LSM303_PART_AGR);
	CHECK_LINE("LSM303AGR ok, uncalibrated: run `headingd calibrate`; LCM retrying");

	calibration.info.loaded = true;
	snprintf(calibration.info.method, sizeof(calibration.info.method), "ellipsoid");
	CHECK_LINE("LSM303AGR ok, calibrated (ellipsoid); LCM retrying");

	/* collecting: the coverage of the sphere so far (none yet) */
	struct calib_session_config session_cfg;

	calib_session_config_defaults(&session_cfg);
	CHECK_INT_EQ(calib_session_init(&calibration.recal.session, &session_cfg), 0);
	calibration.recal.active = true;
	CHECK_LINE("calibrating: 0% coverage; LCM retrying");

	/* the fit runs on its worker: collection has stopped, so coverage says nothing now */
	calibration.recal.fitting = true;
	size_t collected = calibration.recal.session.count;

	calibration.recal.session.count = 20000;
	CHECK_LINE("calibrating: fitting 20000 samples; LCM retrying");
	calibration.recal.session.count = collected;

	calibration.recal.active = calibration.recal.fitting = false;
	sensor.state = SENSOR_LINK_RETRYING;
	snprintf(sensor.last_error.text, sizeof(sensor.last_error.text), "no answer at 0x19");
	CHECK_LINE("sensor retrying: no answer at 0x19; LCM retrying");
	calib_session_free(&calibration.recal.session);
	return check_exit();
}
