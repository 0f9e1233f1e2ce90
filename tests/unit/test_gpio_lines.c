/* test_gpio_lines: the pure line-spec parser (valid and invalid forms, polarity, lists,
 * canonical formatting) and the open error paths that can be reached without GPIO hardware:
 * a missing chip and an unknown line name must fail cleanly with messages naming the line,
 * the chip and what to check. No /dev/gpiochip* is needed (none exists on the CI machine, so
 * the edge-event path itself is untested here; see gpio_lines.h). */
#include <errno.h>
#include <string.h>

#include "check.h"
#include "headingd/sensor/gpio_line_spec.h"
#include "headingd/sensor/gpio_lines.h"

static void expect_chip(const char *text, const char *chip, unsigned offset, bool active_low)
{
	struct gpio_line_spec s;
	struct error_info err;
	error_info_clear(&err);
	int rc = gpio_line_spec_parse(text, &s, &err);
	CHECK_MSG(rc == 0, "'%s' rejected: %s", text, err.text);
	CHECK_MSG(strcmp(s.chip, chip) == 0, "'%s': chip '%s', want '%s'", text, s.chip, chip);
	CHECK_INT_EQ(s.offset, offset);
	CHECK(s.name[0] == '\0');
	CHECK_MSG(s.active_low == active_low, "'%s': active_low %d", text, s.active_low);
}

static void expect_name(const char *text, const char *name, bool active_low)
{
	struct gpio_line_spec s;
	struct error_info err;
	error_info_clear(&err);
	int rc = gpio_line_spec_parse(text, &s, &err);
	CHECK_MSG(rc == 0, "'%s' rejected: %s", text, err.text);
	CHECK_MSG(strcmp(s.name, name) == 0, "'%s': name '%s', want '%s'", text, s.name, name);
	CHECK(s.chip[0] == '\0');
	CHECK_MSG(s.active_low == active_low, "'%s': active_low %d", text, s.active_low);
}

/* Must fail with -EINVAL and a message containing `hint`. */
static void expect_bad(const char *text, const char *hint)
{
	struct gpio_line_spec s;
	struct error_info err;
	error_info_clear(&err);
	int rc = gpio_line_spec_parse(text, &s, &err);
	CHECK_MSG(rc == -EINVAL, "'%s' accepted (rc %d)", text ? text : "(null)", rc);
	CHECK_INT_EQ(err.code, -EINVAL);
	CHECK_MSG(strstr(err.text, hint) != NULL, "'%s': message '%s' lacks '%s'", text ? text : "(null)",
		  err.text, hint);
}

static void test_parse(void)
{
	expect_chip("gpiochip0:17", "gpiochip0", 17, false);
	expect_chip("gpiochip4:0", "gpiochip4", 0, false);
	expect_chip("/dev/gpiochip0:27", "/dev/gpiochip0", 27, false);
	expect_chip("0:5", "0", 5, false);
	expect_chip("pinctrl-bcm2711:22:active-low", "pinctrl-bcm2711", 22, true);
	expect_chip("  gpiochip0:65535 ", "gpiochip0", 65535, false);
	expect_chip("gpiochip0:17:active-high", "gpiochip0", 17, false);
	expect_chip("gpiochip0:17:ACTIVE_LOW", "gpiochip0", 17, true);
	expect_name("GPIO17", "GPIO17", false);
	expect_name("GPIO17:active-low", "GPIO17", true);
	expect_name("\tID_SD:active-high", "ID_SD", false);
	expect_name("MOTOR_EN", "MOTOR_EN", false);
	expect_name("abcdefghijklmnopqrstuvwxyz01234", "abcdefghijklmnopqrstuvwxyz01234", false); /* 31 */

	expect_bad("", "empty");
	expect_bad("   ", "empty");
	expect_bad(NULL, "empty");
	expect_bad("17", "bare number");
	expect_bad("17", "gpiochip0:17");
	expect_bad(":17", "chip");
	expect_bad("gpiochip0:", "offset");
	expect_bad("gpiochip0:x1", "offset");
	expect_bad("gpiochip0:-1", "offset");
	expect_bad("gpiochip0:65536", "offset");
	expect_bad("gpiochip0:1234567", "offset");
	expect_bad("gpiochip0:17:pullup", "unknown option 'pullup'");
	expect_bad("GPIO 17", "invalid");
	expect_bad("abcdefghijklmnopqrstuvwxyz012345", "invalid"); /* 32 > kernel limit */
	expect_bad(":active-low", "names no line");
	expect_bad("gpio chip0:3", "chip");
}

static void test_list_and_format(void)
{
	struct gpio_line_spec specs[3];
	size_t n = 99;
	struct error_info err;
	error_info_clear(&err);
	CHECK_INT_EQ(gpio_line_spec_parse_list("GPIO17, gpiochip0:22:active-low ,MOTOR", specs, 3, &n, &err), 0);
	CHECK_INT_EQ(n, 3);
	CHECK(strcmp(specs[0].name, "GPIO17") == 0 && !specs[0].active_low);
	CHECK(strcmp(specs[1].chip, "gpiochip0") == 0 && specs[1].offset == 22 && specs[1].active_low);
	CHECK(strcmp(specs[2].name, "MOTOR") == 0);

	n = 99;
	CHECK_INT_EQ(gpio_line_spec_parse_list("", specs, 3, &n, &err), 0);
	CHECK_INT_EQ(n, 0);
	CHECK_INT_EQ(gpio_line_spec_parse_list("  ", specs, 3, &n, &err), 0);
	CHECK_INT_EQ(n, 0);
	CHECK_INT_EQ(gpio_line_spec_parse_list(NULL, specs, 3, &n, &err), 0);
	CHECK_INT_EQ(n, 0);

	CHECK_INT_EQ(gpio_line_spec_parse_list("GPIO1,,GPIO2", specs, 3, &n, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "item 2") && strstr(err.text, "empty"), "%s", err.text);
	CHECK_INT_EQ(n, 0);
	CHECK_INT_EQ(gpio_line_spec_parse_list("GPIO1,GPIO2,GPIO3,GPIO4", specs, 3, &n, &err), -E2BIG);
	CHECK_MSG(strstr(err.text, "more than 3") != NULL, "%s", err.text);
	CHECK_INT_EQ(gpio_line_spec_parse_list("GPIO1, gpiochip0:x", specs, 3, &n, &err), -EINVAL);
	CHECK_MSG(strstr(err.text, "item 2") && strstr(err.text, "gpiochip0:x"), "%s", err.text);

	/* format is the canonical form and parses back to the same spec. */
	const char *texts[] = { "gpiochip0:17", "GPIO5:active-low", "/dev/gpiochip1:3:active-low", "X" };
	for (size_t i = 0; i < sizeof(texts) / sizeof(texts[0]); i++) {
		struct gpio_line_spec a, b;
		char buf[GPIO_LINE_SPEC_TEXT_MAX];
		CHECK_INT_EQ(gpio_line_spec_parse(texts[i], &a, NULL), 0);
		gpio_line_spec_format(&a, buf, sizeof(buf));
		CHECK_MSG(strcmp(buf, texts[i]) == 0, "format '%s' -> '%s'", texts[i], buf);
		CHECK_INT_EQ(gpio_line_spec_parse(buf, &b, NULL), 0);
		CHECK(memcmp(&a, &b, sizeof(a)) == 0);
	}
	struct gpio_line_spec hi;
	char buf[GPIO_LINE_SPEC_TEXT_MAX];
	gpio_line_spec_parse("gpiochip0:4:active-high", &hi, NULL);
	gpio_line_spec_format(&hi, buf, sizeof(buf));
	CHECK(strcmp(buf, "gpiochip0:4") == 0);
}

static void test_open_errors(void)
{
	struct gpio_line_spec spec;
	struct error_info err;
	struct gpio_line_set *set = (struct gpio_line_set *)&spec; /* must be reset to NULL */

	/* A chip that cannot exist on any machine. */
	CHECK_INT_EQ(gpio_line_spec_parse("gpiochip977:3", &spec, NULL), 0);
	error_info_clear(&err);
	int rc = gpio_line_set_open(&set, &spec, 1, GPIO_LINE_EDGE_BOTH, "headingd-test", &err);
	CHECK(rc < 0);
	CHECK(set == NULL);
	CHECK_INT_EQ(err.code, rc);
	CHECK_MSG(strstr(err.text, "gpiochip977:3") && strstr(err.text, "/dev/gpiochip977") &&
			  strstr(err.text, "gpio group"),
		  "message: %s", err.text);

	/* Second line bad: all or nothing, first stays unrequested. */
	struct gpio_line_spec two[2];
	CHECK_INT_EQ(gpio_line_spec_parse_list("gpiochip976:1, gpiochip977:2:active-low", two, 2, &(size_t){ 0 },
					       NULL), 0);
	set = NULL;
	rc = gpio_line_set_open(&set, two, 2, GPIO_LINE_EDGE_RISING, NULL, &err);
	CHECK(rc < 0 && set == NULL);

	/* By path, naming the device node. */
	CHECK_INT_EQ(gpio_line_spec_parse("/dev/gpiochip977:0", &spec, NULL), 0);
	rc = gpio_line_set_open(&set, &spec, 1, GPIO_LINE_EDGE_RISING, NULL, &err);
	CHECK(rc < 0 && set == NULL);
	CHECK_MSG(strstr(err.text, "/dev/gpiochip977") != NULL, "message: %s", err.text);

	/* A line name nobody has. */
	CHECK_INT_EQ(gpio_line_spec_parse("HEADINGD_NO_SUCH_LINE", &spec, NULL), 0);
	rc = gpio_line_set_open(&set, &spec, 1, GPIO_LINE_EDGE_BOTH, NULL, &err);
	CHECK(rc < 0 && set == NULL);
	CHECK_MSG(strstr(err.text, "HEADINGD_NO_SUCH_LINE") && strstr(err.text, "gpioinfo") &&
			  strstr(err.text, "gpiochip0:17"),
		  "message: %s", err.text);

	/* Too many lines. */
	struct gpio_line_spec many[GPIO_LINES_MAX + 1];
	memset(many, 0, sizeof(many));
	rc = gpio_line_set_open(&set, many, GPIO_LINES_MAX + 1, GPIO_LINE_EDGE_BOTH, NULL, &err);
	CHECK_INT_EQ(rc, -E2BIG);

	/* An empty set is valid (no disruptors configured) and inert. */
	rc = gpio_line_set_open(&set, NULL, 0, GPIO_LINE_EDGE_BOTH, NULL, &err);
	CHECK_INT_EQ(rc, 0);
	CHECK(set != NULL);
	CHECK_INT_EQ(gpio_line_set_count(set), 0);
	CHECK(!gpio_line_set_any_active(set));
	CHECK_INT_EQ(gpio_line_set_fd(set, 0), -1);
	CHECK_INT_EQ(gpio_line_set_index_of_fd(set, 0), -1);
	CHECK(gpio_line_set_service(set, 0, &err) == -EINVAL);
	CHECK_INT_EQ(gpio_line_set_refresh(set, &err), 0);
	gpio_line_set_close(set);
	gpio_line_set_close(NULL);

	CHECK(strstr(gpio_lines_library_version(), "libgpiod") != NULL);
}

int main(void)
{
	test_parse();
	test_list_and_format();
	test_open_errors();
	return check_exit();
}
