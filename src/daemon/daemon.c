/* daemon: `headingd run` (see daemon.h): the epoll loop and the daemon's life cycle.
 *
 * The life cycle runs one way, in this file only: daemon_open starts the services in one
 * ordered list, daemon_close stops them in exactly the reverse order, and daemon_reload
 * reads a new config and either applies it or refuses it, keeping the old one. The parts
 * (sensor_link, daemon_calibration, daemon_motion, daemon_reference, daemon_status, notify)
 * are handed what they need and never call back here. What each sample does between (the
 * sensor polled, the engine stepped, the heading out) is daemon_sample.c's, on the same
 * struct daemon (daemon_state.h). Everything else is wiring: the heading comes from
 * heading_engine, the outputs from socket_server and lcm_publisher. */
#include "headingd/daemon/daemon.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "headingd/base/clock.h"
#include "headingd/base/event_loop.h"
#include "headingd/base/log.h"
#include "headingd/base/rate_limit.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/daemon_config.h"
#include "headingd/daemon/daemon_disruptor_lines.h"
#include "headingd/daemon/daemon_disruptors.h"
#include "headingd/daemon/daemon_motion.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/daemon/daemon_reference.h"
#include "headingd/daemon/daemon_status.h"
#include "headingd/daemon/notify.h"
#include "headingd/daemon/sensor_link.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/publish/socket/socket_server.h"
#include "headingd/sensor/gpio_lines.h"

#include "daemon_sample.h"
#include "daemon_state.h"

/* With a data-ready line the sensor is read on its rising edges, and the timer only keeps
 * house (retries, LCM, "no data" detection) at DRDY_HOUSEKEEPING_HZ, polling too, so that a
 * line that stops toggling degrades to slow polling instead of silence. */
#define DRDY_HOUSEKEEPING_HZ 5.0

static int daemon_reload(struct daemon *d);

/* --- status --- */

static void on_note_error(void *user, const char *text)
{
	struct daemon *d = user;

	daemon_status_note_error(&d->status, text);
}

/* What the parts are given to report a problem with. */
static struct daemon_note note_of(struct daemon *d)
{
	return (struct daemon_note){ .error = on_note_error, .user = d };
}

/* --- descriptors --- */

static int timer_set_period(int fd, double period_s)
{
	struct itimerspec its;
	long ns = (long)(period_s * 1e9);

	memset(&its, 0, sizeof(its));
	its.it_interval.tv_sec = ns / 1000000000L;
	its.it_interval.tv_nsec = ns % 1000000000L;
	its.it_value = its.it_interval;
	return timerfd_settime(fd, 0, &its, NULL) < 0 ? -errno : 0;
}

/* Watch a descriptor just created for the loop; fd < 0 means its creation failed and errno
 * says why. */
static int fd_watch(struct daemon *d, int fd, event_handler_fn handler, struct error_info *err)
{
	int rc;

	if (fd < 0)
		return error_info_set(err, -errno, "cannot create timer/signal fds: %s", strerror(errno));
	rc = event_loop_add(&d->loop, fd, EPOLLIN, handler, d);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the event loop: %s", strerror(-rc));
	return 0;
}

/* Stop watching *fd and close it (nothing when it was never opened). */
static void fd_close(struct event_loop *loop, int *fd)
{
	if (*fd < 0)
		return;
	event_loop_remove(loop, *fd);
	close(*fd);
	*fd = -1;
}

/* --- the socket --- */

static void on_status(void *user, struct socket_status *st)
{
	struct daemon *d = user;
	struct daemon_status_sources src = daemon_state_status_sources(d);

	daemon_status_report(&d->status, &src, clock_monotonic_s(), st);
}

static json_t *on_control(void *user, const struct socket_command *cmd, const struct socket_peer *peer)
{
	struct daemon *d = user;

	if (cmd->kind == SOCKET_CMD_RELOAD) {
		if (daemon_reload(d) < 0)
			return socket_protocol_build_error("reload", d->status.last_error);
		return json_pack("{s:s,s:s,s:s}", "class", "RELOAD", "result", "ok", "config", d->cfg.source);
	}
	if (cmd->kind == SOCKET_CMD_DISRUPTOR)
		return daemon_disruptors_command(&d->disruptor_models, &d->cfg, &d->engine, cmd->args,
						 clock_monotonic_s());
	if (cmd->kind == SOCKET_CMD_CALIBRATE)
		return daemon_calibration_command(&d->calibration, &d->cfg.calibration,
						  d->sensor.dev.part ? d->sensor.dev.part->name : "", cmd, peer,
						  clock_monotonic_s());
	return socket_protocol_build_error(cmd->name, "this command is not handled by the daemon");
}

static void on_disconnected(void *user, uint64_t client_id)
{
	struct daemon *d = user;

	daemon_calibration_client_gone(&d->calibration, client_id);
}

/* A recalibration fit ended on its thread: its reply goes to the client that asked. */
static void on_fit_finished(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;

	(void)fd;
	(void)events;
	daemon_calibration_fit_finished(&d->calibration, d->server);
}

/* Sampling and publishing come first: a sample due while clients kept the loop busy is taken
 * before their requests (the timer fd is non-blocking; nothing due, nothing read). */
static void on_socket(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;

	(void)fd;
	(void)events;
	if (d->timer_fd >= 0)
		daemon_sample_on_timer(d, d->timer_fd, 0);
	socket_server_dispatch(d->server);
}

/* Only a socket that cannot be bound stops the daemon: clients could not reach it. */
static int socket_open(struct daemon *d, struct error_info *err)
{
	struct socket_server_config sc;
	struct socket_server_callbacks cb = {
		.user = d, .status = on_status, .control = on_control, .disconnected = on_disconnected,
	};

	socket_server_config_defaults(&sc);
	sc.path = d->cfg.socket.path;
	sc.mode = d->cfg.socket.mode;
	sc.group = d->cfg.socket.group;
	sc.admin_group = d->cfg.socket.admin_group[0] ? d->cfg.socket.admin_group : NULL;
	sc.max_clients = (unsigned)d->cfg.socket.max_clients;
	sc.max_line_bytes = (size_t)d->cfg.socket.max_line_bytes;
	sc.idle_timeout_s = d->cfg.socket.idle_timeout_s;
	sc.max_clients_per_uid = (unsigned)d->cfg.socket.max_clients_per_uid;
	sc.reserved_clients = (unsigned)d->cfg.socket.reserved_clients;
	d->server = socket_server_open(&sc, &cb, err);
	if (!d->server)
		return err->code;
	return fd_watch(d, socket_server_fd(d->server), on_socket, err);
}

static void socket_close(struct daemon *d)
{
	if (!d->server)
		return;
	event_loop_remove(&d->loop, socket_server_fd(d->server));
	socket_server_close(d->server);
	d->server = NULL;
}

/* --- LCM out --- */

static void lcm_config_from(const struct config_lcm *cfg, struct lcm_publisher_config *lc)
{
	lcm_publisher_config_defaults(lc);
	snprintf(lc->url, sizeof(lc->url), "%s", cfg->url);
	snprintf(lc->channel, sizeof(lc->channel), "%s", cfg->channel);
	snprintf(lc->raw_channel, sizeof(lc->raw_channel), "%s", cfg->raw_channel);
	lc->publish_raw = cfg->raw_channel[0] != '\0';
}

/* Never fatal: the publisher retries by itself (lcm_publisher_tick). */
static void lcm_open(struct daemon *d, const struct config_lcm *cfg)
{
	struct lcm_publisher_config lc;
	struct error_info err;

	lcm_config_from(cfg, &lc);
	if (lcm_publisher_init(&d->lcm, &lc, clock_monotonic_s(), &err) < 0) {
		log_warning("LCM: %s (will retry)", err.text);
		daemon_status_note_error(&d->status, err.text);
	}
}

/* --- signals --- */

static void on_signal(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;
	struct signalfd_siginfo info;

	(void)events;
	while (read(fd, &info, sizeof(info)) == sizeof(info)) {
		if (info.ssi_signo == SIGHUP) {
			daemon_reload(d);
		} else {
			log_info("signal %d: stopping", (int)info.ssi_signo);
			event_loop_request_stop(&d->loop);
		}
	}
}

/* SIGHUP, SIGTERM and SIGINT arrive on the loop as reads, never as handlers. */
static int signals_open(struct daemon *d, struct error_info *err)
{
	sigset_t mask;

	sigemptyset(&mask);
	sigaddset(&mask, SIGHUP);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	/* Their default action ends the process without daemon_close, leaving a stale socket
	 * behind; the daemon gives them no meaning. */
	signal(SIGUSR1, SIG_IGN);
	signal(SIGUSR2, SIG_IGN);
	signal(SIGALRM, SIG_IGN);
	d->signal_fd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
	return fd_watch(d, d->signal_fd, on_signal, err);
}

/* --- sampling: the sample timer and the data-ready line --- */

static void drdy_open(struct daemon *d)
{
	struct error_info err;
	char name[GPIO_LINE_SPEC_TEXT_MAX];

	if (!d->cfg.sensor.drdy.configured)
		return;
	gpio_line_spec_format(&d->cfg.sensor.drdy.spec, name, sizeof(name));
	if (gpio_line_set_open(&d->drdy, &d->cfg.sensor.drdy.spec, 1, GPIO_LINE_EDGE_RISING, "headingd-drdy",
			       &err) < 0) {
		log_error("data-ready line %s: %s; polling on the timer at %.0f Hz instead", name, err.text,
			  d->cfg.sensor.rate_hz);
		daemon_status_note_error(&d->status, err.text);
		d->drdy = NULL;
		return;
	}
	if (event_loop_add(&d->loop, gpio_line_set_fd(d->drdy, 0), EPOLLIN, daemon_sample_on_drdy_edge, d) < 0) {
		log_error("data-ready line %s: cannot watch its events; polling on the timer instead", name);
		gpio_line_set_close(d->drdy);
		d->drdy = NULL;
		return;
	}
	log_info("reading the sensor on rising edges of %s", name);
	/* Read once now that edges are armed: if the line was already high (a sample nobody
	 * read), reading clears it, and the next conversion makes the edge we wait for. */
	daemon_sample_process(d);
}

static void drdy_close(struct daemon *d)
{
	if (!d->drdy)
		return;
	event_loop_remove(&d->loop, gpio_line_set_fd(d->drdy, 0));
	gpio_line_set_close(d->drdy);
	d->drdy = NULL;
}

/* The data-ready line (again) and the timer's period to go with it: at start-up and when a
 * reload may have changed [sensor] rate_hz or drdy. Returns 0 or a negative errno. */
static int sampling_reset(struct daemon *d)
{
	drdy_close(d);
	drdy_open(d);
	return timer_set_period(d->timer_fd, 1.0 / (d->drdy ? DRDY_HOUSEKEEPING_HZ : d->cfg.sensor.rate_hz));
}

static int sampling_open(struct daemon *d, struct error_info *err)
{
	int rc;

	d->timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	rc = fd_watch(d, d->timer_fd, daemon_sample_on_timer, err);
	if (rc < 0)
		return rc;
	rc = sampling_reset(d);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the event loop: %s", strerror(-rc));
	return 0;
}

static void sampling_close(struct daemon *d)
{
	drdy_close(d);
	fd_close(&d->loop, &d->timer_fd);
}

/* --- the watchdog tick (systemd, the STATUS line, run_seconds) --- */

static void on_watchdog(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;
	uint64_t expirations;
	double now = clock_monotonic_s();
	/* Healthy = the sample timer is being served. A missing sensor does not make the
	 * daemon unhealthy: a restart would not fix the wiring, and the status says why. */
	bool healthy = now - d->last_tick_s < 1.0 + 2.0 / d->cfg.sensor.rate_hz;

	(void)events;
	if (read(fd, &expirations, sizeof(expirations)) < 0)
		return;
	daemon_state_status_line_update(d);
	notify_watchdog(&d->notify, healthy, (uint64_t)(now * 1e6));
	if (d->opts.run_seconds > 0.0 && now - d->start_s >= d->opts.run_seconds)
		event_loop_request_stop(&d->loop);
}

/* 4 Hz, or faster when systemd's watchdog wants pings more often than that. */
static int watchdog_open(struct daemon *d, struct error_info *err)
{
	double period_s = 0.25;
	uint64_t wd_us = notify_watchdog_interval_us(&d->notify);
	int rc;

	if (wd_us > 0 && (double)wd_us / 1e6 < period_s)
		period_s = (double)wd_us / 1e6;
	d->watchdog_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	rc = fd_watch(d, d->watchdog_fd, on_watchdog, err);
	if (rc < 0)
		return rc;
	rc = timer_set_period(d->watchdog_fd, period_s);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the event loop: %s", strerror(-rc));
	return 0;
}

/* --- the life cycle --- */

/* Start the services, each on those before it, with d->cfg loaded. Only the loop, the
 * sensor's memory, the socket and the descriptors are fatal; LCM, the odometry and the
 * sensor itself retry, GPIO lines and the magnetic model degrade. On failure daemon_close
 * undoes what was started. */
static int daemon_open(struct daemon *d, struct error_info *err)
{
	int rc;

	rc = event_loop_init(&d->loop);
	if (rc < 0)
		return error_info_set(err, rc, "cannot create the event loop: %s", strerror(-rc));
	rc = sensor_link_init(&d->sensor, &d->cfg.sensor, &d->cfg.sim);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the sensor: %s", strerror(-rc));
	d->sensor_ready = true;
	heading_engine_init(&d->engine, &d->cfg.engine, NULL, NULL);
	daemon_reference_init(&d->reference, &d->engine, note_of(d));
	rc = daemon_calibration_init(&d->calibration, &d->engine, note_of(d), err);
	d->calibration_ready = true;
	if (rc < 0)
		return rc;
	rc = fd_watch(d, daemon_calibration_fd(&d->calibration), on_fit_finished, err);
	if (rc < 0)
		return rc;
	daemon_calibration_set_tracking(&d->calibration, &d->cfg.tracking);
	daemon_calibration_load(&d->calibration, d->cfg.calibration.file);
	daemon_disruptors_load(&d->disruptor_models, &d->cfg, &d->engine, note_of(d));
	rc = socket_open(d, err);
	if (rc < 0)
		return rc;
	lcm_open(d, &d->cfg.lcm);
	daemon_motion_init(&d->motion, &d->loop, &d->engine, note_of(d));
	daemon_motion_open(&d->motion, &d->cfg.motion, d->cfg.lcm.url, clock_monotonic_s());
	daemon_disruptor_lines_init(&d->disruptor_lines, &d->loop, note_of(d));
	daemon_disruptor_lines_open(&d->disruptor_lines, &d->cfg);
	rc = signals_open(d, err);
	if (rc < 0)
		return rc;
	rc = sampling_open(d, err);
	if (rc < 0)
		return rc;
	rc = watchdog_open(d, err);
	if (rc < 0)
		return rc;
	daemon_reference_update(&d->reference, &d->cfg.location, d->start_s);
	return 0;
}

/* daemon_open's list backwards. Each step is a no-op for a service that never started. */
static void daemon_close(struct daemon *d)
{
	daemon_reference_close(&d->reference);
	fd_close(&d->loop, &d->watchdog_fd);
	sampling_close(d);
	fd_close(&d->loop, &d->signal_fd);
	daemon_disruptor_lines_close(&d->disruptor_lines);
	if (d->sensor_ready)
		daemon_disruptors_tick(&d->disruptor_models, &d->cfg, &d->engine, clock_monotonic_s(), true);
	daemon_motion_close(&d->motion);
	lcm_publisher_close(&d->lcm);
	socket_close(d);
	if (d->calibration_ready) {
		event_loop_remove(&d->loop, daemon_calibration_fd(&d->calibration));
		daemon_calibration_free(&d->calibration);
	}
	d->calibration_ready = false;
	if (d->sensor_ready)
		sensor_link_close(&d->sensor);
	d->sensor_ready = false;
	event_loop_close(&d->loop);
	daemon_status_free(&d->status);
}

/* SIGHUP or {"cmd":"reload"}: read the config again and apply it only when it is valid;
 * otherwise it is refused and the old one stays in force. Returns 0 or the error (also
 * noted for status). Services are reopened only when their settings changed, except the
 * GPIO lines, the calibration and the reference, which are cheap and read afresh. */
static int daemon_reload(struct daemon *d)
{
	static struct headingd_config fresh; /* large; reload is not re-entrant */
	struct error_info err;
	bool frame_changed;
	int rc;

	notify_reloading(&d->notify, "reloading configuration");
	rc = daemon_config_read(&d->opts, &fresh, &err);
	if (rc == 0) {
		char restart_keys[160], admin_group[sizeof(fresh.socket.admin_group)];

		if (daemon_config_socket_restart_keys(&fresh.socket, &d->cfg.socket, restart_keys, sizeof(restart_keys)))
			log_warning("reload: [socket] %s: taken only at start; the running values stay until "
				    "`systemctl restart headingd`", restart_keys);
		/* the config in force says what the server does: its start-up values */
		snprintf(admin_group, sizeof(admin_group), "%s", fresh.socket.admin_group);
		fresh.socket = d->cfg.socket;
		snprintf(fresh.socket.admin_group, sizeof(fresh.socket.admin_group), "%s", admin_group);
		/* the one setting that can still be refused; on failure the old policy stays */
		rc = socket_server_set_admin_group(d->server,
						   fresh.socket.admin_group[0] ? fresh.socket.admin_group : NULL, &err);
	}
	if (rc < 0) {
		log_error("reload refused, the old configuration stays in force: %s", err.text);
		daemon_status_note_error(&d->status, err.text);
		notify_ready(&d->notify, "running (reload refused)");
		return rc;
	}

	daemon_config_keep_sim_field(&fresh, &d->cfg);
	if (!daemon_config_sensor_equal(&fresh, &d->cfg)) {
		struct sensor_link replacement;

		if (sensor_link_init(&replacement, &fresh.sensor, &fresh.sim) == 0) {
			sensor_link_close(&d->sensor);
			d->sensor = replacement;
			/* a new link counts its recoveries from 0; the readings start afresh too */
			d->sensor_recoveries_seen = 0;
			heading_engine_sensor_restarted(&d->engine);
			log_info("reload: sensor settings changed; reopening %s", fresh.sensor.bus);
		}
	}
	if (!daemon_config_lcm_equal(&fresh.lcm, &d->cfg.lcm)) {
		lcm_publisher_close(&d->lcm);
		lcm_open(d, &fresh.lcm);
	}
	if (!daemon_config_motion_equal(&fresh, &d->cfg)) {
		daemon_motion_close(&d->motion);
		daemon_motion_open(&d->motion, &fresh.motion, fresh.lcm.url, clock_monotonic_s());
	}
	daemon_disruptor_lines_close(&d->disruptor_lines);
	/* saved under the old names, loaded under the new: lines may be renamed or reordered */
	daemon_disruptors_tick(&d->disruptor_models, &d->cfg, &d->engine, clock_monotonic_s(), true);
	frame_changed = memcmp(&fresh.engine.mount, &d->cfg.engine.mount, sizeof(fresh.engine.mount)) != 0;
	d->cfg = fresh;
	log_set_level(d->cfg.log_level);
	heading_engine_set_config(&d->engine, &d->cfg.engine);
	if (frame_changed) {
		/* what the engine learnt (gates, the hard-iron tracker) is in the old body frame; an
		 * unchanged calibration file below keeps it, so start it afresh here */
		struct calibration cal = d->engine.calibration;

		heading_engine_set_calibration(&d->engine, &cal);
	}
	sampling_reset(d);
	daemon_calibration_set_tracking(&d->calibration, &d->cfg.tracking);
	daemon_calibration_load(&d->calibration, d->cfg.calibration.file);
	daemon_disruptors_load(&d->disruptor_models, &d->cfg, &d->engine, note_of(d));
	daemon_reference_close(&d->reference);
	daemon_reference_update(&d->reference, &d->cfg.location, clock_monotonic_s());
	daemon_disruptor_lines_open(&d->disruptor_lines, &d->cfg);
	log_info("reloaded %s", d->cfg.source);
	notify_ready(&d->notify, "running (reloaded)");
	return 0;
}

int daemon_run(const struct daemon_options *opts)
{
	static struct daemon d; /* large (engine, config): not on the stack */
	struct error_info err;
	int status = 1;
	int rc;

	memset(&d, 0, sizeof(d));
	d.opts = *opts;
	if (!d.opts.config_path)
		d.opts.config_path = DAEMON_DEFAULT_CONFIG;
	d.signal_fd = d.timer_fd = d.watchdog_fd = -1;
	d.start_s = clock_monotonic_s();
	rate_limit_init(&d.noise_ceiling_log, 60.0);
	d.last_tick_s = d.start_s;
	notify_init(&d.notify);

	if (daemon_config_read(&d.opts, &d.cfg, &err) < 0) {
		log_error("%s", err.text);
		notify_status(&d.notify, err.text);
		return 1;
	}
	log_set_level(d.cfg.log_level);
	log_info("headingd %s starting with %s", HEADINGD_VERSION, d.cfg.source);
	if (daemon_open(&d, &err) < 0) {
		log_error("%s", err.text);
		notify_status(&d.notify, err.text);
		goto out;
	}
	notify_ready(&d.notify, "running");
	log_info("running: %s at %.0f Hz, socket %s, LCM %s channel %s", d.cfg.sensor.bus, d.cfg.sensor.rate_hz,
		 d.cfg.socket.path, d.cfg.lcm.url, d.cfg.lcm.channel);
	while (!d.loop.stop) {
		rc = event_loop_run_once(&d.loop, 1000);
		if (rc < 0) {
			log_error("event loop: %s", strerror(-rc));
			goto out;
		}
	}
	status = 0;
	notify_stopping(&d.notify, "stopping");
out:
	daemon_close(&d);
	log_info("stopped");
	return status;
}
