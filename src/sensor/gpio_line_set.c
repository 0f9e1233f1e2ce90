/* gpio_line_set: a set of requested GPIO lines with their state and edge counts, the same
 * for every libgpiod version: the library calls are gpio_line_handle's (one backend per major
 * version), the messages saying what to check are here. See gpio_lines.h. */
#include "headingd/sensor/gpio_lines.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpio_line_handle.h"

/* Batches of GPIO_LINE_HANDLE_EVENT_BATCH read per gpio_line_set_service at most. */
#define GPIO_SERVICE_MAX_BATCHES 4

struct gpio_line {
	struct gpio_line_spec spec;
	int fd;
	bool active;
	unsigned long edges;
	struct gpio_line_handle *handle;
};

struct gpio_line_set {
	size_t count;
	enum gpio_line_edge edge;
	struct gpio_line lines[GPIO_LINES_MAX];
};

static int chip_open_error(const char *what, const char *chip, int code, struct error_info *err)
{
	char dev[GPIO_LINE_CHIP_MAX + 32];

	/* Labels have no device node until a chip with that label is opened. */
	gpio_line_spec_chip_node(chip, dev, sizeof(dev));
	if (!dev[0])
		snprintf(dev, sizeof(dev), "the chip labelled '%s'", chip);
	if (code == -EACCES || code == -EPERM)
		return error_info_set(err, code,
				      "GPIO line %s: permission denied opening %s: add the user to the gpio "
				      "group (or DeviceAllow=char-gpiochip rw in the service)", what, dev);
	return error_info_set(err, code,
			      "GPIO line %s: cannot open GPIO chip '%s' (%s): %s: check that the chip "
			      "exists (ls /dev/gpiochip*, gpiodetect) and that the user is in the gpio "
			      "group", what, chip, dev, strerror(-code));
}

static int name_lookup_error(const char *what, const char *name, int code, struct error_info *err)
{
	if (code == -ENOENT)
		return error_info_set(err, -ENOENT,
				      "GPIO line %s: no line named '%s' on any GPIO chip: check the name with "
				      "gpioinfo, or give chip and offset (e.g. gpiochip0:17); if "
				      "/dev/gpiochip* is missing, the GPIO driver is not loaded or the device "
				      "is not passed to this service/container", what, name);
	return error_info_set(err, code, "GPIO line %s: looking up '%s' failed: %s: check /dev/gpiochip* "
			      "and that the user is in the gpio group", what, name, strerror(-code));
}

static int request_error(const char *what, int code, struct error_info *err)
{
	if (code == -EBUSY)
		return error_info_set(err, code, "GPIO line %s is in use by another consumer: gpioinfo shows "
				      "who holds it; free it or choose another line", what);
	if (code == -EINVAL)
		return error_info_set(err, code, "GPIO line %s: the chip has no such line or refuses edge "
				      "events on it: check the offset with gpioinfo", what);
	return error_info_set(err, code, "GPIO line %s: request as input with edge events failed: %s",
			      what, strerror(-code));
}

/* Chip and line for one spec: by chip and offset, or by name across chips. */
static int line_locate(struct gpio_line *l, const char *what, struct error_info *err)
{
	const struct gpio_line_spec *spec = &l->spec;
	unsigned chip_lines = 0;
	int rc;

	if (!spec->chip[0]) {
		rc = gpio_line_handle_find(l->handle, spec->name);
		return rc < 0 ? name_lookup_error(what, spec->name, rc, err) : 0;
	}
	rc = gpio_line_handle_open_chip(l->handle, spec->chip);
	if (rc < 0)
		return chip_open_error(what, spec->chip, rc, err);
	rc = gpio_line_handle_select(l->handle, spec->offset, &chip_lines);
	if (rc < 0)
		return error_info_set(err, rc, "GPIO line %s: %s has no line %u (it has %u): "
				      "check the offset with gpioinfo %s", what, spec->chip, spec->offset,
				      chip_lines, spec->chip);
	return 0;
}

/* Locate, request, make non-blocking and read the initial value of one line. */
static int line_open(struct gpio_line *l, enum gpio_line_edge edge, const char *consumer, struct error_info *err)
{
	char what[GPIO_LINE_SPEC_TEXT_MAX];
	int rc, v;

	gpio_line_spec_format(&l->spec, what, sizeof(what));
	if (gpio_line_handle_new(&l->handle) < 0)
		return error_info_set(err, -ENOMEM, "out of memory for GPIO line %s", what);
	rc = line_locate(l, what, err);
	if (rc < 0)
		return rc;
	rc = gpio_line_handle_request(l->handle, l->spec.active_low, edge, consumer);
	if (rc < 0)
		return request_error(what, rc, err);
	l->fd = rc;
	/* The loop must never block in read(): events are drained until EAGAIN. */
	if (fcntl(l->fd, F_SETFL, fcntl(l->fd, F_GETFL) | O_NONBLOCK) < 0)
		return error_info_set(err, gpio_line_handle_errno(-EIO), "GPIO line %s: cannot make its event fd "
				      "non-blocking: %s", what, strerror(errno));
	v = gpio_line_handle_value(l->handle);
	if (v < 0)
		return error_info_set(err, v, "GPIO line %s: reading its value failed: %s", what, strerror(-v));
	l->active = v > 0;
	return 0;
}

int gpio_line_set_open(struct gpio_line_set **out, const struct gpio_line_spec *specs, size_t count,
		       enum gpio_line_edge edge, const char *consumer, struct error_info *err)
{
	struct gpio_line_set *set;
	int rc = 0;

	*out = NULL;
	if (count > GPIO_LINES_MAX)
		return error_info_set(err, -E2BIG, "%zu GPIO lines requested; at most %d", count, GPIO_LINES_MAX);
	set = calloc(1, sizeof(*set));
	if (!set)
		return error_info_set(err, -ENOMEM, "out of memory for GPIO lines");
	set->edge = edge;
	for (size_t i = 0; i < count && rc == 0; i++) {
		struct gpio_line *l = &set->lines[i];

		l->spec = specs[i];
		l->fd = -1;
		set->count = i + 1;
		rc = line_open(l, edge, consumer ? consumer : "headingd", err);
	}
	if (rc < 0) {
		gpio_line_set_close(set);
		return rc;
	}
	*out = set;
	return 0;
}

void gpio_line_set_close(struct gpio_line_set *set)
{
	if (!set)
		return;
	for (size_t i = 0; i < set->count; i++)
		gpio_line_handle_free(set->lines[i].handle);
	free(set);
}

size_t gpio_line_set_count(const struct gpio_line_set *set)
{
	return set ? set->count : 0;
}

int gpio_line_set_fd(const struct gpio_line_set *set, size_t index)
{
	return set && index < set->count ? set->lines[index].fd : -1;
}

int gpio_line_set_index_of_fd(const struct gpio_line_set *set, int fd)
{
	for (size_t i = 0; set && i < set->count; i++)
		if (set->lines[i].fd == fd)
			return (int)i;
	return -1;
}

int gpio_line_set_service(struct gpio_line_set *set, size_t index, struct error_info *err)
{
	struct gpio_line *l;
	int total = 0;

	if (!set || index >= set->count)
		return error_info_set(err, -EINVAL, "no GPIO line %zu in this set", index);
	l = &set->lines[index];
	for (int b = 0; b < GPIO_SERVICE_MAX_BATCHES; b++) {
		int n = gpio_line_handle_read_edges(l->handle, &l->active);

		if (n < 0) {
			char what[GPIO_LINE_SPEC_TEXT_MAX];

			gpio_line_spec_format(&l->spec, what, sizeof(what));
			return error_info_set(err, n, "GPIO line %s: reading edge events failed: %s", what,
					      strerror(-n));
		}
		total += n;
		l->edges += (unsigned long)n;
		if (n < GPIO_LINE_HANDLE_EVENT_BATCH)
			break;
	}
	return total;
}

int gpio_line_set_refresh(struct gpio_line_set *set, struct error_info *err)
{
	for (size_t i = 0; set && i < set->count; i++) {
		int v = gpio_line_handle_value(set->lines[i].handle);

		if (v < 0) {
			char what[GPIO_LINE_SPEC_TEXT_MAX];

			gpio_line_spec_format(&set->lines[i].spec, what, sizeof(what));
			return error_info_set(err, v, "GPIO line %s: reading its value failed: %s", what,
					      strerror(-v));
		}
		set->lines[i].active = v > 0;
	}
	return 0;
}

bool gpio_line_set_active(const struct gpio_line_set *set, size_t index)
{
	return set && index < set->count && set->lines[index].active;
}

bool gpio_line_set_any_active(const struct gpio_line_set *set)
{
	for (size_t i = 0; set && i < set->count; i++)
		if (set->lines[i].active)
			return true;
	return false;
}

unsigned long gpio_line_set_edges(const struct gpio_line_set *set, size_t index)
{
	return set && index < set->count ? set->lines[index].edges : 0;
}

const struct gpio_line_spec *gpio_line_set_spec(const struct gpio_line_set *set, size_t index)
{
	return set && index < set->count ? &set->lines[index].spec : NULL;
}
