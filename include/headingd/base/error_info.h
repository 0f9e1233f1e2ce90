/* error_info: a negative errno plus a sentence that names the cause and the fix.
 *
 * Functions that can fail return 0 or a negative errno and, when given a non-NULL
 * struct error_info, fill it with a message a user can act on ("what happened;
 * what to check"). Callers pass NULL when they only need the code. */
#ifndef HEADINGD_ERROR_INFO_H
#define HEADINGD_ERROR_INFO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ERROR_INFO_TEXT_MAX 512

struct error_info {
	int code;                        /* negative errno, 0 when clear */
	char text[ERROR_INFO_TEXT_MAX];  /* "cause: what to do", no trailing newline */
};

/* Clear to "no error". Safe on NULL. */
void error_info_clear(struct error_info *err);

/* Record code and a printf-style message; returns code so callers can
 * `return error_info_set(err, -EIO, "...")`. Safe on NULL (then only returns code). */
int error_info_set(struct error_info *err, int code, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* Prefix the existing message with more context ("while probing /dev/i2c-1: ...").
 * Returns err->code. Safe on NULL. */
int error_info_prefix(struct error_info *err, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

#ifdef __cplusplus
}
#endif

#endif
