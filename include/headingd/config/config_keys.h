/* config_keys: the table of every configuration key (section, name, type, valid range and
 * where it lands in struct headingd_config), and the parsing of one key's value by that row.
 * The table knows nothing of files or INI syntax: the loader (config.h) walks it, and so do
 * the tests and documentation checks. */
#ifndef HEADINGD_CONFIG_KEYS_H
#define HEADINGD_CONFIG_KEYS_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/config/config_settings.h"

enum config_type {
	CONFIG_TYPE_BOOL,
	CONFIG_TYPE_INT,       /* int; in [min, max], or one of choices when given */
	CONFIG_TYPE_OCTAL,     /* unsigned, written in octal (0660) */
	CONFIG_TYPE_UINT64,
	CONFIG_TYPE_DOUBLE,    /* double; in [min, max], or one of choices when given */
	CONFIG_TYPE_DOUBLES,   /* size numbers (double[size]), comma- or blank-separated */
	CONFIG_TYPE_STRING,
	CONFIG_TYPE_CUSTOM,    /* parsed by the key's parse function */
};

struct config_key;
/* Custom parser: 0, or -EINVAL with a reason in why ("'x' is not an axis"). */
typedef int (*config_parse_fn)(const struct config_key *key, const char *value, void *dst, char *why,
			       size_t why_len);

struct config_key {
	const char *section;
	const char *name;
	enum config_type type;
	size_t offset;            /* of the destination in struct headingd_config */
	size_t size;              /* STRING: buffer size; DOUBLES: number count; else 0 */
	double min, max;          /* numeric range (each number for DOUBLES), inclusive */
	const double *choices;    /* INT/DOUBLE: the allowed values (NULL = any in range) */
	size_t choice_count;
	bool nonempty;            /* STRING: "" is refused */
	config_parse_fn parse;    /* CUSTOM */
	const char *valid;        /* CUSTOM/STRING: what is valid, for messages */
};

/* The table: config_key_count() rows. Sections appear in file order. */
size_t config_key_count(void);
const struct config_key *config_key_at(size_t index);
/* NULL when unknown. */
const struct config_key *config_key_find(const char *section, const char *name);
/* "sensor", "sim", ... (NULL-terminated list); [disruptors] has free key names. */
const char *const *config_section_names(void);

/* Describe a key's valid values into buf ("a number from 1 to 400", "true or false"). */
void config_key_describe(const struct config_key *key, char *buf, size_t len);

/* Parse value as key says and store it at the key's place in cfg. 0, or -EINVAL with the
 * reason in why ("'x' is not a number", "5 is out of range"); cfg is untouched then. */
int config_key_parse(const struct config_key *key, const char *value, struct headingd_config *cfg, char *why,
		     size_t why_len);

#endif
