/* gpio_lines: all of headingd's GPIO access, in one small module.
 *
 * Two uses: disruptor inputs (a motor or solenoid is energised: both edges, the current
 * logical state drives the disruptor gate) and the sensor's data-ready line (rising edges
 * wake the loop instead of a timer). Each requested line has its own event fd for epoll; the
 * loop calls gpio_line_set_service() when one is readable. Nothing here blocks.
 *
 * Line specs (config values), parsed by a pure function:
 *   "gpiochip0:17"          chip + offset (chip as gpiochipN, /dev/gpiochipN, N or a chip label)
 *   "GPIO17"                a line name, looked up across all chips (Raspberry Pi names lines
 *                           GPIO0..GPIO27 on the header chip)
 *   either + ":active-low"  (or ":active-high", the default): the kernel inverts the line, so
 *                           values and edge types here are always logical ("active" = asserted).
 * Lists are comma separated: "GPIO17, gpiochip0:22:active-low".
 *
 * Library versions: libgpiod 1.6 (Debian bookworm, Raspberry Pi OS bookworm) and 2.x are both
 * supported at build time; the 1.x/2.x choice comes from HEADINGD_GPIOD_API_MAJOR when the
 * build defines it, otherwise from the header itself (only 1.x defines
 * GPIOD_LINE_BULK_MAX_LINES). Only the 1.6 path is built and tested on the CI machine, and
 * neither path's line I/O can be exercised there (no /dev/gpiochip*): the tests cover parsing
 * and the error paths. */
#ifndef HEADINGD_GPIO_LINES_H
#define HEADINGD_GPIO_LINES_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"

#define GPIO_LINE_NAME_MAX 32   /* the kernel's GPIO_MAX_NAME_SIZE, including the NUL */
#define GPIO_LINE_CHIP_MAX 64
#define GPIO_LINE_OFFSET_MAX 65535u
#define GPIO_LINES_MAX 8        /* lines per set: more disruptors than this is a wiring question */
#define GPIO_LINE_SPEC_TEXT_MAX (GPIO_LINE_CHIP_MAX + GPIO_LINE_NAME_MAX + 16)

struct gpio_line_spec {
	char chip[GPIO_LINE_CHIP_MAX];  /* "" when the line is given by name */
	unsigned offset;                /* valid when chip[0] != '\0' */
	char name[GPIO_LINE_NAME_MAX];  /* valid when chip[0] == '\0' */
	bool active_low;
};

/* Pure. Parse one spec; returns 0 or -EINVAL with err naming the text and the expected form. */
int gpio_line_spec_parse(const char *text, struct gpio_line_spec *spec, struct error_info *err);

/* Pure. Parse a comma-separated list into specs[0..max-1]; "" or blanks give *count = 0.
 * Returns 0, -EINVAL (bad item, named with its position) or -E2BIG (more than max). */
int gpio_line_spec_parse_list(const char *text, struct gpio_line_spec *specs, size_t max,
			      size_t *count, struct error_info *err);

/* Pure. Canonical text ("gpiochip0:17:active-low", "GPIO17") for logs and status. */
void gpio_line_spec_format(const struct gpio_line_spec *spec, char *buf, size_t len);

enum gpio_line_edge {
	GPIO_LINE_EDGE_BOTH,    /* disruptors: state follows the line */
	GPIO_LINE_EDGE_RISING,  /* data-ready: only the assert edge matters */
};

struct gpio_line_set;

/* Request every spec as an input with edge events (consumer = the name gpioinfo shows).
 * All or nothing: on failure nothing stays requested, *out is NULL and err names the line,
 * the chip and what to check (the gpio group / DeviceAllow, /dev/gpiochipN, gpioinfo).
 * The initial logical values are read, so gpio_line_set_active() is right before any edge. */
int gpio_line_set_open(struct gpio_line_set **out, const struct gpio_line_spec *specs, size_t count,
		       enum gpio_line_edge edge, const char *consumer, struct error_info *err);

/* Release the lines. Safe on NULL. */
void gpio_line_set_close(struct gpio_line_set *set);

size_t gpio_line_set_count(const struct gpio_line_set *set);

/* Non-blocking event fd of line index (register with EPOLLIN). */
int gpio_line_set_fd(const struct gpio_line_set *set, size_t index);

/* Index of the line owning fd, or -1. */
int gpio_line_set_index_of_fd(const struct gpio_line_set *set, int fd);

/* Drain the pending edge events of line index without blocking and update its state.
 * Returns the number of edges read (0 when none were pending) or a negative errno. Reads at
 * most a bounded batch per call so a chattering line cannot starve the loop; epoll reports the
 * fd readable again if more remain. */
int gpio_line_set_service(struct gpio_line_set *set, size_t index, struct error_info *err);

/* Re-read the logical value of every line (e.g. after a reload). 0 or a negative errno. */
int gpio_line_set_refresh(struct gpio_line_set *set, struct error_info *err);

bool gpio_line_set_active(const struct gpio_line_set *set, size_t index);
bool gpio_line_set_any_active(const struct gpio_line_set *set);
unsigned long gpio_line_set_edges(const struct gpio_line_set *set, size_t index);
const struct gpio_line_spec *gpio_line_set_spec(const struct gpio_line_set *set, size_t index);

/* "libgpiod 1.6.3 (API 1)" style string for probe/status output. */
const char *gpio_lines_library_version(void);

#endif
