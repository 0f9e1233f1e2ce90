/* daemon_sample: the per-sample path (see daemon_sample.h). */
#include "daemon_sample.h"

#include <errno.h>
#include <stdbool.h>
#include <stddef.h>
#include <unistd.h>

#include "headingd/base/clock.h"
#include "headingd/base/error_info.h"
#include "headingd/base/log.h"

#include "daemon_state.h"

static void publish(struct daemon *d, const struct heading_output *out, const struct sample *s,
		    const struct raw_truth *truth, bool has_truth, unsigned lines)
{
	int64_t utime = clock_realtime_us();

	socket_server_broadcast_heading(d->server, out, utime);
	lcm_publisher_publish_heading(&d->lcm, out, utime);
	if (s) {
		if (socket_server_wants_raw(d->server)) {
			/* the lines by name, for `headingd record`'s disruptor columns */
			const char *names[CONFIG_DISRUPTORS_MAX];

			for (size_t i = 0; i < d->cfg.disruptor_count; i++)
				names[i] = d->cfg.disruptors[i].name;
			socket_server_broadcast_raw(d->server, s, has_truth ? truth : NULL, names,
						    d->cfg.disruptor_count, lines);
		}
		lcm_publisher_publish_raw(&d->lcm, s, utime);
	}
}

/* One poll of the sensor and, when it has new data, one heading out. Called by the sample
 * timer, and by data-ready edges when a DRDY line is configured. */
void daemon_sample_process(struct daemon *d)
{
	struct heading_output out;
	struct raw_truth truth;
	struct sample s;
	bool has_truth;
	double now = clock_monotonic_s();
	unsigned lines;
	int rc;

	d->last_tick_s = now;
	if (daemon_reference_due(&d->reference, now))
		daemon_reference_update(&d->reference, &d->cfg.location, now);
	lcm_publisher_tick(&d->lcm, now);
	daemon_motion_tick(&d->motion, now);
	/* the simulator's truth only for a raw watcher (the RAW line's true_* members) */
	rc = sensor_link_poll(&d->sensor, now, &s, socket_server_wants_raw(d->server) ? &truth : NULL, &has_truth);
	if (rc == -EAGAIN) {
		/* No new data yet; once it is overdue (a brown-out reset the part and the link has
		 * not yet noticed), say so on the outputs rather than go silent. */
		if (sensor_link_data_overdue(&d->sensor, now)) {
			heading_engine_step_missing(&d->engine, now, &out);
			publish(d, &out, NULL, NULL, false, 0);
		}
		return;
	}
	if (rc < 0) {
		heading_engine_step_missing(&d->engine, now, &out);
		publish(d, &out, NULL, NULL, false, 0);
		daemon_state_status_line_update(d);
		return;
	}
	if (d->sensor.recoveries != d->sensor_recoveries_seen) {
		/* re-initialised: its earlier readings teach the engine nothing about these */
		d->sensor_recoveries_seen = d->sensor.recoveries;
		heading_engine_sensor_restarted(&d->engine);
	}
	daemon_status_rate_add(&d->status, now);
	lines = daemon_disruptor_lines_active(&d->disruptor_lines);
	heading_engine_step_lines(&d->engine, &s, lines, &out);
	if (d->engine.counters.noise_ceiling != d->noise_ceiling_seen) {
		unsigned long held;

		d->noise_ceiling_seen = d->engine.counters.noise_ceiling;
		if (rate_limit_allow(&d->noise_ceiling_log, now, &held))
			log_warning("gates: the noise learnt from the sensor asks for tolerances beyond [gates] "
				    "noise_max_factor (%g x the configured ones); they are held there (%lu samples so "
				    "far): a vibrating mount or a failing sensor, whose headings are noisy too",
				    d->cfg.engine.gates.noise_max_factor, d->noise_ceiling_seen);
	}
	daemon_disruptors_tick(&d->disruptor_models, &d->cfg, &d->engine, now, false);
	publish(d, &out, &s, &truth, has_truth, lines);
	daemon_calibration_offer(&d->calibration, &s, d->server, now);
	daemon_calibration_hard_iron_tick(&d->calibration, d->cfg.calibration.file, now);
	/* The STATUS line of a working sensor is refreshed by the watchdog tick (4 Hz), not
	 * formatted 100 times a second; failures above update it at once. */
}

/* --- when: the sample timer and the data-ready line --- */

/* More than one expiration means ticks passed while the loop was busy or the process was
 * stopped: they are counted, not caught up (the sensor's registers hold only the newest
 * reading; reading it again would publish the same sample twice). */
void daemon_sample_on_timer(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;
	uint64_t expirations;

	(void)events;
	if (read(fd, &expirations, sizeof(expirations)) != sizeof(expirations))
		return;
	if (expirations > 1)
		d->status.sample_ticks_missed += expirations - 1;
	daemon_sample_process(d);
}

void daemon_sample_on_drdy_edge(void *ctx, int fd, uint32_t events)
{
	struct daemon *d = ctx;
	struct error_info err;

	(void)fd;
	(void)events;
	if (gpio_line_set_service(d->drdy, 0, &err) < 0)
		log_warning("data-ready line: %s", err.text);
	daemon_sample_process(d);
}
