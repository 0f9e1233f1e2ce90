/* gpio_line_handle for libgpiod 2.x: a line request on an opened chip, with its own edge
 * event buffer (see gpio_line_handle.h). 2.x opens chips by path only and has no global
 * line lookup, so labels and names are found by opening each /dev/gpiochip* in turn, as
 * 1.x's gpiod_chip_open_lookup and gpiod_line_find do. */
#include "gpio_line_handle.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gpiod.h>

/* Only the 1.x header has the bulk objects: a 1.x header here means CMake picked the wrong
 * backend for the libgpiod it found. */
#ifdef GPIOD_LINE_BULK_MAX_LINES
#error "gpio_line_handle_v2.c needs libgpiod 2.x: src/sensor/CMakeLists.txt picks the backend"
#endif

struct gpio_line_handle {
	struct gpiod_chip *chip;
	unsigned offset;
	struct gpiod_line_request *request;
	struct gpiod_edge_event_buffer *buffer;
};

int gpio_line_handle_new(struct gpio_line_handle **out)
{
	*out = calloc(1, sizeof(**out));
	if (!*out)
		return -ENOMEM;
	(*out)->buffer = gpiod_edge_event_buffer_new(GPIO_LINE_HANDLE_EVENT_BATCH);
	if (!(*out)->buffer) {
		free(*out);
		*out = NULL;
		return -ENOMEM;
	}
	return 0;
}

void gpio_line_handle_free(struct gpio_line_handle *h)
{
	if (!h)
		return;
	if (h->request)
		gpiod_line_request_release(h->request);
	if (h->chip)
		gpiod_chip_close(h->chip);
	gpiod_edge_event_buffer_free(h->buffer);
	free(h);
}

/* Whether chip is the one labelled label. */
static bool chip_has_label(struct gpiod_chip *chip, const char *label)
{
	struct gpiod_chip_info *info = gpiod_chip_get_info(chip);
	bool same = info && strcmp(gpiod_chip_info_get_label(info), label) == 0;

	if (info)
		gpiod_chip_info_free(info);
	return same;
}

/* The first /dev/gpiochip* that matches (label or line name, by which): opened, or NULL
 * with errno ENOENT. *offset is the named line's when by_line_name. */
static struct gpiod_chip *chip_scan(const char *what, bool by_line_name, unsigned *offset)
{
	DIR *dir = opendir("/dev");
	struct gpiod_chip *found = NULL;
	struct dirent *de;
	char path[64];

	if (!dir)
		return NULL;
	while (!found && (de = readdir(dir)) != NULL) {
		struct gpiod_chip *c;

		if (strncmp(de->d_name, "gpiochip", 8) != 0)
			continue;
		snprintf(path, sizeof(path), "/dev/%.40s", de->d_name);
		c = gpiod_chip_open(path);
		if (!c)
			continue;
		if (by_line_name) {
			int off = gpiod_chip_get_line_offset_from_name(c, what);

			if (off >= 0) {
				*offset = (unsigned)off;
				found = c;
			}
		} else if (chip_has_label(c, what)) {
			found = c;
		}
		if (!found)
			gpiod_chip_close(c);
	}
	closedir(dir);
	errno = found ? 0 : ENOENT;
	return found;
}

int gpio_line_handle_open_chip(struct gpio_line_handle *h, const char *chip)
{
	char node[GPIO_LINE_CHIP_MAX + 16];

	errno = 0;
	gpio_line_spec_chip_node(chip, node, sizeof(node));
	h->chip = node[0] ? gpiod_chip_open(node) : chip_scan(chip, false, NULL);
	return h->chip ? 0 : gpio_line_handle_errno(-ENOENT);
}

int gpio_line_handle_select(struct gpio_line_handle *h, unsigned offset, unsigned *chip_lines)
{
	/* 2.x checks the offset when the line is requested (-EINVAL there). */
	(void)chip_lines;
	h->offset = offset;
	return 0;
}

int gpio_line_handle_find(struct gpio_line_handle *h, const char *name)
{
	errno = 0;
	h->chip = chip_scan(name, true, &h->offset);
	return h->chip ? 0 : gpio_line_handle_errno(-ENOENT);
}

int gpio_line_handle_request(struct gpio_line_handle *h, bool active_low, enum gpio_line_edge edge,
			     const char *consumer)
{
	struct gpiod_line_settings *settings = gpiod_line_settings_new();
	struct gpiod_line_config *lcfg = gpiod_line_config_new();
	struct gpiod_request_config *rcfg = gpiod_request_config_new();
	int rc = -ENOMEM;

	if (settings && lcfg && rcfg) {
		gpiod_line_settings_set_direction(settings, GPIOD_LINE_DIRECTION_INPUT);
		gpiod_line_settings_set_edge_detection(settings, edge == GPIO_LINE_EDGE_RISING ? GPIOD_LINE_EDGE_RISING
												: GPIOD_LINE_EDGE_BOTH);
		gpiod_line_settings_set_active_low(settings, active_low);
		gpiod_request_config_set_consumer(rcfg, consumer);
		rc = gpiod_line_config_add_line_settings(lcfg, &h->offset, 1, settings) < 0 ? gpio_line_handle_errno(-EIO)
											     : 0;
		if (rc == 0) {
			h->request = gpiod_chip_request_lines(h->chip, rcfg, lcfg);
			rc = h->request ? 0 : gpio_line_handle_errno(-EIO);
		}
	}
	gpiod_request_config_free(rcfg);
	gpiod_line_config_free(lcfg);
	gpiod_line_settings_free(settings);
	return rc < 0 ? rc : gpiod_line_request_get_fd(h->request);
}

int gpio_line_handle_value(struct gpio_line_handle *h)
{
	int v = (int)gpiod_line_request_get_value(h->request, h->offset);

	return v < 0 ? gpio_line_handle_errno(-EIO) : v;
}

int gpio_line_handle_read_edges(struct gpio_line_handle *h, bool *active)
{
	int n = gpiod_line_request_read_edge_events(h->request, h->buffer, GPIO_LINE_HANDLE_EVENT_BATCH);

	if (n < 0)
		return errno == EAGAIN ? 0 : gpio_line_handle_errno(-EIO);
	for (int i = 0; i < n; i++) {
		struct gpiod_edge_event *ev = gpiod_edge_event_buffer_get_event(h->buffer, (unsigned long)i);

		*active = gpiod_edge_event_get_event_type(ev) == GPIOD_EDGE_EVENT_RISING_EDGE;
	}
	return n;
}

const char *gpio_lines_library_version(void)
{
	static char text[64];

	snprintf(text, sizeof(text), "libgpiod %s (API 2)", gpiod_api_version());
	return text;
}
