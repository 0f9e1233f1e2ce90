/* gpio_lines: line spec parsing (pure) and libgpiod line access, for libgpiod 1.6 and 2.x.
 * See include/headingd/sensor/gpio_lines.h. */
#include "headingd/sensor/gpio_lines.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include <gpiod.h>

/* Which libgpiod API: the build may say (pkg-config major version); otherwise only the 1.x
 * header defines GPIOD_LINE_BULK_MAX_LINES (2.x dropped the bulk objects). */
#if defined(HEADINGD_GPIOD_API_MAJOR)
#define GPIO_LINES_API HEADINGD_GPIOD_API_MAJOR
#elif defined(GPIOD_LINE_BULK_MAX_LINES)
#define GPIO_LINES_API 1
#else
#define GPIO_LINES_API 2
#endif

/* ---------------------------------------------------------------- parsing (pure) */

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

/* ---------------------------------------------------------------- line access */

#define GPIO_EVENT_BATCH 16
#define GPIO_SERVICE_MAX_BATCHES 4

struct gpio_line {
	struct gpio_line_spec spec;
	int fd;
	bool active;
	unsigned long edges;
	struct gpiod_chip *chip;
#if GPIO_LINES_API >= 2
	struct gpiod_line_request *request;
	unsigned offset;
#else
	struct gpiod_line *line;
#endif
};

struct gpio_line_set {
	size_t count;
	enum gpio_line_edge edge;
	struct gpio_line lines[GPIO_LINES_MAX];
#if GPIO_LINES_API >= 2
	struct gpiod_edge_event_buffer *buffer;
#endif
};

/* The device node a chip spec refers to, for messages (labels have none until opened). */
static void chip_device_hint(const char *chip, char *buf, size_t len)
{
	if (chip[0] == '/')
		snprintf(buf, len, "%s", chip);
	else if (all_digits(chip, strlen(chip)))
		snprintf(buf, len, "/dev/gpiochip%s", chip);
	else if (strncmp(chip, "gpiochip", 8) == 0)
		snprintf(buf, len, "/dev/%s", chip);
	else
		snprintf(buf, len, "the chip labelled '%s'", chip);
}

static int chip_open_error(const char *what, const char *chip, int code, struct error_info *err)
{
	char dev[GPIO_LINE_CHIP_MAX + 32];
	chip_device_hint(chip, dev, sizeof(dev));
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

static int neg_errno(void)
{
	return errno > 0 ? -errno : -EIO;
}

#if GPIO_LINES_API >= 2

/* Open a chip named the way gpiod 1.x's gpiod_chip_open_lookup accepts: path, gpiochipN, N or
 * label (2.x only opens paths, so labels are found by scanning /dev). */
static struct gpiod_chip *chip_open_any(const char *chip)
{
	char path[GPIO_LINE_CHIP_MAX + 16];
	if (chip[0] == '/' || strncmp(chip, "gpiochip", 8) == 0 || all_digits(chip, strlen(chip))) {
		chip_device_hint(chip, path, sizeof(path));
		return gpiod_chip_open(path);
	}
	DIR *dir = opendir("/dev");
	if (!dir)
		return NULL;
	struct gpiod_chip *found = NULL;
	struct dirent *de;
	while (!found && (de = readdir(dir)) != NULL) {
		if (strncmp(de->d_name, "gpiochip", 8) != 0)
			continue;
		snprintf(path, sizeof(path), "/dev/%.40s", de->d_name);
		struct gpiod_chip *c = gpiod_chip_open(path);
		if (!c)
			continue;
		struct gpiod_chip_info *info = gpiod_chip_get_info(c);
		if (info && strcmp(gpiod_chip_info_get_label(info), chip) == 0)
			found = c;
		else
			gpiod_chip_close(c);
		if (info)
			gpiod_chip_info_free(info);
	}
	closedir(dir);
	errno = found ? 0 : ENOENT;
	return found;
}

/* Line name -> chip and offset across every /dev/gpiochip*. */
static struct gpiod_chip *line_find(const char *name, unsigned *offset)
{
	DIR *dir = opendir("/dev");
	if (!dir)
		return NULL;
	struct gpiod_chip *found = NULL;
	struct dirent *de;
	char path[64];
	while (!found && (de = readdir(dir)) != NULL) {
		if (strncmp(de->d_name, "gpiochip", 8) != 0)
			continue;
		snprintf(path, sizeof(path), "/dev/%.40s", de->d_name);
		struct gpiod_chip *c = gpiod_chip_open(path);
		if (!c)
			continue;
		int off = gpiod_chip_get_line_offset_from_name(c, name);
		if (off >= 0) {
			*offset = (unsigned)off;
			found = c;
		} else {
			gpiod_chip_close(c);
		}
	}
	closedir(dir);
	errno = found ? 0 : ENOENT;
	return found;
}

static int line_request(struct gpio_line *l, enum gpio_line_edge edge, const char *consumer)
{
	struct gpiod_line_settings *settings = gpiod_line_settings_new();
	struct gpiod_line_config *lcfg = gpiod_line_config_new();
	struct gpiod_request_config *rcfg = gpiod_request_config_new();
	int rc = -ENOMEM;
	if (settings && lcfg && rcfg) {
		gpiod_line_settings_set_direction(settings, GPIOD_LINE_DIRECTION_INPUT);
		gpiod_line_settings_set_edge_detection(settings, edge == GPIO_LINE_EDGE_RISING ?
								 GPIOD_LINE_EDGE_RISING : GPIOD_LINE_EDGE_BOTH);
		gpiod_line_settings_set_active_low(settings, l->spec.active_low);
		gpiod_request_config_set_consumer(rcfg, consumer);
		rc = gpiod_line_config_add_line_settings(lcfg, &l->offset, 1, settings) < 0 ? neg_errno() : 0;
		if (rc == 0) {
			l->request = gpiod_chip_request_lines(l->chip, rcfg, lcfg);
			rc = l->request ? 0 : neg_errno();
		}
	}
	gpiod_request_config_free(rcfg);
	gpiod_line_config_free(lcfg);
	gpiod_line_settings_free(settings);
	if (rc == 0)
		l->fd = gpiod_line_request_get_fd(l->request);
	return rc;
}

static int line_value(struct gpio_line *l)
{
	int v = (int)gpiod_line_request_get_value(l->request, l->offset);
	return v < 0 ? neg_errno() : v;
}

static void line_release(struct gpio_line *l)
{
	if (l->request)
		gpiod_line_request_release(l->request);
	if (l->chip)
		gpiod_chip_close(l->chip);
	l->request = NULL;
	l->chip = NULL;
}

/* One batch of events: returns the count (0 none pending) or a negative errno. */
static int line_read_batch(struct gpio_line_set *set, struct gpio_line *l)
{
	int n = gpiod_line_request_read_edge_events(l->request, set->buffer, GPIO_EVENT_BATCH);
	if (n < 0)
		return errno == EAGAIN ? 0 : neg_errno();
	for (int i = 0; i < n; i++) {
		struct gpiod_edge_event *ev = gpiod_edge_event_buffer_get_event(set->buffer, (unsigned long)i);
		l->active = gpiod_edge_event_get_event_type(ev) == GPIOD_EDGE_EVENT_RISING_EDGE;
	}
	return n;
}

const char *gpio_lines_library_version(void)
{
	static char text[64];
	snprintf(text, sizeof(text), "libgpiod %s (API 2)", gpiod_api_version());
	return text;
}

#else /* libgpiod 1.x */

static struct gpiod_chip *chip_open_any(const char *chip)
{
	/* 1.x resolves path, gpiochipN, N and label itself. */
	return gpiod_chip_open_lookup(chip);
}

static int line_request(struct gpio_line *l, enum gpio_line_edge edge, const char *consumer)
{
	int flags = l->spec.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
	int rc = edge == GPIO_LINE_EDGE_RISING ?
			 gpiod_line_request_rising_edge_events_flags(l->line, consumer, flags) :
			 gpiod_line_request_both_edges_events_flags(l->line, consumer, flags);
	if (rc < 0)
		return neg_errno();
	l->fd = gpiod_line_event_get_fd(l->line);
	return l->fd < 0 ? neg_errno() : 0;
}

static int line_value(struct gpio_line *l)
{
	int v = gpiod_line_get_value(l->line);
	return v < 0 ? neg_errno() : v;
}

static void line_release(struct gpio_line *l)
{
	if (l->line)
		gpiod_line_release(l->line);
	if (l->chip)
		gpiod_chip_close(l->chip);
	l->line = NULL;
	l->chip = NULL;
}

static int line_read_batch(struct gpio_line_set *set, struct gpio_line *l)
{
	(void)set;
	struct gpiod_line_event events[GPIO_EVENT_BATCH];
	int n = gpiod_line_event_read_fd_multiple(l->fd, events, GPIO_EVENT_BATCH);
	if (n < 0)
		return errno == EAGAIN ? 0 : neg_errno();
	for (int i = 0; i < n; i++)
		l->active = events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
	return n;
}

const char *gpio_lines_library_version(void)
{
	static char text[64];
	snprintf(text, sizeof(text), "libgpiod %s (API 1)", gpiod_version_string());
	return text;
}

#endif

/* Chip + line for one spec: by chip and offset, or by name across chips. */
static int line_locate(struct gpio_line *l, const char *what, struct error_info *err)
{
	if (l->spec.chip[0]) {
		errno = 0;
		l->chip = chip_open_any(l->spec.chip);
		if (!l->chip)
			return chip_open_error(what, l->spec.chip, errno ? -errno : -ENOENT, err);
#if GPIO_LINES_API >= 2
		l->offset = l->spec.offset;
		return 0;
#else
		l->line = gpiod_chip_get_line(l->chip, l->spec.offset);
		if (!l->line)
			return error_info_set(err, -EINVAL, "GPIO line %s: %s has no line %u (it has %u): "
					      "check the offset with gpioinfo %s", what, l->spec.chip,
					      l->spec.offset, gpiod_chip_num_lines(l->chip), l->spec.chip);
		return 0;
#endif
	}
	errno = 0;
#if GPIO_LINES_API >= 2
	l->chip = line_find(l->spec.name, &l->offset);
	if (!l->chip)
		return name_lookup_error(what, l->spec.name, errno ? -errno : -ENOENT, err);
#else
	l->line = gpiod_line_find(l->spec.name);
	if (!l->line)
		return name_lookup_error(what, l->spec.name, errno ? -errno : -ENOENT, err);
	l->chip = gpiod_line_get_chip(l->line);
#endif
	return 0;
}

int gpio_line_set_open(struct gpio_line_set **out, const struct gpio_line_spec *specs, size_t count,
		       enum gpio_line_edge edge, const char *consumer, struct error_info *err)
{
	*out = NULL;
	if (count > GPIO_LINES_MAX)
		return error_info_set(err, -E2BIG, "%zu GPIO lines requested; at most %d", count, GPIO_LINES_MAX);
	struct gpio_line_set *set = calloc(1, sizeof(*set));
	if (!set)
		return error_info_set(err, -ENOMEM, "out of memory for GPIO lines");
	set->edge = edge;
#if GPIO_LINES_API >= 2
	set->buffer = gpiod_edge_event_buffer_new(GPIO_EVENT_BATCH);
	if (!set->buffer) {
		free(set);
		return error_info_set(err, -ENOMEM, "out of memory for GPIO events");
	}
#endif
	int rc = 0;
	for (size_t i = 0; i < count && rc == 0; i++) {
		struct gpio_line *l = &set->lines[i];
		l->spec = specs[i];
		l->fd = -1;
		set->count = i + 1;
		char what[GPIO_LINE_SPEC_TEXT_MAX];
		gpio_line_spec_format(&l->spec, what, sizeof(what));
		rc = line_locate(l, what, err);
		if (rc == 0) {
			rc = line_request(l, edge, consumer ? consumer : "headingd");
			if (rc < 0)
				request_error(what, rc, err);
		}
		/* The loop must never block in read(): events are drained until EAGAIN. */
		if (rc == 0 && fcntl(l->fd, F_SETFL, fcntl(l->fd, F_GETFL) | O_NONBLOCK) < 0)
			rc = error_info_set(err, neg_errno(), "GPIO line %s: cannot make its event fd "
					    "non-blocking: %s", what, strerror(errno));
		if (rc == 0) {
			int v = line_value(l);
			if (v < 0)
				rc = error_info_set(err, v, "GPIO line %s: reading its value failed: %s", what,
						    strerror(-v));
			l->active = v > 0;
		}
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
		line_release(&set->lines[i]);
#if GPIO_LINES_API >= 2
	gpiod_edge_event_buffer_free(set->buffer);
#endif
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
	if (!set || index >= set->count)
		return error_info_set(err, -EINVAL, "no GPIO line %zu in this set", index);
	struct gpio_line *l = &set->lines[index];
	int total = 0;
	for (int b = 0; b < GPIO_SERVICE_MAX_BATCHES; b++) {
		int n = line_read_batch(set, l);
		if (n < 0) {
			char what[GPIO_LINE_SPEC_TEXT_MAX];
			gpio_line_spec_format(&l->spec, what, sizeof(what));
			return error_info_set(err, n, "GPIO line %s: reading edge events failed: %s", what,
					      strerror(-n));
		}
		total += n;
		l->edges += (unsigned long)n;
		if (n < GPIO_EVENT_BATCH)
			break;
	}
	return total;
}

int gpio_line_set_refresh(struct gpio_line_set *set, struct error_info *err)
{
	for (size_t i = 0; set && i < set->count; i++) {
		int v = line_value(&set->lines[i]);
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
