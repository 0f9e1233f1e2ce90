/* daemon_lcm_urls: check the configured LCM URLs (include/headingd/daemon/daemon_lcm_urls.h). */
#include "headingd/daemon/daemon_lcm_urls.h"

#include <errno.h>

#include "headingd/publish/lcm/lcm_url.h"

static int check_one(const char *source, const char *section, const char *url, int line, bool from_command_line,
		     struct error_info *err)
{
	char why[256];

	if (lcm_url_check(url, why, sizeof(why)) == 0)
		return 0;
	if (from_command_line)
		return error_info_set(err, -EINVAL, "--lcm-url %s: %s", url, why);
	if (line > 0)
		return error_info_set(err, -EINVAL, "%s:%d: [%s] url = %s: %s", source, line, section, url, why);
	return error_info_set(err, -EINVAL, "%s: [%s] url = %s: %s", source, section, url, why);
}

int daemon_lcm_urls_check(const struct headingd_config *cfg, bool from_command_line, struct error_info *err)
{
	int rc = check_one(cfg->source, "lcm", cfg->lcm.url, cfg->lcm.url_line, from_command_line, err);

	if (rc == 0 && cfg->motion.url[0])
		rc = check_one(cfg->source, "motion", cfg->motion.url, cfg->motion.url_line, false, err);
	return rc;
}
