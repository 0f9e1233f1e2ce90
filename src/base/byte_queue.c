/* byte_queue: bounded output FIFO (see include/headingd/base/byte_queue.h). */
#include "headingd/base/byte_queue.h"

#include <stdlib.h>
#include <string.h>

void byte_queue_init(struct byte_queue *q, size_t max_bytes)
{
	memset(q, 0, sizeof(*q));
	q->max_bytes = max_bytes;
}

void byte_queue_free(struct byte_queue *q)
{
	free(q->data);
	byte_queue_init(q, q->max_bytes);
}

bool byte_queue_push(struct byte_queue *q, const void *data, size_t n)
{
	size_t pending = byte_queue_size(q);

	if (n > q->max_bytes || pending > q->max_bytes - n)
		return false;
	if (q->end + n > q->cap && q->start > 0) {
		/* Slide the pending bytes to the front before growing. */
		memmove(q->data, q->data + q->start, pending);
		q->start = 0;
		q->end = pending;
	}
	if (q->end + n > q->cap) {
		size_t cap = q->cap ? q->cap : 4096;
		char *grown;

		while (cap < q->end + n)
			cap *= 2;
		if (cap > q->max_bytes)
			cap = q->max_bytes;
		grown = realloc(q->data, cap);
		if (!grown)
			return false;
		q->data = grown;
		q->cap = cap;
	}
	memcpy(q->data + q->end, data, n);
	q->end += n;
	return true;
}

const char *byte_queue_peek(const struct byte_queue *q, size_t *n)
{
	*n = byte_queue_size(q);
	return q->data ? q->data + q->start : NULL;
}

void byte_queue_consume(struct byte_queue *q, size_t n)
{
	if (n > byte_queue_size(q))
		n = byte_queue_size(q);
	q->start += n;
	if (q->start == q->end)
		q->start = q->end = 0;
}
