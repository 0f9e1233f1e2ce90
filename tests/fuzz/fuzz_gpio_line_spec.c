/* fuzz_gpio_line_spec: gpio_line_spec_parse and gpio_line_spec_parse_list over any text
 * (the drdy_line and [disruptors] values of the configuration).
 *
 * Properties besides memory safety: 0 or -EINVAL (the list also -E2BIG) with a message; a
 * parsed spec is either a chip with an offset in range or a line name, each terminated in
 * its buffer; its canonical text (gpio_line_spec_format) parses back to the same spec; and
 * a list never reports more lines than it was given room for. */
#include <errno.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/sensor/gpio_line_spec.h"
#include "headingd/sensor/gpio_lines.h"

static bool same_spec(const struct gpio_line_spec *a, const struct gpio_line_spec *b)
{
	return strcmp(a->chip, b->chip) == 0 && strcmp(a->name, b->name) == 0 && a->active_low == b->active_low &&
	       (a->chip[0] == '\0' || a->offset == b->offset);
}

static void check_spec(const struct gpio_line_spec *spec)
{
	struct gpio_line_spec again;
	struct error_info err;
	char text[GPIO_LINE_SPEC_TEXT_MAX + 16];
	int rc;

	FUZZ_REQUIRE(strnlen(spec->chip, sizeof(spec->chip)) < sizeof(spec->chip), "chip not terminated");
	FUZZ_REQUIRE(strnlen(spec->name, sizeof(spec->name)) < sizeof(spec->name), "name not terminated");
	FUZZ_REQUIRE((spec->chip[0] != '\0') != (spec->name[0] != '\0'), "exactly one of chip and name");
	if (spec->chip[0])
		FUZZ_REQUIRE(spec->offset <= GPIO_LINE_OFFSET_MAX, "offset %u", spec->offset);
	gpio_line_spec_format(spec, text, sizeof(text));
	FUZZ_REQUIRE(strlen(text) < GPIO_LINE_SPEC_TEXT_MAX, "canonical text too long: %s", text);
	rc = gpio_line_spec_parse(text, &again, &err);
	FUZZ_REQUIRE(rc == 0, "canonical text '%s' does not parse: %s", text, err.text);
	FUZZ_REQUIRE(same_spec(spec, &again), "'%s' parses to another spec", text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct gpio_line_spec spec, specs[GPIO_LINES_MAX + 1];
	struct error_info err;
	char *text = fuzz_cstring(data, size);
	size_t count = 99, room;
	int rc;

	rc = gpio_line_spec_parse(text, &spec, &err);
	FUZZ_REQUIRE(rc == 0 || (rc == -EINVAL && err.code == rc && err.text[0] != '\0'), "rc %d", rc);
	FUZZ_NOTE("spec: %s", rc == 0 ? "accepted" : err.text);
	if (rc == 0)
		check_spec(&spec);

	/* Room for fewer lines than the array holds, so an overrun would land in checked memory. */
	room = size > 0 ? data[0] % (GPIO_LINES_MAX + 1) : GPIO_LINES_MAX;
	memset(specs, 0x5a, sizeof(specs));
	rc = gpio_line_spec_parse_list(text, specs, room, &count, &err);
	FUZZ_REQUIRE(rc == 0 || ((rc == -EINVAL || rc == -E2BIG) && err.code == rc && err.text[0] != '\0'), "list rc %d",
		     rc);
	if (rc == 0) {
		FUZZ_REQUIRE(count <= room, "%zu lines in room for %zu", count, room);
		for (size_t i = 0; i < count; i++)
			check_spec(&specs[i]);
	}
	for (size_t i = room; i <= GPIO_LINES_MAX; i++) {
		const unsigned char *b = (const unsigned char *)&specs[i];

		for (size_t k = 0; k < sizeof(specs[i]); k++)
			FUZZ_REQUIRE(b[k] == 0x5a, "list wrote past its room of %zu", room);
	}
	free(text);
	return 0;
}
