/* lcm_heading_log: headings written into an LCM event log instead of onto the network, so a
 * replayed drive can be played back to the robot's code with `lcm-logplayer`.
 *
 * Each heading becomes one event on the given channel: a headingd.heading_t filled exactly as
 * the daemon publishes it (lcm_publisher_heading_fill), with the utime and the event
 * timestamp the caller gives (a replay passes the raw sample's utime and the original log
 * event's timestamp, so the played-back log keeps the drive's timing). Written with liblcm's
 * lcm_eventlog_write_event. */
#ifndef HEADINGD_LCM_HEADING_LOG_H
#define HEADINGD_LCM_HEADING_LOG_H

#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/engine/heading.h"

struct lcm_heading_log;

/* Create (or truncate) the log at path. NULL with err naming the cause. */
struct lcm_heading_log *lcm_heading_log_create(const char *path, const char *channel, struct error_info *err);

/* Append one heading. Returns 0 or -EIO (err: the disk is full or the file went away). */
int lcm_heading_log_write(struct lcm_heading_log *log, const struct heading_output *out, int64_t utime_us,
			  int64_t event_us, struct error_info *err);

/* Flush and close; returns 0 or -EIO when the last writes did not reach the file. NULL is a no-op. */
int lcm_heading_log_close(struct lcm_heading_log *log, struct error_info *err);

#endif
