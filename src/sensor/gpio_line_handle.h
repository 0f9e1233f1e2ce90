/* gpio_line_handle: one requested GPIO line as the libgpiod at hand holds it: the only part
 * of gpio_lines that differs between libgpiod 1.x (Debian bookworm, Raspberry Pi OS) and 2.x.
 * One implementation per major version, gpio_line_handle_v1.c and gpio_line_handle_v2.c;
 * src/sensor/CMakeLists.txt compiles the one for the libgpiod pkg-config finds. Both behave
 * the same: failures are negative errnos, and gpio_line_set.c words every message (what to
 * check), so the two cannot drift apart in what a user reads. Not installed: the interface is
 * include/headingd/sensor/gpio_lines.h. */
#ifndef HEADINGD_GPIO_LINE_HANDLE_H
#define HEADINGD_GPIO_LINE_HANDLE_H

#include <errno.h>
#include <stdbool.h>

#include "headingd/sensor/gpio_lines.h"

/* Edge events read by one gpio_line_handle_read_edges (a chattering line cannot make one
 * read unbounded; gpio_line_set_service bounds the batches). */
#define GPIO_LINE_HANDLE_EVENT_BATCH 16

struct gpio_line_handle;

/* An empty handle (no chip, no line). 0 or -ENOMEM. */
int gpio_line_handle_new(struct gpio_line_handle **out);

/* Release the line, close the chip, free. Safe on NULL. */
void gpio_line_handle_free(struct gpio_line_handle *h);

/* Open the chip a spec names (path, gpiochipN, N or label). 0 or a negative errno. */
int gpio_line_handle_open_chip(struct gpio_line_handle *h, const char *chip);

/* Choose line offset of the opened chip. 0, or -EINVAL with *chip_lines = the lines the chip
 * has when the library checks the offset here (1.x; 2.x finds out at the request). */
int gpio_line_handle_select(struct gpio_line_handle *h, unsigned offset, unsigned *chip_lines);

/* Find the line called name across every chip (instead of open_chip + select). 0 or a
 * negative errno, -ENOENT when no chip has it. */
int gpio_line_handle_find(struct gpio_line_handle *h, const char *name);

/* Request the chosen line as an input with edge events (rising only or both), inverted by
 * the kernel when active_low. Its event fd (>= 0, blocking as the library made it) or a
 * negative errno. */
int gpio_line_handle_request(struct gpio_line_handle *h, bool active_low, enum gpio_line_edge edge,
			     const char *consumer);

/* The logical value now: 0, 1 or a negative errno. */
int gpio_line_handle_value(struct gpio_line_handle *h);

/* Read at most GPIO_LINE_HANDLE_EVENT_BATCH pending edge events without blocking: their
 * count (0 when none were pending) or a negative errno. *active is left at the logical
 * state after the last one read. */
int gpio_line_handle_read_edges(struct gpio_line_handle *h, bool *active);

/* errno as a negative code for a failed libgpiod call, fallback when the call left it 0. */
static inline int gpio_line_handle_errno(int fallback)
{
	return errno > 0 ? -errno : fallback;
}

#endif
