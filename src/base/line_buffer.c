/* line_buffer: bounded line assembly (see include/headingd/base/line_buffer.h). */
#include "headingd/base/line_buffer.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

int line_buffer_init(struct line_buffer *lb, size_t max_bytes)
{
	memset(lb, 0, sizeof(*lb));
	lb->data = malloc(max_bytes ? max_bytes : 1);
	if (!lb->data)
		return -ENOMEM;
	lb->max_bytes = max_bytes;
	return 0;
}

void line_buffer_free(struct line_buffer *lb)
{
	free(lb->data);
	memset(lb, 0, sizeof(*lb));
}

bool line_buffer_feed(struct line_buffer *lb, const char *data, size_t len, const struct line_buffer_sink *sink)
{
	while (len > 0) {
		const char *nl = memchr(data, '\n', len);
		size_t chunk = nl ? (size_t)(nl - data) : len;
		bool complete;

		if (!lb->discarding) {
			if (lb->len + chunk > lb->max_bytes) {
				lb->discarding = true;
				lb->len = 0;
				if (!sink->overflow(sink->user))
					return false;
			} else {
				memcpy(lb->data + lb->len, data, chunk);
				lb->len += chunk;
			}
		}
		if (!nl)
			return true;
		complete = !lb->discarding;
		data = nl + 1;
		len -= chunk + 1;
		/* Reset before the callback: it may free this buffer (its owner closed). */
		lb->discarding = false;
		if (complete) {
			size_t line_len = lb->len;

			lb->len = 0;
			if (!sink->line(sink->user, lb->data, line_len))
				return false;
		}
	}
	return true;
}

bool line_buffer_finish(struct line_buffer *lb, const struct line_buffer_sink *sink)
{
	size_t line_len = lb->len;
	bool pending = line_len > 0 && !lb->discarding;

	lb->len = 0;
	lb->discarding = false;
	return pending ? sink->line(sink->user, lb->data, line_len) : true;
}
