/* daemon_lcm_urls: the LCM URLs a configuration names ([lcm] url, [motion] url, --lcm-url),
 * checked with publish's lcm_url_check before anything opens them, at start-up and on
 * every reload.
 *
 * Why here and not in config: the URL rules belong to the LCM module (publish/lcm), and the
 * config layer may use only engine, sensor, sim, geo and base (tests/unit/test_layers.py).
 * So the config records the line each url came from (config_lcm.url_line) and the daemon,
 * which sees both layers, checks right after loading, keeping the file:line in the message. */
#ifndef HEADINGD_DAEMON_LCM_URLS_H
#define HEADINGD_DAEMON_LCM_URLS_H

#include "headingd/base/error_info.h"
#include "headingd/config/config_settings.h"

/* 0, or -EINVAL with err = "FILE:LINE: [lcm] url = X: why" (or "--lcm-url X: why" when
 * from_command_line: the command line replaced the file's [lcm] url). */
int daemon_lcm_urls_check(const struct headingd_config *cfg, bool from_command_line, struct error_info *err);

#endif
