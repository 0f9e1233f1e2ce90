/* daemon: the epoll loop of `headingd run` (see daemon.h). Everything here is wiring: the
 * heading itself comes from heading_engine, the sensor from sensor_link, the outputs from
 * socket_server and lcm_publisher. */
#include "headingd/daemon/daemon.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "headingd/config/config.h"
#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/daemon_motion.h"
#include "headingd/daemon/daemon_state.h"
#include "headingd/base/event_loop.h"
#include "headingd/geo/geomag.h"
#include "headingd/base/log.h"
#include "headingd/config/site_reference.h"
#include "headingd/base/clock.h"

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

/* Apply command-line overrides on top of a freshly loaded config. */
static void apply_overrides(const struct daemon_options *opts, struct headingd_config *cfg)
{
	if (opts->socket_path)
		snprintf(cfg->socket.path, sizeof(cfg->socket.path), "%s", opts->socket_path);
	if (opts->lcm_url)
		snprintf(cfg->lcm.url, sizeof(cfg->lcm.url), "%s", opts->lcm_url);
	if (opts->state_dir) {
		char name[sizeof(cfg->calibration.file)];
		const char *base = strrchr(cfg->calibration.file, '/');

		snprintf(name, sizeof(name), "%s", base ? base + 1 : cfg->calibration.file);
		snprintf(cfg->calibration.file, sizeof(cfg->calibration.file), "%s/%s", opts->state_dir, name);
	}
}

static int load_config(const struct daemon_options *opts, struct headingd_config *cfg, struct error_info *err)
{
	int rc = config_load_file(opts->config_path, cfg, err);

	if (rc < 0)
		return rc;
	apply_overrides(opts, cfg);
	return 0;
}

/* The geomagnetic reference at the site for today: declination, inclination, total field
 * and grid convergence. Recomputed daily (declination drifts ~0.1 deg/year). */
static void update_reference(struct daemon_state *d, double now_s)
{
	struct heading_reference ref;
	struct error_info err;
	const struct config_location *loc = &d->cfg.location;
	double year = geomag_decimal_year((double)clock_realtime_us() / 1e6);
	double lo, hi;

	d->reference_updated_s = now_s;
	if (loc->has_location && !d->geomag) {
		d->geomag = site_reference_open_model(loc, &err);
		if (!d->geomag) {
			log_error("magnetic model: %s; true and grid headings are unavailable", err.text);
			daemon_state_note_error(d, err.text);
		}
	}
	if (site_reference_compute(d->geomag, loc, year, &ref, &err) < 0) {
		if (d->geomag) {
			log_error("magnetic model: %s", err.text);
			daemon_state_note_error(d, err.text);
		}
		heading_engine_set_reference(&d->engine, &ref);
		return;
	}
	heading_engine_set_reference(&d->engine, &ref);
	if (!ref.has_location)
		return;
	if (ref.outside_model_validity) {
		geomag_validity_years(d->geomag, &lo, &hi);
		log_warning("magnetic model %s is valid for %.1f-%.1f, not %.1f: declination is flagged; "
			    "install a newer model (GEOGRAPHICLIB_MAGNETIC_PATH)",
			    geomag_model_name(d->geomag), lo, hi, year);
	}
	log_info("site %.5f, %.5f: declination %.2f deg, inclination %.2f deg, field %.1f uT, convergence %.2f deg",
		 loc->latitude_deg, loc->longitude_deg, ref.declination_deg, ref.inclination_deg,
		 ref.total_field_ut, ref.convergence_deg);
}

/* The simulator's Earth field follows the configured site unless [sim] sets one. */
static void sim_field_from_location(struct headingd_config *cfg)
{
	struct geomag_field field;
	struct geomag *model;

	if (!cfg->sensor.sim || cfg->sim_earth_field_set || !cfg->location.has_location)
		return;
	model = site_reference_open_model(&cfg->location, NULL);
	if (!model)
		return;
	if (geomag_field_at(model, cfg->location.latitude_deg, cfg->location.longitude_deg, cfg->location.height_m,
			    geomag_decimal_year((double)clock_realtime_us() / 1e6), &field, NULL) == 0) {
		cfg->sim.earth_field_ned_ut[0] = field.north_ut;
		cfg->sim.earth_field_ned_ut[1] = field.east_ut;
		cfg->sim.earth_field_ned_ut[2] = field.down_ut;
	}
	geomag_close(model);
}

static void publish(struct daemon_state *d, const struct heading_output *out, const struct sample *s,
		    const struct raw_truth *truth, bool has_truth)
{
	int64_t utime = clock_realtime_us();

	d->last = *out;
	d->have_last = true;
	d->last_utime_us = utime;
	socket_server_broadcast_heading(d->server, out, utime);
	lcm_publisher_publish_heading(&d->lcm, out, utime);
	if (s) {
		if (socket_server_wants_raw(d->server))
			socket_server_broadcast_raw(d->server, s, has_truth ? truth : NULL);
		lcm_publisher_publish_raw(&d->lcm, s, utime);
	}
}

/* One poll of the sensor and, when it has new data, one heading out. Called by the sample
 * timer, and by data-ready edges when a DRDY line is configured. */
static void process_sample(struct daemon_state *d)
{
	struct heading_output out;
	struct raw_truth truth;
	struct sample s;
	bool has_truth;
	double now = clock_monotonic_s();
	int rc;

	d->last_tick_s = now;
	d->ticks++;
	if (now - d->reference_updated_s > 86400.0)
		update_reference(d, now);
	lcm_publisher_tick(&d->lcm, now);
	daemon_motion_tick(d, now);
	rc = sensor_link_poll(&d->sensor, now, &s, &truth, &has_truth);
	if (rc == -EAGAIN) {
		/* No new data yet; after a full second without any, say so on the outputs. */
		if (d->sensor.last_sample_s > 0.0 && now - d->sensor.last_sample_s > 1.0) {
			heading_engine_step_missing(&d->engine, now, &out);
			publish(d, &out, NULL, NULL, false);
		}
		return;
	}
	if (rc < 0) {
		heading_engine_step_missing(&d->engine, now, &out);
		publish(d, &out, NULL, NULL, false);
		daemon_state_update_status(d);
		return;
	}
	if (d->sensor.recoveries != d->sensor_recoveries_seen) {
		/* re-initialised: its earlier readings teach the engine nothing about these */
		d->sensor_recoveries_seen = d->sensor.recoveries;
		heading_engine_sensor_restarted(&d->engine);
	}
	d->samples++;
	daemon_state_rate_add(d, now);
	heading_engine_step(&d->engine, &s, daemon_state_disruptor_active(d), &out);
	publish(d, &out, &s, &truth, has_truth);
	daemon_calibration_offer(d, &s);
	/* The STATUS line of a working sensor is refreshed by the watchdog tick (4 Hz), not
	 * formatted 100 times a second; failures above update it at once. */
}

static void on_sample_timer(void *ctx, int fd, uint32_t events)
{
	uint64_t expirations;

	(void)events;
	if (read(fd, &expirations, sizeof(expirations)) != sizeof(expirations))
		return;
	process_sample(ctx);
}

static void on_drdy_edge(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;
	struct error_info err;

	(void)fd;
	(void)events;
	if (gpio_line_set_service(d->drdy, 0, &err) < 0)
		log_warning("data-ready line: %s", err.text);
	process_sample(d);
}

static void drdy_close(struct daemon_state *d)
{
	if (!d->drdy)
		return;
	event_loop_remove(&d->loop, gpio_line_set_fd(d->drdy, 0));
	gpio_line_set_close(d->drdy);
	d->drdy = NULL;
}

/* With a data-ready line the sensor is read on its rising edges, and the timer only keeps
 * house (retries, LCM, "no data" detection) at DRDY_HOUSEKEEPING_HZ, polling too, so that a
 * line that stops toggling degrades to slow polling instead of silence. */
#define DRDY_HOUSEKEEPING_HZ 5.0

static void drdy_open(struct daemon_state *d)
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
		daemon_state_note_error(d, err.text);
		d->drdy = NULL;
		return;
	}
	if (event_loop_add(&d->loop, gpio_line_set_fd(d->drdy, 0), EPOLLIN, on_drdy_edge, d) < 0) {
		log_error("data-ready line %s: cannot watch its events; polling on the timer instead", name);
		gpio_line_set_close(d->drdy);
		d->drdy = NULL;
		return;
	}
	log_info("reading the sensor on rising edges of %s", name);
	/* Read once now that edges are armed: if the line was already high (a sample nobody
	 * read), reading clears it, and the next conversion makes the edge we wait for. */
	process_sample(d);
}

static void on_signal(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;
	struct signalfd_siginfo info;

	(void)events;
	while (read(fd, &info, sizeof(info)) == sizeof(info)) {
		if (info.ssi_signo == SIGHUP) {
			daemon_state_reload(d);
		} else {
			log_info("signal %d: stopping", (int)info.ssi_signo);
			event_loop_request_stop(&d->loop);
		}
	}
}

static void on_watchdog(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;
	uint64_t expirations;
	double now = clock_monotonic_s();
	/* Healthy = the sample timer is being served. A missing sensor does not make the
	 * daemon unhealthy: a restart would not fix the wiring, and the status says why. */
	bool healthy = now - d->last_tick_s < 1.0 + 2.0 / d->cfg.sensor.rate_hz;

	(void)events;
	if (read(fd, &expirations, sizeof(expirations)) < 0)
		return;
	daemon_state_update_status(d);
	notify_watchdog(&d->notify, healthy, (uint64_t)(now * 1e6));
	if (d->opts.run_seconds > 0.0 && now - d->start_s >= d->opts.run_seconds)
		event_loop_request_stop(&d->loop);
}

static void on_socket(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;

	(void)fd;
	(void)events;
	socket_server_dispatch(d->server);
}

static int setup_fds(struct daemon_state *d, struct error_info *err)
{
	sigset_t mask;
	double watchdog_period_s = 0.25;
	uint64_t wd_us;
	int rc;

	sigemptyset(&mask);
	sigaddset(&mask, SIGHUP);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigprocmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	d->signal_fd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
	d->timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	d->watchdog_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (d->signal_fd < 0 || d->timer_fd < 0 || d->watchdog_fd < 0)
		return error_info_set(err, -errno, "cannot create timer/signal fds: %s", strerror(errno));
	rc = daemon_state_timer_reset(d);
	wd_us = notify_watchdog_interval_us(&d->notify);
	if (wd_us > 0 && (double)wd_us / 1e6 < watchdog_period_s)
		watchdog_period_s = (double)wd_us / 1e6;
	if (rc == 0)
		rc = timer_set_period(d->watchdog_fd, watchdog_period_s);
	if (rc == 0)
		rc = event_loop_add(&d->loop, d->signal_fd, EPOLLIN, on_signal, d);
	if (rc == 0)
		rc = event_loop_add(&d->loop, d->timer_fd, EPOLLIN, on_sample_timer, d);
	if (rc == 0)
		rc = event_loop_add(&d->loop, d->watchdog_fd, EPOLLIN, on_watchdog, d);
	if (rc == 0)
		rc = event_loop_add(&d->loop, socket_server_fd(d->server), EPOLLIN, on_socket, d);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the event loop: %s", strerror(-rc));
	return 0;
}

int daemon_state_timer_reset(struct daemon_state *d)
{
	drdy_close(d);
	drdy_open(d);
	return timer_set_period(d->timer_fd, 1.0 / (d->drdy ? DRDY_HOUSEKEEPING_HZ : d->cfg.sensor.rate_hz));
}

int daemon_state_config_load(struct daemon_state *d, struct headingd_config *cfg, struct error_info *err)
{
	int rc = load_config(&d->opts, cfg, err);

	if (rc == 0)
		sim_field_from_location(cfg);
	return rc;
}

void daemon_state_reference_refresh(struct daemon_state *d)
{
	if (d->geomag) {
		geomag_close(d->geomag);
		d->geomag = NULL;
	}
	update_reference(d, clock_monotonic_s());
}

int daemon_run(const struct daemon_options *opts)
{
	static struct daemon_state d; /* large (engine, config): not on the stack */
	struct error_info err;
	int status = 1;

	memset(&d, 0, sizeof(d));
	d.opts = *opts;
	if (!d.opts.config_path)
		d.opts.config_path = DAEMON_DEFAULT_CONFIG;
	d.signal_fd = d.timer_fd = d.watchdog_fd = -1;
	d.start_s = clock_monotonic_s();
	d.last_tick_s = d.start_s;
	notify_init(&d.notify);

	if (daemon_state_config_load(&d, &d.cfg, &err) < 0) {
		log_error("%s", err.text);
		notify_status(&d.notify, err.text);
		return 1;
	}
	log_set_level(d.cfg.log_level);
	log_info("headingd %s starting with %s", HEADINGD_VERSION, d.cfg.source);
	if (event_loop_init(&d.loop) < 0) {
		log_error("cannot create the event loop: %s", strerror(errno));
		return 1;
	}
	if (daemon_state_open(&d, &err) < 0 || setup_fds(&d, &err) < 0) {
		log_error("%s", err.text);
		notify_status(&d.notify, err.text);
		goto out;
	}
	update_reference(&d, d.start_s);
	notify_ready(&d.notify, "running");
	log_info("running: %s at %.0f Hz, socket %s, LCM %s channel %s", d.cfg.sensor.bus, d.cfg.sensor.rate_hz,
		 d.cfg.socket.path, d.cfg.lcm.url, d.cfg.lcm.channel);
	while (!d.loop.stop) {
		if (event_loop_run_once(&d.loop, 1000) < 0) {
			log_error("event loop: %s", strerror(errno));
			goto out;
		}
	}
	status = 0;
	notify_stopping(&d.notify, "stopping");
out:
	drdy_close(&d);
	daemon_state_close(&d);
	if (d.geomag)
		geomag_close(d.geomag);
	if (d.signal_fd >= 0)
		close(d.signal_fd);
	if (d.timer_fd >= 0)
		close(d.timer_fd);
	if (d.watchdog_fd >= 0)
		close(d.watchdog_fd);
	event_loop_close(&d.loop);
	log_info("stopped");
	return status;
}
