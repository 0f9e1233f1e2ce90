/* daemon_config: the configuration `headingd run` works with: the file with the command line
 * on top, checked and completed before anything opens what it names, and which of its parts
 * changed between two of them (a reload reopens only those services). */
#ifndef HEADINGD_DAEMON_CONFIG_H
#define HEADINGD_DAEMON_CONFIG_H

#include <stdbool.h>

#include "headingd/base/error_info.h"
#include "headingd/config/config.h"

/* Command-line overrides of the config (for the quick start and tests). */
struct daemon_options {
	const char *config_path;     /* default /etc/headingd/headingd.conf */
	const char *socket_path;     /* overrides [socket] path */
	const char *state_dir;       /* overrides the directory of [calibration] file */
	const char *lcm_url;         /* overrides [lcm] url */
	double run_seconds;          /* stop by itself after this long (0 = run until signalled) */
};

/* Load opts->config_path, apply --socket, --lcm-url and --state-dir (a path that would not fit
 * is refused, naming the limit), check every LCM URL, and give the simulator the site's field
 * unless [sim] sets one. At start-up and on reload. Returns 0 or the error. */
int daemon_config_read(const struct daemon_options *opts, struct headingd_config *cfg, struct error_info *err);

/* At an unchanged site, keep old's simulated field in fresh: the magnetic model's drift since
 * the last load is not a change of settings. */
void daemon_config_keep_sim_field(struct headingd_config *fresh, const struct headingd_config *old);

/* Whether the settings of the sensor (and simulator), the LCM publisher and the odometry
 * receiver are the same in a and b. */
bool daemon_config_sensor_equal(const struct headingd_config *a, const struct headingd_config *b);
bool daemon_config_lcm_equal(const struct config_lcm *a, const struct config_lcm *b);
bool daemon_config_motion_equal(const struct headingd_config *a, const struct headingd_config *b);

/* The [socket] keys that differ between fresh and old among those the running server takes
 * only when it starts (all but admin_group: the listening socket and the client table are
 * made once), as "path, max_clients" into names; returns how many differ. Pure. */
size_t daemon_config_socket_restart_keys(const struct config_socket *fresh, const struct config_socket *old,
					 char *names, size_t size);

#endif
