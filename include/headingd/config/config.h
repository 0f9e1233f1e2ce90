/* config: the daemon's INI configuration (/etc/headingd/headingd.conf), parsed with inih
 * into one struct headingd_config (config_settings.h).
 *
 * Every key is described by one row of the key table (config_keys.h): section, name, type,
 * valid range and where it lands in the struct. Defaults come from config_defaults() (which
 * takes the engine's and simulator's own defaults from their modules). Unknown sections,
 * unknown keys, keys given twice, bad values and out-of-range numbers are errors of the form
 * "FILE:LINE: what is wrong; valid: the range". Loading is pure: it only fills the caller's
 * struct (the file variant additionally reads the file), so a SIGHUP reload can load into a
 * fresh struct and keep the old one when that fails. */
#ifndef HEADINGD_CONFIG_H
#define HEADINGD_CONFIG_H

#include "headingd/base/error_info.h"
#include "headingd/config/config_keys.h"
#include "headingd/config/config_settings.h"

/* Config files are small; anything bigger is not one. */
#define CONFIG_FILE_MAX_BYTES (256 * 1024)
/* The longest line (without its newline): room for the longest key name (CONFIG_NAME_MAX - 1),
 * " = " and the longest value (CONFIG_PATH_MAX - 1 or CONFIG_URL_MAX - 1 characters), so
 * that every value a key allows can be written, and the line limit is never the one hit. */
#define CONFIG_LINE_MAX (CONFIG_NAME_MAX - 1 + 3 + CONFIG_PATH_MAX - 1)
_Static_assert(CONFIG_URL_MAX <= CONFIG_PATH_MAX, "the longest value is a path");

/* Parse text (NUL-terminated) named name in messages, on top of config_defaults().
 * Returns 0, or -EINVAL with err = "name:line: what; valid: ...". cfg is always
 * fully written (defaults + what parsed) but must not be used after an error. */
int config_load_string(const char *text, const char *name, struct headingd_config *cfg,
		       struct error_info *err);

/* Read and parse a file: -ENOENT/-EACCES/... when it cannot be read, else as above. */
int config_load_file(const char *path, struct headingd_config *cfg, struct error_info *err);

#endif
