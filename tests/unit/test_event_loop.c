/* event_loop: handlers run for ready fds only, removal takes effect at once. */
#include "check.h"

#include <sys/epoll.h>
#include <unistd.h>

#include "headingd/base/event_loop.h"

static int calls_a, calls_b;

static void on_a(void *ctx, int fd, uint32_t events)
{
	char c;

	(void)ctx;
	CHECK(events & EPOLLIN);
	CHECK_INT_EQ(read(fd, &c, 1), 1);
	calls_a++;
}

static void on_b(void *ctx, int fd, uint32_t events)
{
	(void)fd;
	(void)events;
	calls_b++;
	event_loop_request_stop(ctx);
}

int main(void)
{
	struct event_loop loop;
	int pa[2], pb[2];

	CHECK_INT_EQ(event_loop_init(&loop), 0);
	CHECK_INT_EQ(pipe(pa), 0);
	CHECK_INT_EQ(pipe(pb), 0);
	CHECK_INT_EQ(event_loop_add(&loop, pa[0], EPOLLIN, on_a, NULL), 0);
	CHECK_INT_EQ(event_loop_add(&loop, pb[0], EPOLLIN, on_b, &loop), 0);
	CHECK_INT_EQ(event_loop_run_once(&loop, 0), 0); /* nothing ready */
	CHECK_INT_EQ(write(pa[1], "x", 1), 1);
	CHECK_INT_EQ(event_loop_run_once(&loop, 100), 1);
	CHECK_INT_EQ(calls_a, 1);
	CHECK_INT_EQ(calls_b, 0);
	CHECK_INT_EQ(write(pb[1], "y", 1), 1);
	CHECK_INT_EQ(event_loop_run_once(&loop, 100), 1);
	CHECK_INT_EQ(calls_b, 1);
	CHECK(loop.stop);
	event_loop_remove(&loop, pb[0]);
	CHECK_INT_EQ(event_loop_run_once(&loop, 0), 0); /* pb still readable but removed */
	CHECK_INT_EQ(calls_b, 1);
	event_loop_close(&loop);
	return check_exit();
}
