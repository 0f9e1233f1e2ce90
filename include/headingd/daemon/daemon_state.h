/* daemon_state: everything `headingd run` holds, and its life cycle: open the services,
 * reload on SIGHUP (a bad new config is refused and the old one stays), answer the socket's
 * status and control commands, report health to systemd. The loop itself is daemon.c. */
#ifndef HEADINGD_DAEMON_STATE_H
#define HEADINGD_DAEMON_STATE_H

#include <jansson.h>
#include <stdbool.h>
#include <stdint.h>

#include "headingd/calib/calib_session.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon.h"
#include "headingd/base/event_loop.h"
#include "headingd/sensor/gpio_lines.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/lcm/lcm_motion.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/daemon/notify.h"
#include "headingd/daemon/sensor_link.h"
#include "headingd/publish/socket/socket_server.h"

struct geomag;

/* The calibration in force and where it came from (status, rollback). */
struct daemon_calibration_info {
	bool loaded;
	char method[32];
	char saved_at[40];
	double residual_pct;
	double expected_error_deg;
	bool has_accel;
	char problem[ERROR_INFO_TEXT_MAX];   /* why the file was refused at start-up, "" if fine */
};

/* A recalibration in progress (issue: recalibration). */
struct daemon_recalibration {
	bool active;
	uint64_t client_id;          /* who started it: progress goes there */
	bool accel;                  /* also fit the accelerometer */
	char method[16];             /* auto, ellipsoid, minmax, planar */
	double started_s;
	double timeout_s;
	double last_progress_s;
	struct calib_session session;
	bool fitted;                 /* a fit is ready to apply */
	struct calibration candidate;
	char *candidate_json;        /* the file text to save on apply */
};

struct daemon_state {
	struct daemon_options opts;
	struct headingd_config cfg;
	struct event_loop loop;
	int signal_fd, timer_fd, watchdog_fd;
	struct notify notify;
	struct sensor_link sensor;
	bool sensor_ready;
	unsigned long sensor_recoveries_seen; /* sensor.recoveries the engine was told of */
	struct heading_engine engine;
	struct socket_server *server;
	struct lcm_publisher lcm;
	struct lcm_motion motion;            /* odometry in; active when motion_open */
	bool motion_open;
	struct gpio_line_set *disruptors;
	struct gpio_line_set *drdy;          /* data-ready line, NULL = timer polling */
	struct geomag *geomag;
	double reference_updated_s;
	struct daemon_calibration_info calibration;
	struct daemon_recalibration recal;

	double start_s;
	double last_tick_s;
	unsigned long ticks, samples;
	/* measured sample rate: samples counted over the current window */
	double rate_window_start_s;
	unsigned long rate_window_samples;
	double rate_measured_hz;

	struct heading_output last;
	bool have_last;
	int64_t last_utime_us;
	char status_line[256];
	json_t *status_extra;                /* keys added to STATUS (gpio), rebuilt per request */
	char last_error[ERROR_INFO_TEXT_MAX];
	unsigned long reloads, reloads_refused;
};

/* Open everything after the config is loaded: sensor link, engine + calibration, socket,
 * LCM, GPIO. Only a socket that cannot be bound is fatal; LCM and the sensor retry. */
int daemon_state_open(struct daemon_state *d, struct error_info *err);
void daemon_state_close(struct daemon_state *d);

/* SIGHUP or {"cmd":"reload"}: load the config again; apply it only when it is valid.
 * Returns 0 or the load error (with the old config still in force). */
int daemon_state_reload(struct daemon_state *d);

/* Provided by daemon.c (they need its clock and fds). */
int daemon_state_config_load(struct daemon_state *d, struct headingd_config *cfg, struct error_info *err);
int daemon_state_timer_reset(struct daemon_state *d);
void daemon_state_reference_refresh(struct daemon_state *d);

void daemon_state_note_error(struct daemon_state *d, const char *text);
void daemon_state_rate_add(struct daemon_state *d, double now_s);
/* sd_notify STATUS= when the one-line summary changed. */
void daemon_state_update_status(struct daemon_state *d);
bool daemon_state_disruptor_active(const struct daemon_state *d);

#endif
