/* gpio_lines: all of headingd's GPIO line access.
 *
 * Two uses: disruptor inputs (a motor or solenoid is energised: both edges, the current
 * logical state drives the disruptor gate) and the sensor's data-ready line (rising edges
 * wake the loop instead of a timer). Each requested line has its own event fd for epoll; the
 * loop calls gpio_line_set_service() when one is readable. Nothing here blocks.
 *
 * Lines are named by specs (gpio_line_spec.h: "gpiochip0:17", "GPIO17", ":active-low"); values
 * and edge types here are logical ("active" = asserted), the kernel inverting active-low lines.
 *
 * Library versions: libgpiod 1.6 (Debian bookworm, Raspberry Pi OS bookworm) and 2.x are both
 * supported at build time: src/sensor/gpio_line_set.c is the same for both, and
 * src/sensor/CMakeLists.txt adds the backend for the major version pkg-config finds
 * (gpio_line_handle_v1.c or gpio_line_handle_v2.c). The CI machine builds and tests 1.6;
 * tools/scripts/check-gpiod2.sh builds 2.x. Neither path's line I/O can be exercised there (no
 * /dev/gpiochip*): the unit tests cover parsing and the error paths, the qemu VM test the lines. */
#ifndef HEADINGD_GPIO_LINES_H
#define HEADINGD_GPIO_LINES_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"
#include "headingd/sensor/gpio_line_spec.h"

#define GPIO_LINES_MAX 8        /* lines per set: more disruptors than this is a wiring question */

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
