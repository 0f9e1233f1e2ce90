/* daemon_status: the daemon's reports about itself (see daemon_status.h). */
#include "headingd/daemon/daemon_status.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/vec3.h"
#include "headingd/daemon/daemon_disruptors.h"

#define RATE_WINDOW_S 2.0

void daemon_status_note_error(struct daemon_status *st, const char *text)
{
	snprintf(st->last_error, sizeof(st->last_error), "%s", text);
}

void daemon_status_rate_add(struct daemon_status *st, double now_s)
{
	if (st->rate_window_start_s == 0.0)
		st->rate_window_start_s = now_s;
	st->rate_window_samples++;
	if (now_s - st->rate_window_start_s >= RATE_WINDOW_S) {
		st->rate_measured_hz = (double)st->rate_window_samples / (now_s - st->rate_window_start_s);
		st->rate_window_start_s = now_s;
		st->rate_window_samples = 0;
	}
}

void daemon_status_line_format(const struct daemon_status_sources *src, char *line, size_t size)
{
	const struct sensor_link *sensor = src->sensor;
	const struct daemon_calibration *c = src->calibration;

	if (sensor->state != SENSOR_LINK_OK)
		snprintf(line, size, "sensor %s: %s", sensor_link_state_name(sensor->state),
			 sensor->last_error.text[0] ? sensor->last_error.text : "opening");
	else if (!c->info.loaded)
		snprintf(line, size, "%s ok, uncalibrated%s%s: run `headingd calibrate`", sensor_link_part_name(sensor),
			 c->info.problem[0] ? " (" : "", c->info.problem[0] ? "stored file refused)" : "");
	else if (c->recal.active && c->recal.fitting)
		snprintf(line, size, "calibrating: fitting %zu samples", c->recal.session.count);
	else if (c->recal.active)
		snprintf(line, size, "calibrating: %.0f%% coverage", 100.0 * calib_session_coverage(&c->recal.session));
	else
		snprintf(line, size, "%s ok, calibrated (%s)", sensor_link_part_name(sensor), c->info.method);
	if (!lcm_publisher_connected(src->lcm)) {
		size_t used = strlen(line);

		snprintf(line + used, size - used, "; LCM retrying");
	}
}

void daemon_status_line_update(struct daemon_status *st, const struct daemon_status_sources *src,
			       struct notify *notify)
{
	char line[sizeof(st->line)];

	daemon_status_line_format(src, line, sizeof(line));
	if (strcmp(line, st->line) != 0) {
		snprintf(st->line, sizeof(st->line), "%s", line);
		notify_status(notify, line);
	}
}

/* {"sampling": "timer"|"drdy", "drdy": spec|null, "disruptors": [...], "disruptor_active"}:
 * how the sensor is read and the state of each disruptor line (with its learnt field,
 * daemon_disruptors_status), for `headingd status`. */
static json_t *gpio_status(const struct daemon_status_sources *src)
{
	const struct headingd_config *cfg = src->cfg;
	const struct gpio_line_set *lines_open = src->disruptors;
	char spec[GPIO_LINE_SPEC_TEXT_MAX];
	json_t *lines = json_array();

	for (size_t i = 0; i < cfg->disruptor_count; i++) {
		gpio_line_spec_format(&cfg->disruptors[i].line.spec, spec, sizeof(spec));
		json_array_append_new(lines, json_pack("{s:s,s:s,s:o,s:I,s:o}", "name", cfg->disruptors[i].name, "line",
						       spec, "active",
						       lines_open ? json_boolean(gpio_line_set_active(lines_open, i))
								  : json_null(),
						       "edges",
						       (json_int_t)(lines_open ? gpio_line_set_edges(lines_open, i) : 0),
						       "model", daemon_disruptors_status(src->engine, cfg, i)));
	}
	if (cfg->sensor.drdy.configured)
		gpio_line_spec_format(&cfg->sensor.drdy.spec, spec, sizeof(spec));
	return json_pack("{s:s,s:o,s:o,s:b}", "sampling", src->sampling_on_drdy ? "drdy" : "timer", "drdy",
			 cfg->sensor.drdy.configured ? json_string(spec) : json_null(), "disruptors", lines,
			 "disruptor_active", gpio_line_set_any_active(lines_open));
}

json_t *daemon_status_step_hold(const struct heading_engine *engine)
{
	const struct gate_step *g = &engine->step;

	if (g->state != GATE_STEP_EPISODE)
		return json_pack("{s:b,s:n,s:n}", "holding", false, "for_s", "step_ut");
	return json_pack("{s:b,s:f,s:f}", "holding", true, "for_s", g->last_t_s - g->since_s, "step_ut",
			 vec3_norm(g->step_ut));
}

void daemon_status_report(struct daemon_status *st, const struct daemon_status_sources *src, double now_s,
			  struct socket_status *out)
{
	const struct sensor_link *sensor = src->sensor;
	const struct daemon_calibration_info *cal = &src->calibration->info;
	const struct heading_engine *engine = src->engine;

	out->part = sensor_link_part_name(sensor);
	out->sensor_state = sensor_link_state_name(sensor->state);
	out->bus = src->cfg->sensor.bus;
	out->rate_configured_hz = src->cfg->sensor.rate_hz;
	out->rate_measured_hz = st->rate_measured_hz;
	out->calibrated = cal->loaded;
	out->calibration_path = src->cfg->calibration.file;
	out->calibration_method = cal->loaded ? cal->method : NULL;
	out->calibration_time = cal->loaded ? cal->saved_at : NULL;
	out->calibration_residual_pct = cal->loaded ? cal->residual_pct : NAN;
	out->calibration_expected_error_deg = cal->loaded ? cal->expected_error_deg : NAN;
	out->calibration_has_accel = cal->has_accel;
	out->counters = engine->counters;
	out->uptime_s = now_s - src->start_s;
	out->has_heading = engine->have_good;
	out->last_heading_age_s = engine->have_good ? now_s - engine->good_t_s : NAN;
	out->sensor_errors = sensor->failures;
	out->sensor_recoveries = sensor->recoveries;
	if (lcm_publisher_connected(src->lcm))
		snprintf(st->lcm_state, sizeof(st->lcm_state), "ok");
	else
		snprintf(st->lcm_state, sizeof(st->lcm_state), "retrying: %s", src->lcm->reason);
	out->lcm_state = st->lcm_state;
	out->lcm_errors = src->lcm->counters.publish_errors + src->lcm->counters.connect_failures;
	out->last_error = st->last_error[0] ? st->last_error : (sensor->last_error.text[0] ? sensor->last_error.text : NULL);
	json_decref(st->extra);
	st->extra = json_pack("{s:o,s:o,s:I,s:I,s:o,s:o}", "gpio", gpio_status(src), "motion",
			      daemon_motion_status(src->motion, engine->counters.motion_corrected, now_s),
			      "calibration_files_refused", (json_int_t)src->calibration->files_refused,
			      "sample_ticks_missed", (json_int_t)st->sample_ticks_missed, "hard_iron",
			      daemon_calibration_hard_iron_status(src->calibration), "step_hold",
			      daemon_status_step_hold(engine));
	out->extra = st->extra;
}

void daemon_status_free(struct daemon_status *st)
{
	json_decref(st->extra);
	st->extra = NULL;
}
