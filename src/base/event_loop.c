/* event_loop: a thin epoll dispatcher (see event_loop.h). */
#include "headingd/base/event_loop.h"

#include <errno.h>
#include <sys/epoll.h>
#include <unistd.h>

int event_loop_init(struct event_loop *loop)
{
	loop->stop = false;
	for (int i = 0; i < EVENT_LOOP_MAX_FDS; i++)
		loop->slots[i].fd = -1;
	loop->epoll_fd = epoll_create1(EPOLL_CLOEXEC);
	return loop->epoll_fd < 0 ? -errno : 0;
}

void event_loop_close(struct event_loop *loop)
{
	if (loop->epoll_fd >= 0)
		close(loop->epoll_fd);
	loop->epoll_fd = -1;
}

static int slot_of(const struct event_loop *loop, int fd)
{
	for (int i = 0; i < EVENT_LOOP_MAX_FDS; i++)
		if (loop->slots[i].fd == fd)
			return i;
	return -1;
}

int event_loop_add(struct event_loop *loop, int fd, uint32_t events, event_handler_fn handler, void *ctx)
{
	struct epoll_event ev = { .events = events };
	int slot = slot_of(loop, -1);

	if (fd < 0)
		return -EBADF;
	if (slot < 0)
		return -ENOSPC;
	ev.data.u32 = (uint32_t)slot;
	if (epoll_ctl(loop->epoll_fd, EPOLL_CTL_ADD, fd, &ev) < 0)
		return -errno;
	loop->slots[slot] = (struct event_registration){ .fd = fd, .handler = handler, .ctx = ctx };
	return 0;
}

int event_loop_modify(struct event_loop *loop, int fd, uint32_t events)
{
	int slot = slot_of(loop, fd);
	struct epoll_event ev = { .events = events };

	if (slot < 0)
		return -ENOENT;
	ev.data.u32 = (uint32_t)slot;
	return epoll_ctl(loop->epoll_fd, EPOLL_CTL_MOD, fd, &ev) < 0 ? -errno : 0;
}

void event_loop_remove(struct event_loop *loop, int fd)
{
	int slot = slot_of(loop, fd);

	if (slot < 0)
		return;
	epoll_ctl(loop->epoll_fd, EPOLL_CTL_DEL, fd, NULL);
	loop->slots[slot].fd = -1;
}

int event_loop_run_once(struct event_loop *loop, int timeout_ms)
{
	struct epoll_event events[16];
	int n = epoll_wait(loop->epoll_fd, events, 16, timeout_ms);

	if (n < 0)
		return errno == EINTR ? 0 : -errno;
	for (int i = 0; i < n; i++) {
		uint32_t slot = events[i].data.u32;
		struct event_registration reg;

		if (slot >= EVENT_LOOP_MAX_FDS || loop->slots[slot].fd < 0)
			continue; /* removed by an earlier handler in this batch */
		reg = loop->slots[slot];
		reg.handler(reg.ctx, reg.fd, events[i].events);
	}
	return n;
}

void event_loop_request_stop(struct event_loop *loop)
{
	loop->stop = true;
}
