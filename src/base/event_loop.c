/* event_loop: a thin epoll dispatcher (see event_loop.h). */
#include "headingd/base/event_loop.h"

#include <errno.h>
#include <sys/epoll.h>
#include <unistd.h>

int event_loop_init(struct event_loop *loop)
{
	loop->stop = false;
	for (int i = 0; i < EVENT_LOOP_MAX_FDS; i++)
		loop->slots[i] = (struct event_registration){ .fd = -1 };
	loop->epoll_fd = epoll_create1(EPOLL_CLOEXEC);
	return loop->epoll_fd < 0 ? -errno : 0;
}

void event_loop_close(struct event_loop *loop)
{
	if (loop->epoll_fd >= 0)
		close(loop->epoll_fd);
	loop->epoll_fd = -1;
}

/* What epoll hands back with an event: the slot and its registration's generation. A handler
 * may remove an fd and add one (the same fd, after a reload) while events of the old
 * registration are still queued in the batch being dispatched; the new registration takes
 * the same slot, so only the generation tells the stale event apart. */
static uint64_t registration_tag(uint32_t generation, int slot)
{
	return ((uint64_t)generation << 32) | (uint64_t)slot;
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
	uint32_t generation;

	if (fd < 0)
		return -EBADF;
	if (slot < 0)
		return -ENOSPC;
	generation = loop->slots[slot].generation + 1;
	ev.data.u64 = registration_tag(generation, slot);
	if (epoll_ctl(loop->epoll_fd, EPOLL_CTL_ADD, fd, &ev) < 0)
		return -errno;
	loop->slots[slot] = (struct event_registration){
		.fd = fd, .generation = generation, .handler = handler, .ctx = ctx };
	return 0;
}

int event_loop_modify(struct event_loop *loop, int fd, uint32_t events)
{
	int slot = slot_of(loop, fd);
	struct epoll_event ev = { .events = events };

	if (slot < 0)
		return -ENOENT;
	ev.data.u64 = registration_tag(loop->slots[slot].generation, slot);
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
		uint32_t slot = (uint32_t)events[i].data.u64;
		uint32_t generation = (uint32_t)(events[i].data.u64 >> 32);
		struct event_registration reg;

		if (slot >= EVENT_LOOP_MAX_FDS || loop->slots[slot].fd < 0)
			continue; /* removed by an earlier handler in this batch */
		if (loop->slots[slot].generation != generation)
			continue; /* removed and the slot registered again in this batch: not its event */
		reg = loop->slots[slot];
		reg.handler(reg.ctx, reg.fd, events[i].events);
	}
	return n;
}

void event_loop_request_stop(struct event_loop *loop)
{
	loop->stop = true;
}
