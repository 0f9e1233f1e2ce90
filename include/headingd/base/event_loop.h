/* event_loop: the daemon's single-threaded epoll loop. File descriptors (timerfd, signalfd,
 * GPIO event fds, the socket server's epoll fd, LCM's fd) register a handler; nothing
 * busy-waits and nothing blocks. */
#ifndef HEADINGD_EVENT_LOOP_H
#define HEADINGD_EVENT_LOOP_H

#include <stdbool.h>
#include <stdint.h>

#define EVENT_LOOP_MAX_FDS 64

typedef void (*event_handler_fn)(void *ctx, int fd, uint32_t events);

struct event_registration {
	int fd;                 /* -1 when the slot is free */
	uint32_t generation;    /* bumped on every add: events queued for an earlier one are dropped */
	event_handler_fn handler;
	void *ctx;
};

struct event_loop {
	int epoll_fd;
	bool stop;
	struct event_registration slots[EVENT_LOOP_MAX_FDS];
};

int event_loop_init(struct event_loop *loop);
void event_loop_close(struct event_loop *loop);
/* events: EPOLLIN/EPOLLOUT/... Returns 0 or a negative errno. */
int event_loop_add(struct event_loop *loop, int fd, uint32_t events, event_handler_fn handler, void *ctx);
int event_loop_modify(struct event_loop *loop, int fd, uint32_t events);
void event_loop_remove(struct event_loop *loop, int fd);
/* Wait up to timeout_ms (-1 = forever) and dispatch what is ready. */
int event_loop_run_once(struct event_loop *loop, int timeout_ms);
void event_loop_request_stop(struct event_loop *loop);

#endif
