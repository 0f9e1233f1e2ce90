/* test_conf_man: the generated headingd.conf(5) (build/man/headingd.conf.5, made by
 * tools/man/gen-headingd-conf-man.py from config/headingd.conf and config/sim.conf) against
 * the key table (config_keys.h): every key of the table is named in its own section of the
 * page (as "key =", bold or in an example), and every bold "key =" line of the page is a key
 * of the table in that section, so the page can neither miss a key nor keep a stale one.
 * Sections appear in the table's order. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/config/config_keys.h"

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	char *buf = calloc(1, 1 << 20);
	size_t n = buf ? fread(buf, 1, (1 << 20) - 1, f) : 0;
	if (buf)
		buf[n] = '\0';
	fclose(f);
	return buf;
}

/* The text of ".SS [section]" up to the next .SS or .SH, or NULL. Caller frees. */
static char *section_text(const char *page, const char *section)
{
	char heading[64];
	snprintf(heading, sizeof(heading), "\n.SS [%s]\n", section);
	const char *start = strstr(page, heading);
	if (!start)
		return NULL;
	start += strlen(heading);
	const char *end = start;
	while ((end = strstr(end, "\n.S")) && end[3] != 'S' && end[3] != 'H')
		end++;
	size_t len = end ? (size_t)(end - start) : strlen(start);
	char *out = malloc(len + 2);
	if (!out)
		return NULL;
	out[0] = '\n';
	memcpy(out + 1, start, len);
	out[len + 1] = '\0';
	return out;
}

static bool names_key(const char *text, const char *name)
{
	char bold[96], plain[96];
	snprintf(bold, sizeof(bold), "\n\\fB%s\\fR =", name);
	snprintf(plain, sizeof(plain), "\n%s =", name);
	return strstr(text, bold) || strstr(text, plain);
}

int main(void)
{
	const char *path = HEADINGD_BINARY_DIR "/man/headingd.conf.5";
	char *page = slurp(path);
	CHECK_MSG(page != NULL, "%s is missing: build the headingd_man_pages target", path);
	if (!page)
		return check_exit();

	size_t named = 0;
	for (size_t i = 0; i < config_key_count(); i++) {
		const struct config_key *k = config_key_at(i);
		char *text = section_text(page, k->section);
		CHECK_MSG(text && names_key(text, k->name), "headingd.conf(5) does not name [%s] %s", k->section,
			  k->name);
		named += text && names_key(text, k->name);
		free(text);
	}
	printf("%zu of %zu keys named in their sections\n", named, config_key_count());

	size_t bold_lines = 0;
	for (const char *const *s = config_section_names(); *s; s++) {
		char *text = section_text(page, *s);
		CHECK_MSG(text != NULL, "headingd.conf(5) has no section [%s]", *s);
		for (const char *p = text; p && (p = strstr(p, "\n\\fB")); p++) {
			char name[64];
			if (sscanf(p, "\n\\fB%63[a-z0-9_]\\fR =", name) != 1)
				continue;
			bold_lines++;
			CHECK_MSG(config_key_find(*s, name) != NULL, "headingd.conf(5) shows [%s] %s, which is no key",
				  *s, name);
		}
		free(text);
	}
	CHECK(bold_lines > 0);
	printf("%zu bold key lines, each a key of the table\n", bold_lines);
	free(page);
	return check_exit();
}
