/* raw_lcmlog: raw samples from an LCM event log (include/headingd/recording/raw_lcmlog.h).
 *
 * liblcm does the reading (lcm_eventlog_read_next_event) and lcm-gen's code the decoding;
 * this file only keeps what the API does not: where each event starts, so that an event
 * liblcm gives up on can be told apart from the clean end of the file and reported by its
 * byte offset. */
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

void raw_lcmlog_times_free(struct raw_lcmlog_times *times)
{
	if (!times)
		return;
	free(times->utime_us);
	free(times->event_us);
	memset(times, 0, sizeof(*times));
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

/* Room for one more sample in out and times (geometric growth, capped). */
static int reserve(struct raw_recording *out, struct raw_lcmlog_times *times, size_t *capacity,
		   const char *path, struct error_info *err)
{
	if (out->count < *capacity)
		return 0;
	if (*capacity == RAW_LCMLOG_MAX_SAMPLES)
		return error_info_set(err, -EFBIG, "%s: more than %d raw samples; split the log (lcm-logger "
				      "--split-mb) or fit a part of it", path, RAW_LCMLOG_MAX_SAMPLES);
	size_t cap = *capacity ? *capacity * 2 : 1024;
	if (cap > RAW_LCMLOG_MAX_SAMPLES)
		cap = RAW_LCMLOG_MAX_SAMPLES;
	struct sample *s = realloc(out->samples, cap * sizeof(*s));
	if (s)
		out->samples = s;
	int64_t *u = s ? realloc(times->utime_us, cap * sizeof(*u)) : NULL;
	if (u)
		times->utime_us = u;
	int64_t *e = u ? realloc(times->event_us, cap * sizeof(*e)) : NULL;
	if (e)
		times->event_us = e;
	if (!e)
		return error_info_set(err, -ENOMEM, "%s: out of memory after %zu raw samples", path, out->count);
	*capacity = cap;
	return 0;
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

int raw_lcmlog_read_file(const char *path, const char *channel, struct raw_recording *out,
			 struct raw_lcmlog_times *times, struct error_info *err)
{
	struct raw_lcmlog_times local_times;
	struct channel_tally tally = { .count = 0 };
	struct stat st;
	size_t capacity = 0;
	unsigned long events = 0;
	int rc = 0;

	if (!times)
		times = &local_times;
	memset(out, 0, sizeof(*out));
	memset(times, 0, sizeof(*times));
	error_info_clear(err);
	lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
	if (!log) {
		rc = errno ? -errno : -EIO;
		return error_info_set(err, rc, "cannot open %s: %s; check the path and permissions", path,
				      strerror(-rc));
	}
	if (fstat(fileno(log->f), &st) != 0) {
		rc = error_info_set(err, -errno, "cannot stat %s: %s", path, strerror(errno));
		goto out;
	}
	for (;;) {
		/* liblcm returns NULL both at the end and on an event it cannot read whole: where the
		 * event began tells the two apart. */
		off_t start = ftello(log->f);
		lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log);

		if (!ev) {
			if (start >= 0 && start < st.st_size)
				rc = error_info_set(err, -EINVAL,
						    "%s: the log ends inside an event at byte %lld (of %lld), "
						    "after %lu complete events and %zu raw samples on %s: "
						    "the file was cut short (lcm-logger stopped mid-write?); "
						    "truncate it to %lld bytes to use the events before",
						    path, (long long)start, (long long)st.st_size, events,
						    out->count, channel, (long long)start);
			break;
		}
		events++;
		channel_tally_add(&tally, ev->channel);
		if (strcmp(ev->channel, channel) != 0) {
			lcm_eventlog_free_event(ev);
			continue;
		}
		headingd_raw_sample_t msg;
		if (headingd_raw_sample_t_decode(ev->data, 0, ev->datalen, &msg) < 0) {
			rc = error_info_set(err, -EINVAL,
					    "%s: event %lld at byte %lld on channel %s is not a headingd.raw_sample_t "
					    "(another type, or an older raw_sample_t.lcm): pass the raw channel "
					    "with --channel", path, (long long)ev->eventnum, (long long)start, channel);
			lcm_eventlog_free_event(ev);
			break;
		}
		rc = reserve(out, times, &capacity, path, err);
		if (rc == 0) {
			sample_from_message(&msg, &out->samples[out->count]);
			out->has_accel = out->has_accel || out->samples[out->count].has_accel;
			out->has_mag = out->has_mag || out->samples[out->count].has_mag;
			times->utime_us[out->count] = msg.utime;
			times->event_us[out->count] = ev->timestamp;
			out->count++;
			times->count = out->count;
		}
		headingd_raw_sample_t_decode_cleanup(&msg);
		lcm_eventlog_free_event(ev);
		if (rc < 0)
			break;
	}
	if (rc == 0 && out->count == 0) {
		char list[ERROR_INFO_TEXT_MAX / 2];

		channel_tally_format(&tally, list, sizeof(list));
		rc = error_info_set(err, -ENOENT,
				    "%s has no events on channel %s; its channels: %s. Pass --channel NAME "
				    "(the daemon publishes raw samples only with [lcm] raw_channel set)",
				    path, channel, list);
	}
	out->has_time = true;
out:
	channel_tally_free(&tally);
	lcm_eventlog_destroy(log);
	if (rc < 0) {
		raw_recording_free(out);
		raw_lcmlog_times_free(times);
	} else if (times == &local_times) {
		raw_lcmlog_times_free(times);
	}
	return rc;
}
