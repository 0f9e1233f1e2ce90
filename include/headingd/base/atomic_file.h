/* atomic_file: replace a file so that a crash or power loss at any instant leaves either the
 * complete old content or the complete new content, never a torn or empty file.
 *
 * Steps: write <path>.tmp.<pid>, fsync it; hard-link the current file to <path>.bak (so
 * <path> itself never disappears); rename the temp over <path>; fsync the directory. */
#ifndef HEADINGD_ATOMIC_FILE_H
#define HEADINGD_ATOMIC_FILE_H

#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

#include "headingd/base/error_info.h"

/* mode: permissions of the new file (e.g. 0644). keep_backup: keep the previous content as
 * <path>.bak. Returns 0 or a negative errno with err naming the step that failed. */
int atomic_file_replace(const char *path, const void *data, size_t len, mode_t mode, bool keep_backup,
			struct error_info *err);

/* Restore <path>.bak over <path> atomically (the current file becomes the new .bak).
 * -ENOENT when there is no backup. */
int atomic_file_restore_backup(const char *path, struct error_info *err);

/* Remove what a writer killed mid-replace (SIGKILL, power loss) left behind: <path>.tmp.<pid>
 * and <path>.bak.tmp.<pid> whose process no longer exists (a live pid, even an unrelated
 * one that reused the number, is left alone). Returns how many were removed, or a negative
 * errno when the directory cannot be read. */
int atomic_file_clean_stale(const char *path);

/* Read a whole file (at most max_len bytes) into a NUL-terminated malloc'd buffer. */
int atomic_file_read(const char *path, size_t max_len, char **data, size_t *len, struct error_info *err);

#endif
