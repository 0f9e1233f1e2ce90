/* line_buffer: newline-delimited lines out of a byte stream, with a hard size bound.
 *
 * A line longer than max_bytes is never stored: the overflow callback runs once and the rest
 * of that line (up to its newline) is skipped, so a client cannot make the daemon buffer
 * unbounded input. Pure (no I/O). */
#ifndef HEADINGD_LINE_BUFFER_H
#define HEADINGD_LINE_BUFFER_H

#include <stdbool.h>
#include <stddef.h>

struct line_buffer {
	char *data;        /* max_bytes */
	size_t len;
	size_t max_bytes;
	bool discarding;   /* inside an over-long line */
};

/* A line (without its '\n') or an overflow. Return false to stop feeding at once (the owner
 * was closed by the callback, and with it maybe this buffer: feed touches nothing after). */
struct line_buffer_sink {
	bool (*line)(void *user, const char *line, size_t len);
	bool (*overflow)(void *user);
	void *user;
};

/* 0 or -ENOMEM. */
int line_buffer_init(struct line_buffer *lb, size_t max_bytes);
void line_buffer_free(struct line_buffer *lb);

/* Split data into lines. Returns false when a callback stopped it. */
bool line_buffer_feed(struct line_buffer *lb, const char *data, size_t len, const struct line_buffer_sink *sink);

/* End of stream: a pending unterminated line is delivered as a last line (when not over-long).
 * Returns false when the callback stopped it. */
bool line_buffer_finish(struct line_buffer *lb, const struct line_buffer_sink *sink);

#endif
