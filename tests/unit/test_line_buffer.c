/* test_line_buffer: lines split across any chunking, the size bound, and stopping. */
#include <string.h>

#include "check.h"
#include "headingd/base/line_buffer.h"

struct collected {
	char lines[16][64];
	int count;
	int overflows;
	int stop_after;   /* stop when count reaches this (0 = never) */
};

static bool on_line(void *user, const char *line, size_t len)
{
	struct collected *c = user;

	if (c->count < 16 && len < 64) {
		memcpy(c->lines[c->count], line, len);
		c->lines[c->count][len] = '\0';
	}
	c->count++;
	return c->stop_after == 0 || c->count < c->stop_after;
}

static bool on_overflow(void *user)
{
	((struct collected *)user)->overflows++;
	return true;
}

int main(void)
{
	static const char stream[] = "{\"cmd\":\"poll\"}\n\nabc\r\n0123456789ABCDEFGHIJ-too-long\nshort\ntail";
	size_t chunk;

	/* every chunk size gives the same lines: max 16 bytes, one line over it */
	for (chunk = 1; chunk <= sizeof(stream); chunk++) {
		struct collected c = { 0 };
		struct line_buffer_sink sink = { on_line, on_overflow, &c };
		struct line_buffer lb;
		size_t off;
		bool ok = true;

		CHECK_INT_EQ(line_buffer_init(&lb, 16), 0);
		for (off = 0; off < sizeof(stream) - 1; off += chunk) {
			size_t n = sizeof(stream) - 1 - off < chunk ? sizeof(stream) - 1 - off : chunk;

			ok = ok && line_buffer_feed(&lb, stream + off, n, &sink);
		}
		CHECK(ok);
		CHECK(lb.len <= 16);
		CHECK(line_buffer_finish(&lb, &sink));
		CHECK_MSG(c.count == 5 && c.overflows == 1, "chunk %zu: %d lines, %d overflows", chunk, c.count,
			  c.overflows);
		if (c.count == 5) {
			CHECK(strcmp(c.lines[0], "{\"cmd\":\"poll\"}") == 0);
			CHECK(strcmp(c.lines[1], "") == 0);
			CHECK(strcmp(c.lines[2], "abc\r") == 0);
			CHECK(strcmp(c.lines[3], "short") == 0);
			CHECK(strcmp(c.lines[4], "tail") == 0);
		}
		line_buffer_free(&lb);
	}

	/* a line of exactly max bytes fits; one more byte does not */
	{
		struct collected c = { 0 };
		struct line_buffer_sink sink = { on_line, on_overflow, &c };
		struct line_buffer lb;

		CHECK_INT_EQ(line_buffer_init(&lb, 4), 0);
		CHECK(line_buffer_feed(&lb, "abcd\nabcde\nxy\n", 14, &sink));
		CHECK_INT_EQ(c.count, 2);
		CHECK_INT_EQ(c.overflows, 1);
		CHECK(strcmp(c.lines[0], "abcd") == 0 && strcmp(c.lines[1], "xy") == 0);
		/* an unterminated over-long tail is not delivered at the end */
		CHECK(line_buffer_feed(&lb, "toolong", 7, &sink));
		CHECK(line_buffer_finish(&lb, &sink));
		CHECK_INT_EQ(c.count, 2);
		CHECK_INT_EQ(c.overflows, 2);
		line_buffer_free(&lb);
	}

	/* a callback returning false stops at once: later lines are not delivered */
	{
		struct collected c = { .stop_after = 2 };
		struct line_buffer_sink sink = { on_line, on_overflow, &c };
		struct line_buffer lb;

		CHECK_INT_EQ(line_buffer_init(&lb, 32), 0);
		CHECK(!line_buffer_feed(&lb, "a\nb\nc\nd\n", 8, &sink));
		CHECK_INT_EQ(c.count, 2);
		line_buffer_free(&lb);
	}
	return check_exit();
}
