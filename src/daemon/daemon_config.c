/* daemon_config: the daemon's configuration as read and as compared (daemon_config.h). */
#include "headingd/daemon/daemon_config.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "headingd/base/clock.h"
#include "headingd/config/site_reference.h"
#include "headingd/daemon/daemon_lcm_urls.h"
#include "headingd/geo/geomag.h"

/* Apply command-line overrides on top of a freshly loaded config. A path that does not fit
 * is refused as the config loader refuses one, naming the limit: cut short, it would bind
 * or write somewhere else. */
static int apply_overrides(const struct daemon_options *opts, struct headingd_config *cfg, struct error_info *err)
{
	if (opts->socket_path) {
		if (strlen(opts->socket_path) >= sizeof(cfg->socket.path))
			return error_info_set(err, -ENAMETOOLONG, "--socket %s: longer than %zu characters (the most "
					      "a Unix socket path holds); use a shorter path", opts->socket_path,
					      sizeof(cfg->socket.path) - 1);
		snprintf(cfg->socket.path, sizeof(cfg->socket.path), "%s", opts->socket_path);
	}
	if (opts->lcm_url)
		snprintf(cfg->lcm.url, sizeof(cfg->lcm.url), "%s", opts->lcm_url);
	if (opts->state_dir) {
		char name[sizeof(cfg->calibration.file)];
		const char *base = strrchr(cfg->calibration.file, '/');
		int n;

		snprintf(name, sizeof(name), "%s", base ? base + 1 : cfg->calibration.file);
		n = snprintf(cfg->calibration.file, sizeof(cfg->calibration.file), "%s/%s", opts->state_dir, name);
		if (n < 0 || (size_t)n >= sizeof(cfg->calibration.file))
			return error_info_set(err, -ENAMETOOLONG, "--state-dir: %s in it would be longer than %zu "
					      "characters (the most [calibration] file holds); use a shorter directory "
					      "than %s", name, sizeof(cfg->calibration.file) - 1, opts->state_dir);
	}
	return 0;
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

/* The config file with the command line on top, ready to use (at start-up and on reload). */
int daemon_config_read(const struct daemon_options *opts, struct headingd_config *cfg, struct error_info *err)
{
	int rc = config_load_file(opts->config_path, cfg, err);

	if (rc < 0)
		return rc;
	rc = apply_overrides(opts, cfg, err);
	if (rc < 0)
		return rc;
	/* before anything opens them: an LCM URL can name a file to write (file://) */
	rc = daemon_lcm_urls_check(cfg, opts->lcm_url != NULL, err);
	if (rc < 0)
		return rc;
	sim_field_from_location(cfg);
	return 0;
}

static bool location_equal(const struct config_location *a, const struct config_location *b)
{
	return a->has_location == b->has_location && a->latitude_deg == b->latitude_deg &&
	       a->longitude_deg == b->longitude_deg && a->height_m == b->height_m && !strcmp(a->model, b->model) &&
	       !strcmp(a->model_dir, b->model_dir);
}

/* The simulator's field follows the site through the WMM at today's date: at the same site
 * the model's drift since the last load is not a change of settings (it reopened the
 * simulated sensor on every SIGHUP). */
void daemon_config_keep_sim_field(struct headingd_config *fresh, const struct headingd_config *old)
{
	if (fresh->sensor.sim && !fresh->sim_earth_field_set && !old->sim_earth_field_set &&
	    location_equal(&fresh->location, &old->location))
		memcpy(fresh->sim.earth_field_ned_ut, old->sim.earth_field_ned_ut, sizeof(fresh->sim.earth_field_ned_ut));
}

bool daemon_config_sensor_equal(const struct headingd_config *a, const struct headingd_config *b)
{
	return !memcmp(&a->sensor, &b->sensor, sizeof(a->sensor)) && !memcmp(&a->sim, &b->sim, sizeof(a->sim));
}

bool daemon_config_lcm_equal(const struct config_lcm *a, const struct config_lcm *b)
{
	return !strcmp(a->url, b->url) && !strcmp(a->channel, b->channel) && !strcmp(a->raw_channel, b->raw_channel);
}

size_t daemon_config_socket_restart_keys(const struct config_socket *fresh, const struct config_socket *old,
					 char *names, size_t size)
{
	const struct {
		const char *key;
		bool changed;
	} keys[] = {
		{ "path", strcmp(fresh->path, old->path) != 0 },
		{ "group", strcmp(fresh->group, old->group) != 0 },
		{ "mode", fresh->mode != old->mode },
		{ "max_clients", fresh->max_clients != old->max_clients },
		{ "max_line_bytes", fresh->max_line_bytes != old->max_line_bytes },
		{ "idle_timeout_s", fresh->idle_timeout_s != old->idle_timeout_s },
		{ "max_clients_per_uid", fresh->max_clients_per_uid != old->max_clients_per_uid },
		{ "reserved_clients", fresh->reserved_clients != old->reserved_clients },
	};
	size_t count = 0, used = 0;

	if (size > 0)
		names[0] = '\0';
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
		if (!keys[i].changed)
			continue;
		if (used < size) {
			int n = snprintf(names + used, size - used, "%s%s", count ? ", " : "", keys[i].key);

			used += n > 0 ? (size_t)n : 0;
		}
		count++;
	}
	return count;
}

/* The odometry listens on [lcm] url unless [motion] names its own. */
bool daemon_config_motion_equal(const struct headingd_config *a, const struct headingd_config *b)
{
	return !strcmp(a->motion.channel, b->motion.channel) && !strcmp(a->motion.url, b->motion.url) &&
	       (a->motion.url[0] || !strcmp(a->lcm.url, b->lcm.url));
}
