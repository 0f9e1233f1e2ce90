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

/* State files (the calibration and its backup) are small; anything bigger is not one. */
#define ATOMIC_FILE_STATE_MAX_BYTES (1u << 20)

/* Judges a backup's content before it is restored: 0, or a negative errno with err saying
 * what is wrong (without quoting the content: it may be any file). name: the backup's path. */
typedef int (*atomic_file_validate_fn)(const char *data, size_t len, const char *name, void *user,
				       struct error_info *err);

/* Exchange <path> and <path>.bak in one step (the current file becomes the new .bak), after
 * validate (NULL = any content) accepted the backup. Both must be regular files (a symlink
 * or a FIFO is refused, never followed); the restored file gets the current file's mode.
 * -ENOENT when there is no backup. */
int atomic_file_restore_backup(const char *path, atomic_file_validate_fn validate, void *user,
			       struct error_info *err);

/* Remove what a writer killed mid-replace (SIGKILL, power loss) left behind: <path>.tmp.<pid>
 * and <path>.bak.tmp.<pid> whose process no longer exists (a live pid, even an unrelated
 * one that reused the number, is left alone). Returns how many were removed, or a negative
 * errno when the directory cannot be read. */
int atomic_file_clean_stale(const char *path);

/* Read a whole regular file (at most max_len bytes) into a NUL-terminated malloc'd buffer.
 * Never blocks on a FIFO: anything but a regular file is refused (-EISDIR for a directory,
 * -EINVAL otherwise, the message saying what it is), and a file larger than max_len is
 * refused from its size (-EFBIG) before it is read. */
int atomic_file_read(const char *path, size_t max_len, char **data, size_t *len, struct error_info *err);

#endif
