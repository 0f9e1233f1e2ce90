/* error_info: errno codes with actionable messages (see include/headingd/base/error_info.h). */
#include "headingd/base/error_info.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void error_info_clear(struct error_info *err)
{
	if (!err)
		return;
	err->code = 0;
	err->text[0] = '\0';
}

int error_info_set(struct error_info *err, int code, const char *fmt, ...)
{
	va_list args;

	if (!err)
		return code;
	err->code = code;
	va_start(args, fmt);
	vsnprintf(err->text, sizeof(err->text), fmt, args);
	va_end(args);
	return code;
}

int error_info_prefix(struct error_info *err, const char *fmt, ...)
{
	char prefix[ERROR_INFO_TEXT_MAX];
	char joined[2 * ERROR_INFO_TEXT_MAX + 2];
	va_list args;

	if (!err)
		return 0;
	va_start(args, fmt);
	vsnprintf(prefix, sizeof(prefix), fmt, args);
	va_end(args);
	snprintf(joined, sizeof(joined), "%s: %s", prefix, err->text);
	joined[sizeof(err->text) - 1] = '\0'; /* keep what fits */
	memcpy(err->text, joined, sizeof(err->text));
	return err->code;
}
