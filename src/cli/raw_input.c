/* raw_input: --input of `fit` and `replay`, a raw CSV or an LCM log (include/headingd/cli/raw_input.h). */
#include "headingd/cli/raw_input.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/config/config.h"
#include "headingd/publish/lcm/lcm_publisher.h"

/* --channel, else [lcm] raw_channel of --config, else the daemon's default raw channel. */
static int channel_choose(const char *channel, const char *config_path, char *out, size_t size,
			  struct error_info *err)
{
	if (channel) {
		snprintf(out, size, "%s", channel);
		return 0;
	}
	snprintf(out, size, "%s", LCM_PUBLISHER_DEFAULT_RAW_CHANNEL);
	if (!config_path)
		return 0;
	struct headingd_config *cfg = malloc(sizeof(*cfg));
	if (!cfg)
		return error_info_set(err, -ENOMEM, "out of memory reading %s", config_path);
	int rc = config_load_file(config_path, cfg, err);
	if (rc == 0 && cfg->lcm.raw_channel[0])
		snprintf(out, size, "%s", cfg->lcm.raw_channel);
	free(cfg);
	return rc;
}

int raw_input_read(const char *path, const char *channel, const char *config_path, struct raw_recording *rec,
		   struct raw_lcmlog_times *times, struct error_info *err)
{
	char chosen[CONFIG_NAME_MAX];

	if (times)
		memset(times, 0, sizeof(*times));
	int rc = raw_lcmlog_detect(path);
	if (rc <= 0)   /* not a log, or unopenable: the CSV reader names the problem */
		return raw_csv_read_file(path, rec, err);
	memset(rec, 0, sizeof(*rec));
	rc = channel_choose(channel, config_path, chosen, sizeof(chosen), err);
	if (rc < 0)
		return rc;
	return raw_lcmlog_read_file(path, chosen, rec, times, err);
}
