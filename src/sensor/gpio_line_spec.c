/* gpio_line_spec: line spec parsing and formatting, pure (see gpio_line_spec.h). */
#include "headingd/sensor/gpio_line_spec.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static bool has_space(const char *s, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (isspace((unsigned char)s[i]) || !isprint((unsigned char)s[i]))
			return true;
	return false;
}

static bool all_digits(const char *s, size_t n)
{
	if (n == 0)
		return false;
	for (size_t i = 0; i < n; i++)
		if (!isdigit((unsigned char)s[i]))
			return false;
	return true;
}

static bool suffix_is(const char *s, size_t n, const char *word_dash, const char *word_us)
{
	size_t w = strlen(word_dash);
	return n == w && (strncasecmp(s, word_dash, w) == 0 || strncasecmp(s, word_us, w) == 0);
}

int gpio_line_spec_parse(const char *text, struct gpio_line_spec *spec, struct error_info *err)
{
	static const char form[] = "expected gpiochipN:OFFSET or a line name such as GPIO17, "
				   "optionally followed by :active-low or :active-high";
	memset(spec, 0, sizeof(*spec));
	if (!text)
		text = "";
	while (isspace((unsigned char)*text))
		text++;
	size_t len = strlen(text);
	while (len > 0 && isspace((unsigned char)text[len - 1]))
		len--;
	if (len == 0)
		return error_info_set(err, -EINVAL, "empty GPIO line: %s", form);

	/* Optional polarity suffix. */
	const char *last = memrchr(text, ':', len);
	if (last) {
		const char *word = last + 1;
		size_t wlen = len - (size_t)(word - text);
		if (suffix_is(word, wlen, "active-low", "active_low")) {
			spec->active_low = true;
			len = (size_t)(last - text);
		} else if (suffix_is(word, wlen, "active-high", "active_high")) {
			len = (size_t)(last - text);
		}
	}
	if (len == 0)
		return error_info_set(err, -EINVAL, "GPIO line '%s' names no line: %s", text, form);

	const char *colon = memchr(text, ':', len);
	if (!colon) {
		if (all_digits(text, len))
			return error_info_set(err, -EINVAL,
					      "GPIO line '%.*s' is a bare number: give the chip too "
					      "(gpiochip0:%.*s) or the line name (GPIO%.*s)",
					      (int)len, text, (int)len, text, (int)len, text);
		if (len >= GPIO_LINE_NAME_MAX || has_space(text, len))
			return error_info_set(err, -EINVAL,
					      "GPIO line name '%.*s' is invalid (at most %d printable "
					      "characters, no spaces): %s",
					      (int)len, text, GPIO_LINE_NAME_MAX - 1, form);
		memcpy(spec->name, text, len);
		spec->name[len] = '\0';
		return 0;
	}

	size_t clen = (size_t)(colon - text);
	const char *off = colon + 1;
	size_t olen = len - clen - 1;
	if (memchr(off, ':', olen)) {
		const char *opt = (const char *)memrchr(text, ':', len) + 1;
		return error_info_set(err, -EINVAL, "GPIO line '%.*s': unknown option '%.*s': use :active-low "
				      "or :active-high", (int)len, text, (int)(len - (size_t)(opt - text)), opt);
	}
	if (clen == 0 || clen >= GPIO_LINE_CHIP_MAX || has_space(text, clen))
		return error_info_set(err, -EINVAL, "GPIO line '%.*s': missing or invalid chip before ':': %s",
				      (int)len, text, form);
	if (!all_digits(off, olen) || olen > 5 || strtoul(off, NULL, 10) > GPIO_LINE_OFFSET_MAX)
		return error_info_set(err, -EINVAL,
				      "GPIO line '%.*s': offset '%.*s' is not a line number 0..%u: %s",
				      (int)len, text, (int)olen, off, GPIO_LINE_OFFSET_MAX, form);
	memcpy(spec->chip, text, clen);
	spec->chip[clen] = '\0';
	spec->offset = (unsigned)strtoul(off, NULL, 10);
	return 0;
}

int gpio_line_spec_parse_list(const char *text, struct gpio_line_spec *specs, size_t max,
			      size_t *count, struct error_info *err)
{
	*count = 0;
	if (!text)
		return 0;
	const char *p = text;
	while (isspace((unsigned char)*p))
		p++;
	if (*p == '\0')
		return 0;
	size_t n = 0;
	for (;;) {
		const char *end = strchr(p, ',');
		size_t ilen = end ? (size_t)(end - p) : strlen(p);
		char item[GPIO_LINE_SPEC_TEXT_MAX];
		if (ilen >= sizeof(item))
			return error_info_set(err, -EINVAL, "GPIO line list item %zu is too long", n + 1);
		memcpy(item, p, ilen);
		item[ilen] = '\0';
		if (n >= max)
			return error_info_set(err, -E2BIG, "more than %zu GPIO lines in '%s'", max, text);
		int rc = gpio_line_spec_parse(item, &specs[n], err);
		if (rc < 0) {
			error_info_prefix(err, "GPIO line list item %zu", n + 1);
			return rc;
		}
		n++;
		if (!end)
			break;
		p = end + 1;
	}
	*count = n;
	return 0;
}

void gpio_line_spec_format(const struct gpio_line_spec *spec, char *buf, size_t len)
{
	if (spec->chip[0])
		snprintf(buf, len, "%s:%u%s", spec->chip, spec->offset, spec->active_low ? ":active-low" : "");
	else
		snprintf(buf, len, "%s%s", spec->name, spec->active_low ? ":active-low" : "");
}

void gpio_line_spec_chip_node(const char *chip, char *buf, size_t len)
{
	if (chip[0] == '/')
		snprintf(buf, len, "%s", chip);
	else if (all_digits(chip, strlen(chip)))
		snprintf(buf, len, "/dev/gpiochip%s", chip);
	else if (strncmp(chip, "gpiochip", 8) == 0)
		snprintf(buf, len, "/dev/%s", chip);
	else if (len > 0)
		buf[0] = '\0';
}
