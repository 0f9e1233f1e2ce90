/* byte_queue: a FIFO of bytes with a hard bound, for a client's pending output.
 *
 * Grows on demand (a quiet client costs nothing) up to max_bytes; a push that would pass
 * the bound is refused whole, so the owner can drop a reader that has fallen that far behind
 * instead of buffering without limit. Pure (no I/O). */
#ifndef HEADINGD_BYTE_QUEUE_H
#define HEADINGD_BYTE_QUEUE_H

#include <stdbool.h>
#include <stddef.h>

struct byte_queue {
	char *data;
	size_t start, end;   /* pending bytes are data[start, end) */
	size_t cap;
	size_t max_bytes;
};

void byte_queue_init(struct byte_queue *q, size_t max_bytes);
void byte_queue_free(struct byte_queue *q);

static inline size_t byte_queue_size(const struct byte_queue *q)
{
	return q->end - q->start;
}

/* Append n bytes; false (queue unchanged) when it would exceed max_bytes or memory ran out. */
bool byte_queue_push(struct byte_queue *q, const void *data, size_t n);
/* The oldest pending bytes (contiguous), their count in *n. */
const char *byte_queue_peek(const struct byte_queue *q, size_t *n);
/* Drop n bytes from the front (n <= size). */
void byte_queue_consume(struct byte_queue *q, size_t n);

#endif
