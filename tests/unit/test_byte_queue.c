/* test_byte_queue: FIFO order across growth and sliding, and the hard bound. */
#include <string.h>

#include "check.h"
#include "headingd/base/byte_queue.h"

int main(void)
{
	struct byte_queue q;
	unsigned char expect = 0, next = 0;
	size_t n, i;
	int round, order_errors = 0;
	const char *p;

	byte_queue_init(&q, 10000);
	CHECK_INT_EQ(byte_queue_size(&q), 0);
	CHECK(byte_queue_peek(&q, &n) == NULL && n == 0);

	/* push odd-sized blocks, consume other sizes: bytes come out in order */
	for (round = 0; round < 2000; round++) {
		unsigned char block[97];
		size_t len = (size_t)(round * 37 % 97) + 1, take;

		for (i = 0; i < len; i++)
			block[i] = next++;
		if (!byte_queue_push(&q, block, len)) {
			next = (unsigned char)(next - len);
		}
		p = byte_queue_peek(&q, &n);
		take = n < 61 ? n : (size_t)(round * 13 % 61);
		for (i = 0; i < take; i++)
			if ((unsigned char)p[i] != expect++)
				order_errors++;
		byte_queue_consume(&q, take);
		CHECK(byte_queue_size(&q) <= 10000);
	}
	CHECK_INT_EQ(order_errors, 0);
	CHECK(q.cap <= 10000);

	/* the bound: a push that would pass max_bytes is refused whole, the queue unchanged */
	byte_queue_free(&q);
	byte_queue_init(&q, 100);
	{
		char big[101];

		memset(big, 'x', sizeof(big));
		CHECK(!byte_queue_push(&q, big, 101));
		CHECK(byte_queue_push(&q, big, 60));
		CHECK(!byte_queue_push(&q, big, 41));
		CHECK_INT_EQ(byte_queue_size(&q), 60);
		CHECK(byte_queue_push(&q, big, 40));
		CHECK_INT_EQ(byte_queue_size(&q), 100);
		byte_queue_consume(&q, 1000);   /* over-consume clamps */
		CHECK_INT_EQ(byte_queue_size(&q), 0);
	}
	byte_queue_free(&q);
	return check_exit();
}
