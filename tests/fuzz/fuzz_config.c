/* fuzz_config: config_load_string over any text (the daemon's INI file).
 *
 * Properties besides memory safety: the result is 0 or -EINVAL and an error always carries a
 * message; after a successful load every key in the table holds a value its row allows (a
 * number in its range or among its choices, finite; a string terminated inside its buffer),
 * or its default; and the counted arrays stay within their bounds. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/config/config.h"

static bool number_allowed(const struct config_key *key, double v)
{
	if (!isfinite(v))
		return false;
	if (key->choices) {
		for (size_t i = 0; i < key->choice_count; i++)
			if (v == key->choices[i])
				return true;
		return false;
	}
	return v >= key->min && v <= key->max;
}

static void check_key(const struct config_key *key, const struct headingd_config *cfg,
		      const struct headingd_config *defaults)
{
	const char *at = (const char *)cfg + key->offset;
	const char *def = (const char *)defaults + key->offset;
	double v;

	switch (key->type) {
	case CONFIG_TYPE_INT: {
		int i, d;

		memcpy(&i, at, sizeof(i));
		memcpy(&d, def, sizeof(d));
		FUZZ_REQUIRE(i == d || number_allowed(key, i), "[%s] %s = %d", key->section, key->name, i);
		break;
	}
	case CONFIG_TYPE_DOUBLE: {
		double d;

		memcpy(&v, at, sizeof(v));
		memcpy(&d, def, sizeof(d));
		FUZZ_REQUIRE(memcmp(&v, &d, sizeof(v)) == 0 || number_allowed(key, v), "[%s] %s = %g", key->section,
			     key->name, v);
		break;
	}
	case CONFIG_TYPE_DOUBLES:
		if (memcmp(at, def, key->size * sizeof(double)) == 0)
			break;
		for (size_t i = 0; i < key->size; i++) {
			memcpy(&v, at + i * sizeof(double), sizeof(v));
			FUZZ_REQUIRE(number_allowed(key, v), "[%s] %s[%zu] = %g", key->section, key->name, i, v);
		}
		break;
	case CONFIG_TYPE_STRING: {
		size_t n = strnlen(at, key->size);

		FUZZ_REQUIRE(n < key->size, "[%s] %s is not terminated in its %zu bytes", key->section, key->name,
			     key->size);
		FUZZ_REQUIRE(!key->nonempty || n > 0 || def[0] == '\0', "[%s] %s is empty", key->section, key->name);
		break;
	}
	case CONFIG_TYPE_BOOL:
	case CONFIG_TYPE_OCTAL:
	case CONFIG_TYPE_UINT64:
	case CONFIG_TYPE_CUSTOM:
		break;
	}
}

static void check_line(const struct config_gpio_line *line)
{
	const struct gpio_line_spec *spec = &line->spec;

	FUZZ_REQUIRE(strnlen(spec->chip, sizeof(spec->chip)) < sizeof(spec->chip), "gpio chip not terminated");
	FUZZ_REQUIRE(strnlen(spec->name, sizeof(spec->name)) < sizeof(spec->name), "gpio name not terminated");
	if (line->configured)
		FUZZ_REQUIRE((spec->chip[0] != '\0') != (spec->name[0] != '\0'),
			     "a configured line has exactly one of chip ('%s') and name ('%s')", spec->chip, spec->name);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct headingd_config cfg, defaults;
	struct error_info err;
	char *text = fuzz_cstring(data, size);
	int rc = config_load_string(text, "fuzz.conf", &cfg, &err);

	FUZZ_REQUIRE(rc == 0 || rc == -EINVAL, "rc %d", rc);
	FUZZ_NOTE("%s", rc == 0 ? "accepted" : err.text);
	FUZZ_REQUIRE(strnlen(err.text, sizeof(err.text)) < sizeof(err.text), "error text not terminated");
	if (rc != 0) {
		FUZZ_REQUIRE(err.code == rc && err.text[0] != '\0', "failure without a message (code %d)", err.code);
		FUZZ_REQUIRE(strncmp(err.text, "fuzz.conf", 9) == 0, "message does not name the file: %s", err.text);
	} else {
		config_defaults(&defaults);
		for (size_t i = 0; i < config_key_count(); i++)
			check_key(config_key_at(i), &cfg, &defaults);
		FUZZ_REQUIRE(cfg.disruptor_count <= CONFIG_DISRUPTORS_MAX, "%zu disruptors", cfg.disruptor_count);
		for (size_t i = 0; i < cfg.disruptor_count; i++) {
			FUZZ_REQUIRE(cfg.disruptors[i].name[0] != '\0' &&
					     strnlen(cfg.disruptors[i].name, CONFIG_NAME_MAX) < CONFIG_NAME_MAX,
				     "disruptor %zu name", i);
			FUZZ_REQUIRE(cfg.disruptors[i].line.configured, "disruptor %zu has no line", i);
			check_line(&cfg.disruptors[i].line);
		}
		check_line(&cfg.sensor.drdy);
		FUZZ_REQUIRE(cfg.location.has_location ? isfinite(cfg.location.latitude_deg) &&
							 isfinite(cfg.location.longitude_deg)
						       : true,
			     "location not finite");
	}
	free(text);
	return 0;
}
