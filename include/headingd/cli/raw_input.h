/* raw_input: the recording `fit` and `replay` take as --input: an LCM event log (told by its
 * content, the log's sync word, not by its name) or else a raw CSV.
 *
 * From a log the raw samples are the headingd.raw_sample_t events on one channel: --channel
 * when given, else the configuration's [lcm] raw_channel (--config), else the daemon's
 * default raw channel name HEADING_RAW. */
#ifndef HEADINGD_CLI_RAW_INPUT_H
#define HEADINGD_CLI_RAW_INPUT_H

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"
#include "headingd/recording/raw_lcmlog.h"

/* Read path into rec. channel: --channel or NULL; config_path: --config or NULL (its [lcm]
 * raw_channel is the default channel). times, when non-NULL, gets each sample's utime and log
 * event timestamp from a log, and stays empty (count 0) for a CSV. Returns 0 or a negative
 * errno with err saying why; on error rec and times are empty. */
int raw_input_read(const char *path, const char *channel, const char *config_path, struct raw_recording *rec,
		   struct raw_lcmlog_times *times, struct error_info *err);

#endif
