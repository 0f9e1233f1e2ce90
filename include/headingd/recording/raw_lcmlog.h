/* raw_lcmlog: raw samples from an LCM event log (what `lcm-logger` writes), for `fit` and
 * `replay`.
 *
 * The log is read with liblcm's own event-log API (lcm_eventlog_read_next_event); the events
 * on one channel are decoded as headingd.raw_sample_t (tools/bindings/lcm/raw_sample_t.lcm)
 * and every other channel is skipped. A sample's t_s is its utime in seconds (the daemon's
 * wall clock), so the gaps between samples are the daemon's; each sample also keeps its
 * utime and the log event's timestamp (when lcm-logger received it), for a replay that writes
 * a log of its own with the original times.
 *
 * Errors name the file and what to do: a log without events on the channel lists the
 * channels it has; an event on the channel that does not decode as raw_sample_t names its
 * event number; a log that ends inside an event (lcm-logger killed mid-write, a copy cut
 * short) is an error naming the byte offset where the incomplete event starts and how many
 * raw samples came before it. */
#ifndef HEADINGD_RAW_LCMLOG_H
#define HEADINGD_RAW_LCMLOG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"

/* Bounds: the same row cap as the CSV; channels listed in the "no such channel" message. */
#define RAW_LCMLOG_MAX_SAMPLES RAW_CSV_MAX_ROWS
#define RAW_LCMLOG_MAX_CHANNELS 32

/* Per sample of a recording read from a log (count entries, in log order). */
struct raw_lcmlog_times {
	int64_t *utime_us;      /* raw_sample_t.utime: microseconds since the Unix epoch */
	int64_t *event_us;      /* the log event's timestamp (receive time), microseconds */
	size_t count;
};

/* 1 when the file starts with an LCM event log's sync word (0xEDA1DA01, big-endian), 0 when
 * it does not (or is shorter than 4 bytes), a negative errno when it cannot be opened. */
int raw_lcmlog_detect(const char *path);

/* Read every headingd.raw_sample_t on channel from the log at path into out (has_time,
 * has_accel and has_mag set; no truth, no odometry) and, when times is non-NULL, their
 * utimes and event timestamps. Returns 0, or a negative errno with err naming the cause
 * (-ENOENT: no such channel in the log; -EINVAL: an undecodable or incomplete event;
 * -EFBIG: more than RAW_LCMLOG_MAX_SAMPLES samples). On error out and times are empty. */
int raw_lcmlog_read_file(const char *path, const char *channel, struct raw_recording *out,
			 struct raw_lcmlog_times *times, struct error_info *err);

void raw_lcmlog_times_free(struct raw_lcmlog_times *times);

#endif
