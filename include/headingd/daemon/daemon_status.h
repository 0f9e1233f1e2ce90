/* daemon_status: what the running daemon says about itself: the one-line summary sent to
 * systemd as STATUS= (systemctl status), the socket's STATUS reply (`headingd status`), the
 * last problem noted, and the sample rate actually measured.
 *
 * It reads the daemon's parts, gathered in daemon_status_sources for each report, and calls
 * nothing back. */
#ifndef HEADINGD_DAEMON_STATUS_H
#define HEADINGD_DAEMON_STATUS_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/daemon_motion.h"
#include "headingd/daemon/notify.h"
#include "headingd/daemon/sensor_link.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "headingd/sensor/gpio_lines.h"

struct daemon_status {
	char last_error[ERROR_INFO_TEXT_MAX];    /* the last problem noted, "" = none */
	/* measured sample rate: samples counted over the current window */
	double rate_window_start_s;
	unsigned long rate_window_samples;
	double rate_measured_hz;
	/* timer ticks that passed unread (the loop was late or the process stopped): the sensor
	 * holds only its newest reading, so a late tick takes one sample, not the missed ones */
	unsigned long long sample_ticks_missed;
	char line[256];                          /* the STATUS= last sent */
	/* borrowed by the socket's reply until the next report */
	char lcm_state[ERROR_INFO_TEXT_MAX + 48];
	json_t *extra;                           /* "gpio" and "motion" */
};

/* The parts a report is made of (read only). */
struct daemon_status_sources {
	const struct headingd_config *cfg;
	const struct sensor_link *sensor;
	const struct daemon_calibration *calibration;
	const struct heading_engine *engine;
	const struct lcm_publisher *lcm;
	const struct daemon_motion *motion;
	const struct gpio_line_set *disruptors;  /* NULL = none open */
	bool sampling_on_drdy;                   /* read on data-ready edges, not the timer */
	double start_s;                          /* monotonic time the daemon started */
};

void daemon_status_note_error(struct daemon_status *st, const char *text);
/* One sample taken at monotonic now_s (the measured rate is refreshed every 2 s). */
void daemon_status_rate_add(struct daemon_status *st, double now_s);

/* Pure: the one-line summary, e.g. "LSM303AGR ok, calibrated (ellipsoid)". */
void daemon_status_line_format(const struct daemon_status_sources *src, char *line, size_t size);
/* sd_notify STATUS= when the one-line summary changed. */
void daemon_status_line_update(struct daemon_status *st, const struct daemon_status_sources *src,
			       struct notify *notify);

/* Fill the socket's STATUS reply at monotonic now_s; its strings and extra are borrowed from
 * st and src until the next report. */
void daemon_status_report(struct daemon_status *st, const struct daemon_status_sources *src, double now_s,
			  struct socket_status *out);
/* {"holding", "for_s", "step_ut"} (status "step_hold"): whether the step hold (gate_step.h)
 * holds the heading now, for how long since the step (seconds of sample time) and its size
 * (uT, body frame); for_s and step_ut null when it does not. Its reject bit is field or dip,
 * which |m| and the dip alone may not explain. */
json_t *daemon_status_step_hold(const struct heading_engine *engine);
void daemon_status_free(struct daemon_status *st);

#endif
