/* event_loop: handlers run for ready fds only, removal takes effect at once, and an event
 * queued for a registration that was removed in the same batch never reaches the one that
 * took its place (the daemon's reload closes a GPIO line and opens it again, same fd). */
#include "check.h"

#include <fcntl.h>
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

/* The reload: the first ready handler closes the other pipe and opens a new one, which gets
 * the same fd number (the lowest free), and registers it in the same slot. The old pipe's
 * EPOLLIN is still queued in this batch; the new pipe is empty. */
struct reload {
	struct event_loop *loop;
	int old_fd;
	int new_pipe[2];
	int new_calls;
	int old_calls;
};

static void on_new(void *ctx, int fd, uint32_t events)
{
	struct reload *r = ctx;
	char c;

	(void)events;
	r->new_calls++;
	CHECK_MSG(read(fd, &c, 1) == 1, "the new registration got an event for a pipe with nothing in it");
}

static void on_old(void *ctx, int fd, uint32_t events)
{
	struct reload *r = ctx;

	(void)fd;
	(void)events;
	r->old_calls++;
}

static void on_reload(void *ctx, int fd, uint32_t events)
{
	struct reload *r = ctx;
	char c;

	(void)events;
	CHECK_INT_EQ(read(fd, &c, 1), 1);
	event_loop_remove(r->loop, r->old_fd);
	close(r->old_fd);
	CHECK_INT_EQ(pipe2(r->new_pipe, O_NONBLOCK), 0);
	CHECK_INT_EQ(r->new_pipe[0], r->old_fd);
	CHECK_INT_EQ(event_loop_add(r->loop, r->new_pipe[0], EPOLLIN, on_new, r), 0);
}

static void test_stale_event_after_readd(void)
{
	struct event_loop loop;
	struct reload r = { .loop = &loop };
	int ptrigger[2], pold[2];

	CHECK_INT_EQ(event_loop_init(&loop), 0);
	CHECK_INT_EQ(pipe(ptrigger), 0);
	CHECK_INT_EQ(pipe2(pold, O_NONBLOCK), 0);
	r.old_fd = pold[0];
	CHECK_INT_EQ(event_loop_add(&loop, ptrigger[0], EPOLLIN, on_reload, &r), 0);
	CHECK_INT_EQ(event_loop_add(&loop, pold[0], EPOLLIN, on_old, &r), 0);
	/* epoll reports ready fds in the order they became ready: the trigger first. */
	CHECK_INT_EQ(write(ptrigger[1], "x", 1), 1);
	CHECK_INT_EQ(write(pold[1], "y", 1), 1);
	CHECK_INT_EQ(event_loop_run_once(&loop, 100), 2);
	CHECK_INT_EQ(r.old_calls, 0);
	CHECK_INT_EQ(r.new_calls, 0);
	/* The new registration works: data on the new pipe reaches on_new. */
	CHECK_INT_EQ(write(r.new_pipe[1], "z", 1), 1);
	CHECK_INT_EQ(event_loop_run_once(&loop, 100), 1);
	CHECK_INT_EQ(r.new_calls, 1);
	close(ptrigger[0]);
	close(ptrigger[1]);
	close(pold[1]);
	close(r.new_pipe[0]);
	close(r.new_pipe[1]);
	event_loop_close(&loop);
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
	test_stale_event_after_readd();
	return check_exit();
}
