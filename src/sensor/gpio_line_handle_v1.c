/* gpio_line_handle for libgpiod 1.x (1.6 on Debian bookworm and Raspberry Pi OS): a line
 * object of an opened chip, requested with edge-event flags (see gpio_line_handle.h). */
#include "gpio_line_handle.h"

#include <stdio.h>
#include <stdlib.h>

#include <gpiod.h>

/* Only the 1.x header has the bulk objects; a 2.x header here means CMake picked the wrong
 * backend for the libgpiod it found. */
#ifndef GPIOD_LINE_BULK_MAX_LINES
#error "gpio_line_handle_v1.c needs libgpiod 1.x: src/sensor/CMakeLists.txt picks the backend"
#endif

struct gpio_line_handle {
	struct gpiod_chip *chip;
	struct gpiod_line *line;
	int fd;
};

int gpio_line_handle_new(struct gpio_line_handle **out)
{
	*out = calloc(1, sizeof(**out));
	if (!*out)
		return -ENOMEM;
	(*out)->fd = -1;
	return 0;
}

void gpio_line_handle_free(struct gpio_line_handle *h)
{
	if (!h)
		return;
	if (h->line)
		gpiod_line_release(h->line);
	/* A line found by name belongs to a chip libgpiod opened for it: closed here too. */
	if (h->chip)
		gpiod_chip_close(h->chip);
	free(h);
}

int gpio_line_handle_open_chip(struct gpio_line_handle *h, const char *chip)
{
	/* 1.x resolves path, gpiochipN, N and label itself. */
	errno = 0;
	h->chip = gpiod_chip_open_lookup(chip);
	return h->chip ? 0 : gpio_line_handle_errno(-ENOENT);
}

int gpio_line_handle_select(struct gpio_line_handle *h, unsigned offset, unsigned *chip_lines)
{
	h->line = gpiod_chip_get_line(h->chip, offset);
	if (h->line)
		return 0;
	*chip_lines = gpiod_chip_num_lines(h->chip);
	return -EINVAL;
}

int gpio_line_handle_find(struct gpio_line_handle *h, const char *name)
{
	errno = 0;
	h->line = gpiod_line_find(name);
	if (!h->line)
		return gpio_line_handle_errno(-ENOENT);
	h->chip = gpiod_line_get_chip(h->line);
	return 0;
}

int gpio_line_handle_request(struct gpio_line_handle *h, bool active_low, enum gpio_line_edge edge,
			     const char *consumer)
{
	int flags = active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
	int rc = edge == GPIO_LINE_EDGE_RISING ? gpiod_line_request_rising_edge_events_flags(h->line, consumer, flags)
					       : gpiod_line_request_both_edges_events_flags(h->line, consumer, flags);

	if (rc < 0)
		return gpio_line_handle_errno(-EIO);
	h->fd = gpiod_line_event_get_fd(h->line);
	return h->fd < 0 ? gpio_line_handle_errno(-EIO) : h->fd;
}

int gpio_line_handle_value(struct gpio_line_handle *h)
{
	int v = gpiod_line_get_value(h->line);

	return v < 0 ? gpio_line_handle_errno(-EIO) : v;
}

int gpio_line_handle_read_edges(struct gpio_line_handle *h, bool *active)
{
	struct gpiod_line_event events[GPIO_LINE_HANDLE_EVENT_BATCH];
	int n = gpiod_line_event_read_fd_multiple(h->fd, events, GPIO_LINE_HANDLE_EVENT_BATCH);

	if (n < 0)
		return errno == EAGAIN ? 0 : gpio_line_handle_errno(-EIO);
	for (int i = 0; i < n; i++)
		*active = events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
	return n;
}

const char *gpio_lines_library_version(void)
{
	static char text[64];

	snprintf(text, sizeof(text), "libgpiod %s (API 1)", gpiod_version_string());
	return text;
}
