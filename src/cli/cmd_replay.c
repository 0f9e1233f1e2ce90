/* cmd_replay: `headingd replay --input RAW.csv|LOG.lcmlog [--channel NAME] [--output OUT.lcmlog]
 * [--format json|csv] [--calibration CAL.json] [--config CONF] [--date YYYY-MM-DD]`: run a raw
 * recording through the same heading engine the daemon uses and print one compact JSON object
 * per sample (or, with --format csv, a header and one CSV row of the same fields), in input
 * order. The input is read once, in memory independent of its length: rows are parsed in
 * blocks of REPLAY_BLOCK_ROWS, and a block's headings are computed and printed only after
 * every line of it parsed. --output also writes each heading as a headingd.heading_t event on [lcm]
 * channel into an LCM log, with the original times (from a log: the raw sample's utime and
 * the event's timestamp; from a CSV: t), for lcm-logplayer.
 *
 * Keys, in this order: t, heading_mag, heading_true, heading_grid, declination, convergence,
 * pitch, roll (deg), field (uT), dip (deg), valid, reject (gate names), age (s since the last
 * good heading), declination_flagged, and true_heading_mag, true_pitch, true_roll when the
 * recording has ground-truth columns; numbers fixed-point at the decimals replay_output.h
 * states (t, age: 6; angles, field: 9). Values that do not exist are null: true/grid/
 * declination/convergence without a [location], heading_mag before the first good sample.
 * Rows lacking accel or mag (their cells empty: a sensor read slower than the other) cannot
 * give a tilt-compensated heading: they are skipped and counted on stderr. A file without
 * both column groups is an error, and so is a malformed line: the error names it, and what
 * was printed before is the headings of the blocks before its block, each right (none for a
 * recording of up to REPLAY_BLOCK_ROWS rows; a second checking pass, so that a longer one
 * printed nothing either, cost ~28 % of replay's time); the message says how many, the exit
 * status is 1 and an --output log is removed. With a [location], the geomagnetic reference is
 * computed once, at the site and the recording's date (--date, default today). The
 * recording's disruptor_NAME columns are the [disruptors] lines, in header order: their
 * fields are learnt and subtracted as in the daemon, and what was learnt is said on stderr
 * at the end; without them the disruptor gate never fires. Hard-iron tracking runs as in the
 * daemon: on or off by CONF's [tracking] hard_iron and the --calibration file's method
 * (config_hard_iron_apply: auto = after a planar calibration), and what the tracker did
 * (state, offset change, its sigma, coverage, steps seen) is said on stderr at the end. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "headingd/calib/calib_file.h"
#include "headingd/cli/commands.h"
#include "headingd/config/config.h"
#include "headingd/geo/geomag.h"
#include "headingd/config/site_reference.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/cli/raw_input.h"
#include "headingd/cli/replay_output.h"
#include "headingd/publish/lcm/lcm_heading_log.h"
#include "headingd/recording/raw_csv.h"

/* Rows parsed ahead of their headings: ~0.5 MB of CSV, ~1 MB of parsed rows, and 40 s of a
 * 100 Hz recording (a short recording with a bad line prints nothing). */
#define REPLAY_BLOCK_ROWS 4096

struct replay_options {
	const char *input;
	const char *calibration;
	const char *config;
	const char *date;
	const char *channel;   /* --channel: the raw samples' channel in an LCM log */
	const char *output;    /* --output: an LCM log of heading_t */
	enum replay_format format;  /* --format */
};

static void usage(FILE *out)
{
	fprintf(out,
		"usage: headingd replay --input RAW.csv|LOG.lcmlog [--channel NAME] [--output OUT.lcmlog]\n"
		"                       [--format json|csv] [--calibration CAL.json] [--config CONF]\n"
		"                       [--date YYYY-MM-DD]\n"
		"\n"
		"Compute headings for a raw recording with the daemon's engine: one JSON object per\n"
		"sample that has accel and mag, in input order, on stdout (rows with the mag or accel\n"
		"cells empty are skipped and counted on stderr). A malformed line is an error naming it\n"
		"(exit 1), after the headings of the whole %d-row blocks before it (--output removed).\n"
		"  --input FILE         the recording: a raw CSV (t,ax,ay,az,mx,my,mz; see headingd record)\n"
		"                       or an LCM log (lcm-logger), told apart by content\n"
		"  --channel NAME       the log's channel of headingd.raw_sample_t (default: CONF's\n"
		"                       [lcm] raw_channel, else HEADING_RAW)\n"
		"  --output OUT.lcmlog  also write the headings as headingd.heading_t on CONF's [lcm]\n"
		"                       channel (default HEADING) into an LCM log, with the original times\n"
		"  --format json|csv    JSON lines (default), or CSV with a header row of the same fields\n"
		"                       (empty cells where JSON has null, reject names joined by '|')\n"
		"  --calibration FILE   calibration JSON (headingd fit); default: uncalibrated\n"
		"  --config CONF        mount, filter, gate, [tracking] and [location] settings (headingd.conf\n"
		"                       format); hard-iron tracking as in the daemon ([tracking] hard_iron:\n"
		"                       auto = after a planar calibration), its outcome said on stderr\n"
		"  --date YYYY-MM-DD    date of the recording for the magnetic model (default: today)\n",
		REPLAY_BLOCK_ROWS);
}

static int parse_args(int argc, char **argv, struct replay_options *opts)
{
	static const struct option long_opts[] = {
		{ "input", required_argument, NULL, 'i' },
		{ "calibration", required_argument, NULL, 'c' },
		{ "config", required_argument, NULL, 'C' },
		{ "date", required_argument, NULL, 'd' },
		{ "channel", required_argument, NULL, 'n' },
		{ "output", required_argument, NULL, 'o' },
		{ "format", required_argument, NULL, 'f' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 },
	};
	int c;

	memset(opts, 0, sizeof(*opts));
	optind = 1;
	while ((c = getopt_long(argc, argv, "i:c:C:d:n:o:f:h", long_opts, NULL)) != -1) {
		switch (c) {
		case 'i':
			opts->input = optarg;
			break;
		case 'c':
			opts->calibration = optarg;
			break;
		case 'C':
			opts->config = optarg;
			break;
		case 'd':
			opts->date = optarg;
			break;
		case 'n':
			opts->channel = optarg;
			break;
		case 'o':
			opts->output = optarg;
			break;
		case 'f':
			if (replay_format_parse(optarg, &opts->format) < 0) {
				fprintf(stderr, "headingd replay: --format %s: use json or csv\n", optarg);
				return -1;
			}
			break;
		case 'h':
			usage(stdout);
			return 1;
		default:
			usage(stderr);
			return -1;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "headingd replay: unexpected argument '%s'\n", argv[optind]);
		usage(stderr);
		return -1;
	}
	if (!opts->input) {
		fprintf(stderr, "headingd replay: --input RAW.csv|LOG.lcmlog is required\n");
		usage(stderr);
		return -1;
	}
	return 0;
}

/* The site's reference at the given decimal year, or no location. */
static int reference_compute(const struct config_location *loc, double year, struct heading_reference *ref,
			     struct error_info *err)
{
	struct geomag *model = NULL;
	int rc;

	if (loc->has_location) {
		model = site_reference_open_model(loc, err);
		if (!model)
			return err ? err->code : -ENOENT;
	}
	rc = site_reference_compute(model, loc, year, ref, err);
	if (rc == 0 && ref->outside_model_validity) {
		double lo, hi;

		geomag_validity_years(model, &lo, &hi);
		fprintf(stderr,
			"headingd replay: warning: magnetic model %s is valid for %.1f-%.1f, not %.2f: "
			"declination is flagged; install a newer model or pass --date\n",
			geomag_model_name(model), lo, hi, year);
	}
	geomag_close(model);
	return rc;
}

/* One heading into --output: a log's sample keeps its utime and event time; a CSV row has
 * only t, which serves as both. */
static int output_log_write(struct lcm_heading_log *log, const struct heading_output *out,
			    const struct raw_input_row *row, struct error_info *err)
{
	int64_t utime_us = row->has_times ? row->utime_us : (int64_t)llround(row->row.sample.t_s * 1e6);
	int64_t event_us = row->has_times ? row->event_us : utime_us;

	return lcm_heading_log_write(log, out, utime_us, event_us, err);
}

/* Lines are formatted straight into one buffer that goes to stdout in large writes: a
 * stdio call per line (its locking) was a visible share of replay's time. */
struct output_buffer {
	char data[1 << 17];
	size_t len;
	size_t lines;   /* heading lines formatted so far (all of them written once flushed) */
};


static int output_flush(struct output_buffer *o)
{
	if (o->len && fwrite(o->data, 1, o->len, stdout) != o->len) {
		fprintf(stderr, "headingd replay: cannot write to stdout\n");
		return -EIO;
	}
	o->len = 0;
	return 0;
}

/* Room for one more line: the buffer's free tail, flushed first when it is short. */
static char *output_room(struct output_buffer *o)
{
	if (sizeof(o->data) - o->len < REPLAY_OUTPUT_LINE_MAX && output_flush(o) < 0)
		return NULL;
	return o->data + o->len;
}

/* What the engine learnt of the recording's disruptor lines, on stderr. */
static void replay_disruptors_report(const struct heading_engine *engine, const struct raw_csv_columns *cols)
{
	for (size_t i = 0; i < cols->disruptor_count; i++) {
		const struct disruptor_model *m = heading_engine_disruptor(engine, (unsigned)i);

		if (m->have_fit)
			fprintf(stderr, "headingd replay: disruptor %s: %s, field %.2f, %.2f, %.2f uT (1-sigma %.2f uT), "
				"%ld samples, %lu drops\n", cols->disruptor_names[i], disruptor_model_state_name(m->state),
				m->field_ut[0], m->field_ut[1], m->field_ut[2], m->worst_sigma_ut, m->samples, m->drops);
		else
			fprintf(stderr, "headingd replay: disruptor %s: %s, %ld samples, %lu drops\n",
				cols->disruptor_names[i], disruptor_model_state_name(m->state), m->samples, m->drops);
	}
}

/* What the hard-iron tracker did over the recording, on stderr (with a calibration: the
 * policy's outcome is worth saying even when it is off). The change is in the body frame. */
static void replay_hard_iron_report(const struct heading_engine *engine, enum config_hard_iron mode,
				    const char *method)
{
	const struct hard_iron_tracker *t = &engine->hard_iron;

	if (t->state == HARD_IRON_OFF) {
		fprintf(stderr, "headingd replay: hard iron: off ([tracking] hard_iron = %s, calibration %s)\n",
			config_hard_iron_name(mode), method);
		return;
	}
	fprintf(stderr, "headingd replay: hard iron: %s, offset change %.2f, %.2f, %.2f uT (body frame; 1-sigma "
		"%.2f, %.2f, %.2f uT), coverage %.0f deg, %lu steps seen, %lu accepted, %lu dismissed\n",
		hard_iron_state_name(t->state), t->applied_ut[0], t->applied_ut[1], t->applied_ut[2],
		t->has_estimate ? t->sigma_ut[0] : 0.0, t->has_estimate ? t->sigma_ut[1] : 0.0,
		t->has_estimate ? t->sigma_ut[2] : 0.0, t->coverage_deg, t->detections, t->accepted, t->dismissed);
}

/* One row: the odometry to the engine, and a sample with both sensors to a heading line
 * (and the --output log). 0, or a negative errno (said). */
static int replay_row(struct heading_engine *engine, const struct raw_input_row *row,
		      const struct raw_csv_columns *cols, struct lcm_heading_log *log, enum replay_format format,
		      struct output_buffer *output)
{
	const struct sample *s = &row->row.sample;
	struct heading_output out;
	struct error_info err;
	char *room;

	if (cols->has_motion && isfinite(row->row.motion.speed_mps))
		heading_engine_set_motion(engine, &(struct motion_input){ s->t_s, row->row.motion.speed_mps,
									  row->row.motion.yaw_rate_dps, s->t_s });
	if (!s->has_accel || !s->has_mag)
		return 0;
	heading_engine_step_lines(engine, s, row->row.disruptors, &out);
	if (log && output_log_write(log, &out, row, &err) < 0) {
		fprintf(stderr, "headingd replay: %s\n", err.text);
		return err.code;
	}
	if (!(room = output_room(output)))
		return -EIO;
	output->len += replay_output_line(format, &out, cols->has_truth ? &row->row.truth : NULL, room);
	output->lines++;
	return 0;
}

int cmd_replay_main(int argc, char **argv)
{
	struct replay_options opts;
	struct headingd_config *cfg = NULL;
	struct raw_input in = { 0 };
	struct lcm_heading_log *log = NULL;
	struct calibration cal;
	struct calib_file_meta meta;
	struct heading_reference ref;
	struct heading_engine engine;
	struct error_info err;
	static struct output_buffer output;
	static struct raw_input_row block[REPLAY_BLOCK_ROWS];
	char *room;
	int status = 1;

	int rc = parse_args(argc, argv, &opts);
	if (rc != 0)
		return rc > 0 ? 0 : 2;

	double year;
	if (opts.date) {
		if (geomag_decimal_year_parse(opts.date, &year) < 0) {
			fprintf(stderr, "headingd replay: --date %s: not a date; use YYYY-MM-DD\n", opts.date);
			return 2;
		}
	} else {
		year = geomag_decimal_year((double)time(NULL));
	}

	cfg = malloc(sizeof(*cfg));
	if (!cfg) {
		fprintf(stderr, "headingd replay: out of memory\n");
		return 1;
	}
	if (opts.config) {
		if (config_load_file(opts.config, cfg, &err) < 0) {
			fprintf(stderr, "headingd replay: %s\n", err.text);
			goto out;
		}
	} else {
		config_defaults(cfg);
	}

	calibration_identity(&cal);
	if (opts.calibration && calib_file_read_path(opts.calibration, &cal, &meta, &err) < 0) {
		fprintf(stderr, "headingd replay: %s\n", err.text);
		goto out;
	}
	config_hard_iron_apply(cfg->tracking.hard_iron, opts.calibration ? meta.method : NULL, &cfg->engine);

	if (reference_compute(&cfg->location, year, &ref, &err) < 0) {
		fprintf(stderr, "headingd replay: magnetic model for [location] of %s: %s\n", cfg->source, err.text);
		goto out;
	}

	if (raw_input_open(opts.input, opts.channel, opts.config, &in, &err) < 0) {
		fprintf(stderr, "headingd replay: %s\n", err.text);
		goto out;
	}
	const struct raw_csv_columns *cols = raw_input_columns(&in);
	if (!cols->has_accel || !cols->has_mag) {
		fprintf(stderr,
			"headingd replay: %s has no %s columns: a tilt-compensated heading needs both the "
			"accelerometer (ax,ay,az) and the magnetometer (mx,my,mz)\n",
			opts.input, cols->has_accel ? "mx,my,mz" : "ax,ay,az");
		goto out;
	}

	if (opts.output && !(log = lcm_heading_log_create(opts.output, cfg->lcm.channel, &err))) {
		fprintf(stderr, "headingd replay: %s\n", err.text);
		goto out;
	}

	if (!(room = output_room(&output)))
		goto out;
	output.len += replay_output_header(opts.format, cols->has_truth, room);
	heading_engine_init(&engine, &cfg->engine, opts.calibration ? &cal : NULL, &ref);
	do {
		size_t rows = 0;

		while (rows < REPLAY_BLOCK_ROWS && (rc = raw_input_next(&in, &block[rows], &err)) == 1)
			rows++;
		if (rc < 0) {   /* the block's headings are not printed: those before it are right */
			if (output_flush(&output) == 0)
				fflush(stdout);
			fprintf(stderr, "headingd replay: %s; replay stopped: stdout has the %zu headings of the rows "
				"before the %d-row block holding this line, each right (none when it is the first "
				"block)\n", err.text, output.lines, REPLAY_BLOCK_ROWS);
			goto out;
		}
		for (size_t i = 0; i < rows; i++)
			if (replay_row(&engine, &block[i], cols, log, opts.format, &output) < 0)
				goto out;
	} while (rc == 1);
	if (output_flush(&output) < 0)
		goto out;
	if (fflush(stdout) != 0) {
		fprintf(stderr, "headingd replay: cannot write to stdout\n");
		goto out;
	}
	replay_disruptors_report(&engine, cols);
	if (opts.calibration)
		replay_hard_iron_report(&engine, cfg->tracking.hard_iron, meta.method);
	const struct raw_csv_counts *counts = raw_input_counts(&in);
	if (counts->rows_without_mag || counts->rows_without_accel)
		fprintf(stderr, "headingd replay: %s: skipped %zu of %zu rows: %zu without a magnetometer reading "
			"(mx,my,mz empty), %zu without an accelerometer reading (ax,ay,az empty)\n", opts.input,
			counts->rows_incomplete, counts->rows, counts->rows_without_mag, counts->rows_without_accel);
	rc = lcm_heading_log_close(log, &err);
	log = NULL;
	if (rc < 0) {
		fprintf(stderr, "headingd replay: %s\n", err.text);
		unlink(opts.output);
		goto out;
	}
	status = 0;
out:
	if (log) {   /* half a replay is not a log of the recording: remove it */
		lcm_heading_log_close(log, NULL);
		unlink(opts.output);
	}
	raw_input_close(&in);
	free(cfg);
	return status;
}
