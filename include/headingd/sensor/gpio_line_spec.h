/* gpio_line_spec: the text that names a GPIO line in the configuration, parsed by pure
 * functions (no libgpiod, no /dev): the same for every libgpiod version.
 *
 *   "gpiochip0:17"          chip + offset (chip as gpiochipN, /dev/gpiochipN, N or a chip label)
 *   "GPIO17"                a line name, looked up across all chips (Raspberry Pi names lines
 *                           GPIO0..GPIO27 on the header chip)
 *   either + ":active-low"  (or ":active-high", the default): the kernel inverts the line, so
 *                           values and edge types are always logical ("active" = asserted).
 * Lists are comma separated: "GPIO17, gpiochip0:22:active-low".
 * Requesting the lines a spec names is gpio_lines.h's. */
#ifndef HEADINGD_GPIO_LINE_SPEC_H
#define HEADINGD_GPIO_LINE_SPEC_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/error_info.h"

#define GPIO_LINE_NAME_MAX 32   /* the kernel's GPIO_MAX_NAME_SIZE, including the NUL */
#define GPIO_LINE_CHIP_MAX 64
#define GPIO_LINE_OFFSET_MAX 65535u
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

/* Pure. The device node a spec's chip names: the path itself, /dev/gpiochipN for
 * "gpiochipN" or "N"; "" for a chip label (only the opened chips tell which node has it). */
void gpio_line_spec_chip_node(const char *chip, char *buf, size_t len);

#endif
