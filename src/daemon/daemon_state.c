/* daemon_state: opening, reloading and reporting the daemon's services (see daemon_state.h). */
#include "headingd/daemon/daemon_state.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/epoll.h>

#include "headingd/daemon/daemon_calibration.h"
#include "headingd/daemon/daemon_motion.h"
#include "headingd/geo/geomag.h"
#include "headingd/base/log.h"
#include "headingd/base/clock.h"

void daemon_state_note_error(struct daemon_state *d, const char *text)
{
	snprintf(d->last_error, sizeof(d->last_error), "%s", text);
}

void daemon_state_rate_add(struct daemon_state *d, double now_s)
{
	if (d->rate_window_start_s == 0.0)
		d->rate_window_start_s = now_s;
	d->rate_window_samples++;
	if (now_s - d->rate_window_start_s >= 2.0) {
		d->rate_measured_hz = (double)d->rate_window_samples / (now_s - d->rate_window_start_s);
		d->rate_window_start_s = now_s;
		d->rate_window_samples = 0;
	}
}

bool daemon_state_disruptor_active(const struct daemon_state *d)
{
	return d->disruptors && gpio_line_set_any_active(d->disruptors);
}

void daemon_state_update_status(struct daemon_state *d)
{
	char line[sizeof(d->status_line)];

	if (d->sensor.state != SENSOR_LINK_OK)
		snprintf(line, sizeof(line), "sensor %s: %s", sensor_link_state_name(d->sensor.state),
			 d->sensor.last_error.text[0] ? d->sensor.last_error.text : "opening");
	else if (!d->calibration.loaded)
		snprintf(line, sizeof(line), "%s ok, uncalibrated%s%s: run `headingd calibrate`",
			 sensor_link_part_name(&d->sensor), d->calibration.problem[0] ? " (" : "",
			 d->calibration.problem[0] ? "stored file refused)" : "");
	else if (d->recal.active)
		snprintf(line, sizeof(line), "calibrating: %.0f%% coverage",
			 100.0 * calib_session_coverage(&d->recal.session));
	else
		snprintf(line, sizeof(line), "%s ok, calibrated (%s)", sensor_link_part_name(&d->sensor),
			 d->calibration.method);
	if (!lcm_publisher_connected(&d->lcm)) {
		size_t used = strlen(line);

		snprintf(line + used, sizeof(line) - used, "; LCM retrying");
	}
	if (strcmp(line, d->status_line) != 0) {
		snprintf(d->status_line, sizeof(d->status_line), "%s", line);
		notify_status(&d->notify, line);
	}
}

/* --- socket callbacks --- */

/* {"gpio": {"sampling": "timer"|"drdy", "drdy": spec|null, "disruptors": [...]}}: how the
 * sensor is read and the state of each disruptor line, for `headingd status`. The object
 * lives until the next status request (socket_status.extra is borrowed). */
static const json_t *gpio_status(struct daemon_state *d)
{
	char spec[GPIO_LINE_SPEC_TEXT_MAX];
	json_t *gpio, *lines = json_array();

	json_decref(d->status_extra);
	for (size_t i = 0; i < d->cfg.disruptor_count; i++) {
		gpio_line_spec_format(&d->cfg.disruptors[i].line.spec, spec, sizeof(spec));
		json_array_append_new(lines, json_pack("{s:s,s:s,s:o,s:I}", "name", d->cfg.disruptors[i].name, "line",
						       spec, "active",
						       d->disruptors ? json_boolean(gpio_line_set_active(d->disruptors, i))
								     : json_null(),
						       "edges",
						       (json_int_t)(d->disruptors ? gpio_line_set_edges(d->disruptors, i) : 0)));
	}
	if (d->cfg.sensor.drdy.configured)
		gpio_line_spec_format(&d->cfg.sensor.drdy.spec, spec, sizeof(spec));
	gpio = json_pack("{s:s,s:o,s:o,s:b}", "sampling", d->drdy ? "drdy" : "timer", "drdy",
			 d->cfg.sensor.drdy.configured ? json_string(spec) : json_null(), "disruptors", lines,
			 "disruptor_active", daemon_state_disruptor_active(d));
	d->status_extra = json_pack("{s:o,s:o}", "gpio", gpio, "motion", daemon_motion_status(d));
	return d->status_extra;
}

static void on_status(void *user, struct socket_status *st)
{
	struct daemon_state *d = user;
	static char lcm_state[ERROR_INFO_TEXT_MAX + 48];

	st->part = sensor_link_part_name(&d->sensor);
	st->sensor_state = sensor_link_state_name(d->sensor.state);
	st->bus = d->cfg.sensor.bus;
	st->rate_configured_hz = d->cfg.sensor.rate_hz;
	st->rate_measured_hz = d->rate_measured_hz;
	st->calibrated = d->calibration.loaded;
	st->calibration_path = d->cfg.calibration.file;
	st->calibration_method = d->calibration.loaded ? d->calibration.method : NULL;
	st->calibration_time = d->calibration.loaded ? d->calibration.saved_at : NULL;
	st->calibration_residual_pct = d->calibration.loaded ? d->calibration.residual_pct : NAN;
	st->calibration_expected_error_deg = d->calibration.loaded ? d->calibration.expected_error_deg : NAN;
	st->calibration_has_accel = d->calibration.has_accel;
	st->counters = d->engine.counters;
	st->uptime_s = clock_monotonic_s() - d->start_s;
	st->has_heading = d->engine.have_good;
	st->last_heading_age_s = d->engine.have_good ? clock_monotonic_s() - d->engine.good_t_s : NAN;
	st->sensor_errors = d->sensor.failures;
	st->sensor_recoveries = d->sensor.recoveries;
	if (lcm_publisher_connected(&d->lcm))
		snprintf(lcm_state, sizeof(lcm_state), "ok");
	else
		snprintf(lcm_state, sizeof(lcm_state), "retrying: %s", d->lcm.reason);
	st->lcm_state = lcm_state;
	st->lcm_errors = d->lcm.counters.publish_errors + d->lcm.counters.connect_failures;
	st->last_error = d->last_error[0] ? d->last_error
					  : (d->sensor.last_error.text[0] ? d->sensor.last_error.text : NULL);
	st->extra = gpio_status(d);
}

static json_t *on_control(void *user, const struct socket_command *cmd, const struct socket_peer *peer)
{
	struct daemon_state *d = user;

	if (cmd->kind == SOCKET_CMD_RELOAD) {
		int rc = daemon_state_reload(d);

		if (rc < 0)
			return socket_protocol_build_error("reload", d->last_error);
		return json_pack("{s:s,s:s,s:s}", "class", "RELOAD", "result", "ok", "config", d->cfg.source);
	}
	if (cmd->kind == SOCKET_CMD_CALIBRATE)
		return daemon_calibration_command(d, cmd, peer);
	return socket_protocol_build_error(cmd->name, "this command is not handled by the daemon");
}

static void on_disconnected(void *user, uint64_t client_id)
{
	daemon_calibration_client_gone(user, client_id);
}

/* --- services --- */

static void on_disruptor_edge(void *ctx, int fd, uint32_t events)
{
	struct daemon_state *d = ctx;
	struct error_info err;
	int index = gpio_line_set_index_of_fd(d->disruptors, fd);

	(void)events;
	if (index >= 0 && gpio_line_set_service(d->disruptors, (size_t)index, &err) < 0)
		log_warning("disruptor line: %s", err.text);
}

static void disruptors_close(struct daemon_state *d)
{
	if (!d->disruptors)
		return;
	for (size_t i = 0; i < gpio_line_set_count(d->disruptors); i++)
		event_loop_remove(&d->loop, gpio_line_set_fd(d->disruptors, i));
	gpio_line_set_close(d->disruptors);
	d->disruptors = NULL;
}

/* Disruptor lines are optional hardware: a line that cannot be had is logged and the gate
 * simply never fires for it; it does not stop the daemon. */
static void disruptors_open(struct daemon_state *d)
{
	struct gpio_line_spec specs[GPIO_LINES_MAX];
	struct error_info err;
	size_t n = d->cfg.disruptor_count < GPIO_LINES_MAX ? d->cfg.disruptor_count : GPIO_LINES_MAX;

	if (n == 0)
		return;
	for (size_t i = 0; i < n; i++)
		specs[i] = d->cfg.disruptors[i].line.spec;
	if (gpio_line_set_open(&d->disruptors, specs, n, GPIO_LINE_EDGE_BOTH, "headingd-disruptor", &err) < 0) {
		log_error("disruptor lines: %s; the disruptor gate is off", err.text);
		daemon_state_note_error(d, err.text);
		d->disruptors = NULL;
		return;
	}
	for (size_t i = 0; i < n; i++)
		event_loop_add(&d->loop, gpio_line_set_fd(d->disruptors, i), EPOLLIN, on_disruptor_edge, d);
	gpio_line_set_refresh(d->disruptors, NULL);
}

static void lcm_config_from(const struct headingd_config *cfg, struct lcm_publisher_config *lc)
{
	lcm_publisher_config_defaults(lc);
	snprintf(lc->url, sizeof(lc->url), "%s", cfg->lcm.url);
	snprintf(lc->channel, sizeof(lc->channel), "%s", cfg->lcm.channel);
	snprintf(lc->raw_channel, sizeof(lc->raw_channel), "%s", cfg->lcm.raw_channel);
	lc->publish_raw = cfg->lcm.raw_channel[0] != '\0';
}

static int lcm_open(struct daemon_state *d)
{
	struct lcm_publisher_config lc;
	struct error_info err;

	lcm_config_from(&d->cfg, &lc);
	if (lcm_publisher_init(&d->lcm, &lc, clock_monotonic_s(), &err) < 0) {
		log_warning("LCM: %s (will retry)", err.text);
		daemon_state_note_error(d, err.text);
	}
	return 0;
}

int daemon_state_open(struct daemon_state *d, struct error_info *err)
{
	struct socket_server_config sc;
	struct socket_server_callbacks cb = {
		.user = d, .status = on_status, .control = on_control, .disconnected = on_disconnected,
	};
	int rc;

	rc = sensor_link_init(&d->sensor, &d->cfg.sensor, &d->cfg.sim);
	if (rc < 0)
		return error_info_set(err, rc, "cannot set up the sensor: %s", strerror(-rc));
	d->sensor_ready = true;
	heading_engine_init(&d->engine, &d->cfg.engine, NULL, NULL);
	daemon_calibration_load(d);

	socket_server_config_defaults(&sc);
	sc.path = d->cfg.socket.path;
	sc.mode = d->cfg.socket.mode;
	sc.group = d->cfg.socket.group;
	sc.admin_group = d->cfg.socket.admin_group[0] ? d->cfg.socket.admin_group : NULL;
	sc.max_clients = (unsigned)d->cfg.socket.max_clients;
	sc.max_line_bytes = (size_t)d->cfg.socket.max_line_bytes;
	d->server = socket_server_open(&sc, &cb, err);
	if (!d->server)
		return err ? err->code : -EIO;
	lcm_open(d);
	daemon_motion_open(d);
	disruptors_open(d);
	return 0;
}

void daemon_state_close(struct daemon_state *d)
{
	json_decref(d->status_extra);
	d->status_extra = NULL;
	daemon_calibration_free(d);
	disruptors_close(d);
	if (d->server)
		socket_server_close(d->server);
	d->server = NULL;
	daemon_motion_close(d);
	lcm_publisher_close(&d->lcm);
	if (d->sensor_ready)
		sensor_link_close(&d->sensor);
	d->sensor_ready = false;
}

static bool sensor_config_equal(const struct headingd_config *a, const struct headingd_config *b)
{
	return !memcmp(&a->sensor, &b->sensor, sizeof(a->sensor)) && !memcmp(&a->sim, &b->sim, sizeof(a->sim));
}

int daemon_state_reload(struct daemon_state *d)
{
	static struct headingd_config fresh; /* large; reload is not re-entrant */
	struct error_info err;
	bool motion_changed;
	int rc;

	notify_reloading(&d->notify, "reloading configuration");
	rc = daemon_state_config_load(d, &fresh, &err);
	if (rc < 0) {
		d->reloads_refused++;
		log_error("reload refused, the old configuration stays in force: %s", err.text);
		daemon_state_note_error(d, err.text);
		notify_ready(&d->notify, "running (reload refused)");
		return rc;
	}
	if (strcmp(fresh.socket.path, d->cfg.socket.path) != 0)
		log_warning("reload: [socket] path changes only at restart; keeping %s", d->cfg.socket.path);
	snprintf(fresh.socket.path, sizeof(fresh.socket.path), "%s", d->cfg.socket.path);
	if (socket_server_set_admin_group(d->server, fresh.socket.admin_group[0] ? fresh.socket.admin_group : NULL,
					  &err) < 0) {
		d->reloads_refused++;
		log_error("reload refused, the old configuration stays in force: %s", err.text);
		daemon_state_note_error(d, err.text);
		notify_ready(&d->notify, "running (reload refused)");
		return err.code;
	}
	if (!sensor_config_equal(&fresh, &d->cfg)) {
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
	/* the odometry listens on [lcm] url unless [motion] names its own */
	motion_changed = strcmp(fresh.motion.channel, d->cfg.motion.channel) ||
			 strcmp(fresh.motion.url, d->cfg.motion.url) ||
			 (!fresh.motion.url[0] && strcmp(fresh.lcm.url, d->cfg.lcm.url));
	if (strcmp(fresh.lcm.url, d->cfg.lcm.url) || strcmp(fresh.lcm.channel, d->cfg.lcm.channel) ||
	    strcmp(fresh.lcm.raw_channel, d->cfg.lcm.raw_channel)) {
		lcm_publisher_close(&d->lcm);
		d->cfg.lcm = fresh.lcm;
		lcm_open(d);
	}
	if (motion_changed) {
		daemon_motion_close(d);
		d->cfg.motion = fresh.motion;
		d->cfg.lcm = fresh.lcm;
		daemon_motion_open(d);
	}
	disruptors_close(d);
	d->cfg = fresh;
	log_set_level(d->cfg.log_level);
	heading_engine_set_config(&d->engine, &d->cfg.engine);
	daemon_state_timer_reset(d);
	daemon_calibration_load(d);
	daemon_state_reference_refresh(d);
	disruptors_open(d);
	d->reloads++;
	log_info("reloaded %s", d->cfg.source);
	notify_ready(&d->notify, "running (reloaded)");
	return 0;
}
