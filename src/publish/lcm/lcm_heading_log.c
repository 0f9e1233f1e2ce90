/* lcm_heading_log: heading_t events into an LCM event log (include/headingd/publish/lcm/lcm_heading_log.h). */
#include "headingd/publish/lcm/lcm_heading_log.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd_heading_t.h"

struct lcm_heading_log {
	lcm_eventlog_t *log;
	char *path;
	char *channel;
};

struct lcm_heading_log *lcm_heading_log_create(const char *path, const char *channel, struct error_info *err)
{
	struct lcm_heading_log *h = calloc(1, sizeof(*h));

	if (!h || !(h->path = strdup(path)) || !(h->channel = strdup(channel))) {
		error_info_set(err, -ENOMEM, "out of memory opening %s", path);
		goto fail;
	}
	errno = 0;
	h->log = lcm_eventlog_create(path, "w");
	if (!h->log) {
		int e = errno ? errno : EIO;

		error_info_set(err, -e, "cannot create %s: %s; check the directory exists and is writable", path,
			       strerror(e));
		goto fail;
	}
	return h;
fail:
	if (h) {
		free(h->path);
		free(h->channel);
		free(h);
	}
	return NULL;
}

int lcm_heading_log_write(struct lcm_heading_log *h, const struct heading_output *out, int64_t utime_us,
			  int64_t event_us, struct error_info *err)
{
	headingd_heading_t msg;
	uint8_t buf[256];

	lcm_publisher_heading_fill(&msg, out, utime_us);
	int size = headingd_heading_t_encoded_size(&msg);
	if (size < 0 || (size_t)size > sizeof(buf) || headingd_heading_t_encode(buf, 0, size, &msg) < 0)
		return error_info_set(err, -EINVAL, "cannot encode a heading_t (%d bytes)", size);
	lcm_eventlog_event_t ev = {
		.timestamp = event_us,
		.channellen = (int32_t)strlen(h->channel),
		.datalen = size,
		.channel = h->channel,
		.data = buf,
	};
	if (lcm_eventlog_write_event(h->log, &ev) != 0)
		return error_info_set(err, -EIO, "cannot write to %s: is the disk full?", h->path);
	return 0;
}

int lcm_heading_log_close(struct lcm_heading_log *h, struct error_info *err)
{
	int rc = 0;

	if (!h)
		return 0;
	/* lcm_eventlog_destroy closes without telling whether the buffered events reached the file. */
	if (fflush(h->log->f) != 0 || ferror(h->log->f))
		rc = error_info_set(err, -EIO, "cannot write to %s: is the disk full?", h->path);
	lcm_eventlog_destroy(h->log);
	free(h->path);
	free(h->channel);
	free(h);
	return rc;
}
