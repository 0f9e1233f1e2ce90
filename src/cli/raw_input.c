/* raw_input: --input of `fit` and `replay`, a raw CSV or an LCM log (include/headingd/cli/raw_input.h). */
#include "headingd/cli/raw_input.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/config/config.h"
#include "headingd/publish/lcm/lcm_publisher.h"
#include "headingd/recording/raw_csv_reader.h"

/* --channel, else [lcm] raw_channel of --config, else the daemon's default raw channel. */
static int channel_choose(const char *channel, const char *config_path, char *out, size_t size,
			  struct error_info *err)
{
	if (channel) {
		snprintf(out, size, "%s", channel);
		return 0;
	}
	snprintf(out, size, "%s", LCM_PUBLISHER_DEFAULT_RAW_CHANNEL);
	if (!config_path)
		return 0;
	struct headingd_config *cfg = malloc(sizeof(*cfg));
	if (!cfg)
		return error_info_set(err, -ENOMEM, "out of memory reading %s", config_path);
	int rc = config_load_file(config_path, cfg, err);
	if (rc == 0 && cfg->lcm.raw_channel[0])
		snprintf(out, size, "%s", cfg->lcm.raw_channel);
	free(cfg);
	return rc;
}

int raw_input_open(const char *path, const char *channel, const char *config_path, struct raw_input *in,
		   struct error_info *err)
{
	char chosen[CONFIG_NAME_MAX];

	memset(in, 0, sizeof(*in));
	int rc = raw_lcmlog_detect(path);
	if (rc <= 0) {  /* not a log, or unopenable: the CSV reader names the problem */
		rc = raw_csv_reader_open(path, &in->csv, err);
		if (rc == 0)
			in->columns = *raw_csv_reader_columns(in->csv);
		return rc;
	}
	rc = channel_choose(channel, config_path, chosen, sizeof(chosen), err);
	if (rc == 0)
		rc = raw_lcmlog_reader_open(path, chosen, &in->log, err);
	if (rc < 0)
		return rc;
	in->columns = (struct raw_csv_columns){ .has_time = true, .has_accel = true, .has_mag = true };
	return 0;
}

int raw_input_next(struct raw_input *in, struct raw_input_row *row, struct error_info *err)
{
	struct raw_lcmlog_sample s;

	row->has_times = false;
	if (in->csv)
		return raw_csv_reader_next(in->csv, &row->row, err);
	int rc = raw_lcmlog_reader_next(in->log, &s, err);
	if (rc <= 0)
		return rc;
	row->row.sample = s.sample;
	row->row.truth = (struct raw_truth){ NAN, NAN, NAN };
	row->row.motion = (struct raw_motion){ NAN, NAN };
	row->row.disruptors = 0;   /* a log holds no line states */
	row->has_times = true;
	row->utime_us = s.utime_us;
	row->event_us = s.event_us;
	bool no_accel = !s.sample.has_accel, no_mag = !s.sample.has_mag;
	in->counts.rows_without_accel += no_accel;
	in->counts.rows_without_mag += no_mag;
	in->counts.rows_incomplete += no_accel || no_mag;
	in->counts.rows++;
	return 1;
}

const struct raw_csv_columns *raw_input_columns(const struct raw_input *in)
{
	return &in->columns;
}

const struct raw_csv_counts *raw_input_counts(const struct raw_input *in)
{
	return in->csv ? raw_csv_reader_counts(in->csv) : &in->counts;
}

void raw_input_close(struct raw_input *in)
{
	raw_csv_reader_close(in->csv);
	raw_lcmlog_reader_close(in->log);
	memset(in, 0, sizeof(*in));
}
