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
 * The log is read event by event (memory independent of its length).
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
#include "headingd/base/sample.h"

/* Channels listed in the "no such channel" message. */
#define RAW_LCMLOG_MAX_CHANNELS 32

/* One raw sample of a log: the sample (no truth, no odometry; has_accel/has_mag false where
 * the publisher sent NaN), its raw_sample_t.utime and the log event's timestamp. */
struct raw_lcmlog_sample {
	struct sample sample;
	int64_t utime_us;       /* raw_sample_t.utime: microseconds since the Unix epoch */
	int64_t event_us;       /* the log event's timestamp (receive time), microseconds */
};

/* Streaming: one event in memory at a time, whatever the log's length. */
struct raw_lcmlog_reader;

/* 1 when the file starts with an LCM event log's sync word (0xEDA1DA01, big-endian), 0 when
 * it does not (or is shorter than 4 bytes), a negative errno when it cannot be opened. */
int raw_lcmlog_detect(const char *path);

/* Open the log at path and read up to its first headingd.raw_sample_t on channel, so that a
 * log without one is refused here, before any sample is handed out. 0 with *out set, or a
 * negative errno with err naming the cause (-ENOENT: no event on the channel, its channels
 * listed; -EINVAL: an undecodable or incomplete event). */
int raw_lcmlog_reader_open(const char *path, const char *channel, struct raw_lcmlog_reader **out,
			   struct error_info *err);
/* The next raw sample: 1 with *out filled, 0 at the clean end of the log, or a negative errno
 * (-EINVAL: an event on the channel that is not a raw_sample_t, a log cut inside an event,
 * with its byte offset and the events before it). */
int raw_lcmlog_reader_next(struct raw_lcmlog_reader *r, struct raw_lcmlog_sample *out, struct error_info *err);
void raw_lcmlog_reader_close(struct raw_lcmlog_reader *r);

#endif
