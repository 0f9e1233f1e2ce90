/* fuzz_socket_stream: what a socket client's bytes go through before a command is parsed:
 * line_buffer assembly (bounded) in arbitrary read() chunks, then
 * socket_protocol_parse_command on each line, as socket_server does.
 *
 * Input: byte 0 picks the line bound (1..1021 bytes), byte 1 the event at which the sink stops
 * and frees the buffer (0 = never: the server closing a client from its callback), byte 2
 * seeds the chunk sizes (1..64 bytes per read); the rest is the stream.
 *
 * Properties besides memory safety: the events (lines and overflows) are exactly those of a
 * plain model that splits the whole stream at '\n' (a segment over the bound is one overflow
 * and is never delivered; a final unterminated segment is delivered by finish), whatever the
 * chunking; no line holds a '\n' or exceeds the bound; nothing is touched after a callback
 * stops the feed. */
#include <errno.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/base/line_buffer.h"
#include "headingd/publish/socket/socket_protocol.h"

#define EVENTS_MAX 4096

struct event {
	bool overflow;
	size_t offset, len;   /* line: where its bytes are in the stream */
};

struct sink_state {
	struct line_buffer *lb;
	const char *stream;
	const struct event *expected;
	size_t expected_count;
	size_t seen;
	size_t stop_at;       /* 1-based event index; 0 = never */
	bool stopped;
};

static bool at_event(struct sink_state *st, bool overflow, const char *line, size_t len)
{
	const struct event *e;

	FUZZ_REQUIRE(!st->stopped, "a callback ran after the feed was stopped");
	FUZZ_REQUIRE(st->seen < st->expected_count, "more events than the model's %zu", st->expected_count);
	e = &st->expected[st->seen++];
	FUZZ_REQUIRE(e->overflow == overflow, "event %zu: %s where the model has %s", st->seen,
		     overflow ? "overflow" : "line", e->overflow ? "overflow" : "line");
	if (!overflow) {
		FUZZ_REQUIRE(len == e->len && memcmp(line, st->stream + e->offset, len) == 0,
			     "event %zu: line of %zu bytes differs from the model's %zu", st->seen, len, e->len);
		FUZZ_REQUIRE(len <= st->lb->max_bytes && memchr(line, '\n', len) == NULL, "line shape");
	}
	if (st->stop_at == st->seen) {
		/* As the server does when it drops the client: the buffer goes away here. */
		line_buffer_free(st->lb);
		st->stopped = true;
		return false;
	}
	return true;
}

static bool on_line(void *user, const char *line, size_t len)
{
	struct socket_command cmd;
	struct error_info err;

	if (socket_protocol_parse_command(line, len, &cmd, &err) == 0)
		socket_command_release(&cmd);
	return at_event(user, false, line, len);
}

static bool on_overflow(void *user)
{
	return at_event(user, true, NULL, 0);
}

/* The model: split at '\n'. Returns the event count (capped: then the run is skipped). */
static size_t model_events(const char *s, size_t n, size_t max, struct event *ev)
{
	size_t count = 0, start = 0;

	for (size_t i = 0; i <= n && count < EVENTS_MAX; i++) {
		bool end = i == n;

		if (!end && s[i] != '\n')
			continue;
		size_t len = i - start;
		if (len > max)
			ev[count++] = (struct event){ .overflow = true };
		else if (!end || len > 0)
			ev[count++] = (struct event){ .overflow = false, .offset = start, .len = len };
		start = i + 1;
	}
	return count;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct event expected[EVENTS_MAX];
	struct line_buffer lb;
	struct sink_state st;
	struct line_buffer_sink sink = { on_line, on_overflow, &st };
	const char *stream;
	size_t max, n, pos = 0;
	uint32_t rng;
	char *copy;
	bool going = true;

	if (size < 3)
		return 0;
	max = 1 + (size_t)data[0] * 4;
	memset(&st, 0, sizeof(st));
	st.stop_at = data[1];
	rng = data[2] * 2654435761u + 1;
	copy = fuzz_exact(data + 3, size - 3);
	stream = copy;
	n = size - 3;
	st.expected_count = model_events(stream, n, max, expected);
	if (st.expected_count == EVENTS_MAX) {
		free(copy);
		return 0;
	}
	FUZZ_REQUIRE(line_buffer_init(&lb, max) == 0, "init");
	st.lb = &lb;
	st.stream = stream;
	st.expected = expected;
	while (going && pos < n) {
		size_t chunk;

		rng = rng * 1103515245u + 12345u;
		chunk = 1 + (rng >> 16) % 64;
		if (chunk > n - pos)
			chunk = n - pos;
		going = line_buffer_feed(&lb, stream + pos, chunk, &sink);
		FUZZ_REQUIRE(going == !st.stopped, "feed returned %d but the sink %s", going,
			     st.stopped ? "stopped it" : "did not stop it");
		pos += chunk;
	}
	if (going) {
		going = line_buffer_finish(&lb, &sink);
		FUZZ_REQUIRE(going == !st.stopped, "finish returned %d", going);
	}
	if (!st.stopped) {
		FUZZ_REQUIRE(st.seen == st.expected_count, "%zu events where the model has %zu", st.seen,
			     st.expected_count);
		line_buffer_free(&lb);
	}
	free(copy);
	return 0;
}
