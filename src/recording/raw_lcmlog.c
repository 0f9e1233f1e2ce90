/* raw_lcmlog: raw samples from an LCM event log (include/headingd/recording/raw_lcmlog.h).
 *
 * liblcm does the reading (lcm_eventlog_read_next_event) and lcm-gen's code the decoding;
 * this file only keeps what the API does not: where each event starts, so that an event
 * liblcm gives up on can be told apart from the clean end of the file and reported by its
 * byte offset. One event is in memory at a time. */
#include "headingd/recording/raw_lcmlog.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <lcm/eventlog.h>

#include "headingd_raw_sample_t.h"

/* Every event in an LCM log starts with this word, big-endian (LCM's log file format). */
static const unsigned char lcmlog_sync_word[4] = { 0xED, 0xA1, 0xDA, 0x01 };

int raw_lcmlog_detect(const char *path)
{
	unsigned char head[4];
	FILE *f = fopen(path, "rb");

	if (!f)
		return -errno;
	size_t got = fread(head, 1, sizeof(head), f);
	fclose(f);
	return got == sizeof(head) && !memcmp(head, lcmlog_sync_word, sizeof(head));
}

/* The channels seen in the log, with their event counts, for the "no such channel" message. */
struct channel_tally {
	char *names[RAW_LCMLOG_MAX_CHANNELS];
	unsigned long events[RAW_LCMLOG_MAX_CHANNELS];
	size_t count;
	bool more;   /* channels beyond RAW_LCMLOG_MAX_CHANNELS were seen */
};

static void channel_tally_add(struct channel_tally *t, const char *name)
{
	for (size_t i = 0; i < t->count; i++)
		if (!strcmp(t->names[i], name)) {
			t->events[i]++;
			return;
		}
	if (t->count == RAW_LCMLOG_MAX_CHANNELS) {
		t->more = true;
		return;
	}
	t->names[t->count] = strdup(name);
	if (t->names[t->count])
		t->events[t->count++] = 1;
}

static void channel_tally_format(const struct channel_tally *t, char *buf, size_t size)
{
	size_t used = 0;

	buf[0] = '\0';
	if (t->count == 0) {
		snprintf(buf, size, "none: the log has no events");
		return;
	}
	for (size_t i = 0; i < t->count && used < size; i++)
		used += (size_t)snprintf(buf + used, size - used, "%s%s (%lu events)", i ? ", " : "",
					 t->names[i], t->events[i]);
	if (t->more && used < size)
		snprintf(buf + used, size - used, ", and more");
}

static void channel_tally_free(struct channel_tally *t)
{
	for (size_t i = 0; i < t->count; i++)
		free(t->names[i]);
	t->count = 0;
}

/* A raw_sample_t as a sample: NaN vectors are the publisher's "this sensor gave nothing". */
static void sample_from_message(const headingd_raw_sample_t *msg, struct sample *s)
{
	memset(s, 0, sizeof(*s));
	s->t_s = (double)msg->utime / 1e6;
	s->has_accel = true;
	s->has_mag = true;
	for (int i = 0; i < 3; i++) {
		s->accel_mps2[i] = msg->accel_mps2[i];
		s->mag_ut[i] = msg->mag_ut[i];
		s->accel_raw[i] = msg->accel_raw[i];
		s->mag_raw[i] = msg->mag_raw[i];
		s->has_accel = s->has_accel && isfinite(msg->accel_mps2[i]);
		s->has_mag = s->has_mag && isfinite(msg->mag_ut[i]);
	}
	s->has_temperature = isfinite(msg->temperature_c);
	s->temperature_c = s->has_temperature ? msg->temperature_c : 0.0;
	s->saturated = (unsigned)msg->saturated;
}

struct raw_lcmlog_reader {
	lcm_eventlog_t *log;
	char *path, *channel;
	long long size;               /* the file's, to tell a cut event from the end */
	unsigned long events;         /* complete events read, on any channel */
	size_t samples;               /* raw samples handed out or pending */
	bool pending;                 /* open read the first sample ahead */
	struct raw_lcmlog_sample first;
};

/* The next raw sample on the channel into *out: 1, 0 at the clean end, or a negative errno.
 * tally, when non-NULL, counts every event's channel (for open's "no such channel"). */
static int reader_read(struct raw_lcmlog_reader *r, struct raw_lcmlog_sample *out, struct channel_tally *tally,
		       struct error_info *err)
{
	for (;;) {
		/* liblcm returns NULL both at the end and on an event it cannot read whole: where the
		 * event began tells the two apart. */
		off_t start = ftello(r->log->f);
		lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(r->log);

		if (!ev) {
			if (start >= 0 && start < r->size)
				return error_info_set(err, -EINVAL,
						      "%s: the log ends inside an event at byte %lld (of %lld), "
						      "after %lu complete events and %zu raw samples on %s: "
						      "the file was cut short (lcm-logger stopped mid-write?); "
						      "truncate it to %lld bytes to use the events before",
						      r->path, (long long)start, r->size, r->events, r->samples,
						      r->channel, (long long)start);
			return 0;
		}
		r->events++;
		if (tally)
			channel_tally_add(tally, ev->channel);
		if (strcmp(ev->channel, r->channel) != 0) {
			lcm_eventlog_free_event(ev);
			continue;
		}
		headingd_raw_sample_t msg;
		if (headingd_raw_sample_t_decode(ev->data, 0, ev->datalen, &msg) < 0) {
			int rc = error_info_set(err, -EINVAL,
						"%s: event %lld at byte %lld on channel %s is not a headingd.raw_sample_t "
						"(another type, or an older raw_sample_t.lcm): pass the raw channel "
						"with --channel", r->path, (long long)ev->eventnum, (long long)start,
						r->channel);
			lcm_eventlog_free_event(ev);
			return rc;
		}
		sample_from_message(&msg, &out->sample);
		out->utime_us = msg.utime;
		out->event_us = ev->timestamp;
		r->samples++;
		headingd_raw_sample_t_decode_cleanup(&msg);
		lcm_eventlog_free_event(ev);
		return 1;
	}
}

int raw_lcmlog_reader_open(const char *path, const char *channel, struct raw_lcmlog_reader **out,
			   struct error_info *err)
{
	struct channel_tally tally = { .count = 0 };
	struct raw_lcmlog_reader *r = calloc(1, sizeof(*r));
	struct stat st;
	int rc;

	*out = NULL;
	error_info_clear(err);
	if (!r || !(r->path = strdup(path)) || !(r->channel = strdup(channel))) {
		rc = error_info_set(err, -ENOMEM, "out of memory opening %s", path);
		goto fail;
	}
	errno = 0;
	r->log = lcm_eventlog_create(path, "r");
	if (!r->log) {
		rc = errno ? -errno : -EIO;
		error_info_set(err, rc, "cannot open %s: %s; check the path and permissions", path, strerror(-rc));
		goto fail;
	}
	if (fstat(fileno(r->log->f), &st) != 0) {
		rc = error_info_set(err, -errno, "cannot stat %s: %s", path, strerror(errno));
		goto fail;
	}
	r->size = (long long)st.st_size;
	rc = reader_read(r, &r->first, &tally, err);
	if (rc == 0) {
		char list[ERROR_INFO_TEXT_MAX / 2];

		channel_tally_format(&tally, list, sizeof(list));
		rc = error_info_set(err, -ENOENT,
				    "%s has no events on channel %s; its channels: %s. Pass --channel NAME "
				    "(the daemon publishes raw samples only with [lcm] raw_channel set)",
				    path, channel, list);
	}
	if (rc < 0)
		goto fail;
	r->pending = true;
	channel_tally_free(&tally);
	*out = r;
	return 0;
fail:
	channel_tally_free(&tally);
	raw_lcmlog_reader_close(r);
	return rc;
}

int raw_lcmlog_reader_next(struct raw_lcmlog_reader *r, struct raw_lcmlog_sample *out, struct error_info *err)
{
	if (r->pending) {
		r->pending = false;
		*out = r->first;
		return 1;
	}
	return reader_read(r, out, NULL, err);
}

void raw_lcmlog_reader_close(struct raw_lcmlog_reader *r)
{
	if (!r)
		return;
	if (r->log)
		lcm_eventlog_destroy(r->log);
	free(r->path);
	free(r->channel);
	free(r);
}
