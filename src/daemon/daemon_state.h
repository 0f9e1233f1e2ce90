/* daemon_state: struct daemon, everything `headingd run` holds, and the status sources
 * read from it.
 *
 * Private to src/daemon/: the life cycle (daemon.c) opens, reloads and closes these
 * services, and the per-sample path (daemon_sample.c) runs on them between; nothing else
 * sees the struct. The parts (sensor_link, daemon_calibration, daemon_motion...) are each
 * handed only what they need. */
#ifndef HEADINGD_SRC_DAEMON_STATE_H
#define HEADINGD_SRC_DAEMON_STATE_H

#include <stdbool.h>

#include "headingd/base/event_loop.h"
#include "headingd/base/rate_limit.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_config.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/daemon_disruptor_lines.h"
#include "headingd/daemon/daemon_disruptors.h"
#include "headingd/daemon/daemon_motion.h"
#include "headingd/daemon/daemon_reference.h"
#include "headingd/daemon/daemon_status.h"
#include "headingd/daemon/notify.h"
#include "headingd/daemon/sensor_link.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/publish/socket/socket_server.h"
#include "headingd/sensor/gpio_lines.h"

/* Everything `headingd run` holds. */
struct daemon {
	struct daemon_options opts;
	struct headingd_config cfg;
	struct notify notify;
	struct daemon_status status;
	double start_s;
	double last_tick_s;                   /* the last sample tick served (watchdog health) */

	/* the services, in the order daemon_open starts them */
	struct event_loop loop;
	struct sensor_link sensor;
	bool sensor_ready;
	unsigned long sensor_recoveries_seen; /* sensor.recoveries the engine was told of */
	struct heading_engine engine;
	unsigned long noise_ceiling_seen;     /* engine.counters.noise_ceiling last looked at */
	struct rate_limit noise_ceiling_log;  /* its warning, once a minute at most */
	struct daemon_calibration calibration;
	bool calibration_ready;
	struct socket_server *server;
	struct lcm_publisher lcm;
	struct daemon_motion motion;          /* odometry in */
	struct daemon_disruptor_lines disruptor_lines; /* [disruptors] GPIO lines */
	struct daemon_disruptors disruptor_models; /* their learnt fields, saved */
	int signal_fd;
	int timer_fd;
	struct gpio_line_set *drdy;           /* data-ready line, NULL = timer polling */
	int watchdog_fd;
	struct daemon_reference reference;    /* the geomagnetic reference */
};

/* The parts a status report is made of. Inline: the STATUS line is also updated on the
 * sample path when the sensor fails. */
static inline struct daemon_status_sources daemon_state_status_sources(const struct daemon *d)
{
	return (struct daemon_status_sources){
		.cfg = &d->cfg,
		.sensor = &d->sensor,
		.calibration = &d->calibration,
		.engine = &d->engine,
		.lcm = &d->lcm,
		.motion = &d->motion,
		.disruptors = d->disruptor_lines.set,
		.sampling_on_drdy = d->drdy != NULL,
		.start_s = d->start_s,
	};
}

/* The STATUS= line from the sources now (sent to systemd when it changed). */
static inline void daemon_state_status_line_update(struct daemon *d)
{
	struct daemon_status_sources src = daemon_state_status_sources(d);

	daemon_status_line_update(&d->status, &src, &d->notify);
}

#endif
