/* raw_input: the recording `fit` and `replay` take as --input: an LCM event log (told by its
 * content, the log's sync word, not by its name) or else a raw CSV, read row by row.
 *
 * Both are streamed, memory independent of their length: a CSV by raw_csv_reader, a log by
 * raw_lcmlog_reader (a log without the channel is refused at open; one cut short is an error
 * when its end is reached). A log's samples always have the accel and mag columns (the
 * message has both fields): a sample whose vector is NaN counts as a row without it.
 *
 * From a log the raw samples are the headingd.raw_sample_t events on one channel: --channel
 * when given, else the configuration's [lcm] raw_channel (--config), else the daemon's
 * default raw channel name HEADING_RAW. */
#ifndef HEADINGD_CLI_RAW_INPUT_H
#define HEADINGD_CLI_RAW_INPUT_H

#include <stdbool.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/recording/raw_csv.h"
#include "headingd/recording/raw_lcmlog.h"

struct raw_input {
	struct raw_csv_reader *csv;     /* a CSV, or NULL */
	struct raw_lcmlog_reader *log;  /* a log, or NULL */
	struct raw_csv_columns columns;
	struct raw_csv_counts counts;   /* a log's, as rows are handed out */
};

/* A row, with a log's utime and event timestamp (has_times false for a CSV). */
struct raw_input_row {
	struct raw_row row;
	bool has_times;
	int64_t utime_us, event_us;
};

/* Open path. channel: --channel or NULL; config_path: --config or NULL (its [lcm]
 * raw_channel is the default channel). Returns 0 or a negative errno with err saying why
 * (in is then closed). */
int raw_input_open(const char *path, const char *channel, const char *config_path, struct raw_input *in,
		   struct error_info *err);
/* 1 with the next row, 0 at the end, or a negative errno with err naming FILE:LINE. */
int raw_input_next(struct raw_input *in, struct raw_input_row *row, struct error_info *err);
const struct raw_csv_columns *raw_input_columns(const struct raw_input *in);
/* The rows handed out so far (all of them once next has returned 0). */
const struct raw_csv_counts *raw_input_counts(const struct raw_input *in);
void raw_input_close(struct raw_input *in);

#endif
