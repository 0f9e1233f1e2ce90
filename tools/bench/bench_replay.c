/* bench_replay: the cost of `headingd replay` and `headingd fit` (prints numbers; not a test).
 *
 *   bench_replay [--bin HEADINGD] [--rows N[,N...]] [--fit-only] [--replay-only] [--no-lcmlog]
 *   bench_replay --generate N PATH     (only write the N-row CSV, for comparing builds)
 *   bench_replay --generate-lcmlog N PATH   (the same samples as an LCM log)
 *
 * Replay: for each row count (default 100000,1000000,10000000) a raw CSV with ground truth
 * is generated from the simulator's world model (sim_world_at: a driving robot at 100 Hz,
 * datasheet noise, field 51 uT / dip 66 deg; %.9g as `headingd record` writes) into /tmp,
 * then `headingd replay` (JSON and --format csv, stdout to /dev/null) and `headingd fit`
 * run on it as child processes (stdout and stderr to /dev/null; a failure shows as its exit
 * status): wall time, samples/s, the child's CPU time and samples per CPU second (on a
 * shared machine wall time also measures the others' load) and its peak RSS (getrusage of
 * the reaped child).
 * The same samples are also written as an LCM log (headingd.raw_sample_t on HEADING_RAW,
 * as the daemon publishes them) and replayed. The files are deleted afterwards. samples/s
 * includes the process start (~8 ms); replay reads its input once. One recording scenario
 * for the throughput; the fit's scenarios below vary the field.
 * Fit: calib_pipeline_run in this process on 1 k / 10 k / 100 k samples of a tumble at
 * 25 uT/-65 deg, 42 uT/-13 deg and 51 uT/66 deg (hard and soft iron), with and without the
 * alignment, the median of 5 runs (3 at 100 k) in ms. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "headingd/base/vec3.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/recording/raw_csv_write.h"
#include "headingd/sim/sim_world.h"

#include <lcm/eventlog.h>

#include "headingd_raw_sample_t.h"

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

/* A field of total_ut at dip_deg, pointing north. */
static void field_set(struct sim_params *p, double total_ut, double dip_deg)
{
	p->earth_field_ned_ut[0] = total_ut * cos(dip_deg * RAD_PER_DEG);
	p->earth_field_ned_ut[1] = 0.0;
	p->earth_field_ned_ut[2] = total_ut * sin(dip_deg * RAD_PER_DEG);
}

/* The recording's i-th row: a driving robot at 100 Hz, 51 uT / 66 deg, hard iron. */
static void recording_row(long i, struct sample *s, struct raw_truth *truth)
{
	static struct sim_params p;
	static bool ready;
	struct sim_world_state st;

	if (!ready) {
		sim_params_defaults(&p);
		p.motion = SIM_MOTION_DRIVE;
		field_set(&p, 51.0, 66.0);
		p.hard_iron_ut[0] = 12.0;
		p.hard_iron_ut[1] = -8.0;
		ready = true;
	}
	sim_world_at(&p, (double)i * 0.01, &st);
	*s = (struct sample){ .t_s = st.t_s, .has_accel = true, .has_mag = true };
	memcpy(s->accel_mps2, st.accel_mps2, sizeof(s->accel_mps2));
	memcpy(s->mag_ut, st.mag_ut, sizeof(s->mag_ut));
	*truth = (struct raw_truth){ st.heading_deg, st.pitch_deg, st.roll_deg };
}

static int csv_generate(const char *path, long rows)
{
	FILE *f = fopen(path, "w");
	static char buf[1 << 20];

	if (!f) {
		fprintf(stderr, "bench_replay: cannot create %s: %s\n", path, strerror(errno));
		return -1;
	}
	setvbuf(f, buf, _IOFBF, sizeof(buf));
	raw_csv_write_header(f, true);
	for (long i = 0; i < rows; i++) {
		struct sample s;
		struct raw_truth truth;

		recording_row(i, &s, &truth);
		if (raw_csv_write_row(f, &s, &truth) < 0)
			break;
	}
	if (fclose(f) != 0) {
		fprintf(stderr, "bench_replay: writing %s failed (disk full?)\n", path);
		unlink(path);
		return -1;
	}
	return 0;
}

/* The same rows as headingd.raw_sample_t events on HEADING_RAW, 1 ms after their utime. */
static int lcmlog_generate(const char *path, long rows)
{
	lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
	uint8_t data[256];
	int rc = 0;

	if (!log) {
		fprintf(stderr, "bench_replay: cannot create %s: %s\n", path, strerror(errno));
		return -1;
	}
	for (long i = 0; i < rows && rc == 0; i++) {
		struct sample s;
		struct raw_truth truth;
		headingd_raw_sample_t msg = { .temperature_c = NAN };

		recording_row(i, &s, &truth);
		msg.utime = 1700000000000000 + (int64_t)llround(s.t_s * 1e6);
		memcpy(msg.accel_mps2, s.accel_mps2, sizeof(msg.accel_mps2));
		memcpy(msg.mag_ut, s.mag_ut, sizeof(msg.mag_ut));
		int len = headingd_raw_sample_t_encode(data, 0, sizeof(data), &msg);
		lcm_eventlog_event_t ev = { .eventnum = i, .timestamp = msg.utime + 1000, .channellen = 11,
					    .datalen = len, .channel = (char *)"HEADING_RAW", .data = data };
		rc = len > 0 ? lcm_eventlog_write_event(log, &ev) : -1;
	}
	if (rc == 0 && (fflush(log->f) != 0 || ferror(log->f)))
		rc = -1;
	lcm_eventlog_destroy(log);
	if (rc != 0) {
		fprintf(stderr, "bench_replay: writing %s failed (disk full?)\n", path);
		unlink(path);
	}
	return rc;
}

/* Run argv with stdout to /dev/null; wall seconds, the child's CPU seconds (user + system)
 * and its peak RSS in MB. */
static int run_child(const char *const argv[], double *wall_s, double *cpu_s, double *rss_mb)
{
	double t0 = now_s();
	pid_t pid = fork();

	if (pid < 0)
		return -1;
	if (pid == 0) {   /* its output and its report (fit's verdict) are not the bench's */
		int fd = open("/dev/null", O_WRONLY);
		if (fd >= 0) {
			dup2(fd, 1);
			dup2(fd, 2);
		}
		execv(argv[0], (char *const *)argv);
		_exit(127);
	}
	int status;
	struct rusage ru;
	if (wait4(pid, &status, 0, &ru) < 0)
		return -1;
	*wall_s = now_s() - t0;
	*rss_mb = (double)ru.ru_maxrss / 1024.0;
	*cpu_s = (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
		 (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
	if (!WIFEXITED(status) || (WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != 2)) {
		fprintf(stderr, "bench_replay: %s %s failed (status %d)\n", argv[0], argv[1], status);
		return -1;
	}
	return 0;
}

/* One command's line of the table: wall time and rate, CPU time and the rate per CPU second
 * (what other load on a shared machine does not change), and the child's peak RSS. */
static void bench_line(const char *what, const char *const argv[], long rows, const char *unit)
{
	double wall, cpu, rss;

	if (run_child(argv, &wall, &cpu, &rss) == 0)
		printf("%-12s %9ld rows  %7.2f s  %10.0f %-10s cpu %7.2f s  %10.0f per cpu s  max RSS %6.1f MB\n",
		       what, rows, wall, (double)rows / wall, unit, cpu, (double)rows / cpu, rss);
	fflush(stdout);
}

static void bench_replay_rows(const char *bin, long rows, bool lcmlog)
{
	char path[128], cal[160];
	double t0 = now_s();

	snprintf(path, sizeof(path), "/tmp/bench_replay_%d_%ld.csv", (int)getpid(), rows);
	snprintf(cal, sizeof(cal), "%s.cal.json", path);
	if (csv_generate(path, rows) < 0)
		return;
	fprintf(stderr, "  (generated %ld rows in %.1f s)\n", rows, now_s() - t0);
	const char *json[] = { bin, "replay", "--input", path, NULL };
	bench_line("replay json", json, rows, "samples/s");
	const char *csv[] = { bin, "replay", "--input", path, "--format", "csv", NULL };
	bench_line("replay csv", csv, rows, "samples/s");
	const char *fit[] = { bin, "fit", "--input", path, "--output", cal, NULL };
	bench_line("fit", fit, rows, "rows/s");
	unlink(path);
	unlink(cal);
	if (!lcmlog)
		return;
	snprintf(path, sizeof(path), "/tmp/bench_replay_%d_%ld.lcmlog", (int)getpid(), rows);
	t0 = now_s();
	if (lcmlog_generate(path, rows) < 0)
		return;
	fprintf(stderr, "  (generated a %ld-event log in %.1f s)\n", rows, now_s() - t0);
	bench_line("replay log", json, rows, "samples/s");
	bench_line("fit log", fit, rows, "rows/s");
	unlink(path);
	unlink(cal);
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static void bench_fit(void)
{
	static const double fields[3][2] = { { 25.0, -65.0 }, { 42.0, -13.0 }, { 51.0, 66.0 } };
	static const size_t counts[3] = { 1000, 10000, 100000 };
	struct sample *samples = calloc(100000, sizeof(*samples));

	if (!samples)
		return;
	printf("\n%-16s %8s %12s %12s\n", "field", "samples", "fit_ms", "fit_ms_align");
	for (int f = 0; f < 3; f++) {
		struct sim_params p;

		sim_params_defaults(&p);
		p.motion = SIM_MOTION_TUMBLE;
		field_set(&p, fields[f][0], fields[f][1]);
		p.hard_iron_ut[0] = 30.0;
		p.hard_iron_ut[1] = -15.0;
		p.hard_iron_ut[2] = 10.0;
		p.soft_iron[0][0] = 1.08;
		p.soft_iron[1][1] = 0.94;
		p.soft_iron[0][1] = p.soft_iron[1][0] = 0.03;
		for (int c = 0; c < 3; c++) {
			size_t n = counts[c];
			double ms[2][5];
			int runs = n >= 100000 ? 3 : 5;

			/* spread the tumble over n samples: a whole sphere at any count */
			double dt = 120.0 / (double)n;
			for (size_t i = 0; i < n; i++) {
				struct sim_world_state st;

				sim_world_at(&p, (double)i * dt, &st);
				samples[i] = (struct sample){ .t_s = st.t_s, .has_accel = true, .has_mag = true };
				memcpy(samples[i].accel_mps2, st.accel_mps2, sizeof(st.accel_mps2));
				memcpy(samples[i].mag_ut, st.mag_ut, sizeof(st.mag_ut));
			}
			for (int align = 0; align < 2; align++)
				for (int r = 0; r < runs; r++) {
					struct calib_pipeline_options opt;
					static struct calib_pipeline_result res;
					struct error_info err;

					calib_pipeline_options_defaults(&opt);
					opt.align = align;
					opt.expected_field_ut = fields[f][0];
					double t0 = now_s();
					if (calib_pipeline_run(samples, n, &opt, &res, &err) != 0)
						fprintf(stderr, "bench_replay: fit failed: %s\n", err.text);
					ms[align][r] = (now_s() - t0) * 1e3;
				}
			qsort(ms[0], (size_t)runs, sizeof(double), compare_double);
			qsort(ms[1], (size_t)runs, sizeof(double), compare_double);
			printf("%3.0f uT %+4.0f deg  %8zu %12.1f %12.1f\n", fields[f][0], fields[f][1], n, ms[0][runs / 2],
			       ms[1][runs / 2]);
			fflush(stdout);
		}
	}
	free(samples);
}

int main(int argc, char **argv)
{
	const char *bin = HEADINGD_SOURCE_DIR "/build/headingd";
	const char *rows = "100000,1000000,10000000";
	bool replay = true, fit = true, lcmlog = true;

	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--bin") && i + 1 < argc)
			bin = argv[++i];
		else if (!strcmp(argv[i], "--rows") && i + 1 < argc)
			rows = argv[++i];
		else if (!strcmp(argv[i], "--generate") && i + 2 < argc)
			return csv_generate(argv[i + 2], atol(argv[i + 1])) < 0;
		else if (!strcmp(argv[i], "--generate-lcmlog") && i + 2 < argc)
			return lcmlog_generate(argv[i + 2], atol(argv[i + 1])) < 0;
		else if (!strcmp(argv[i], "--no-lcmlog"))
			lcmlog = false;
		else if (!strcmp(argv[i], "--fit-only"))
			replay = false;
		else if (!strcmp(argv[i], "--replay-only"))
			fit = false;
		else {
			fprintf(stderr, "usage: bench_replay [--bin HEADINGD] [--rows N[,N...]] [--fit-only] "
					"[--replay-only] [--no-lcmlog]\n       bench_replay --generate N PATH\n"
					"       bench_replay --generate-lcmlog N PATH\n");
			return 2;
		}
	}
	if (replay) {
		printf("headingd: %s\n", bin);
		for (const char *r = rows; *r;) {
			char *end;
			long n = strtol(r, &end, 10);
			if (end == r || n <= 0) {
				fprintf(stderr, "bench_replay: --rows '%s': give row counts like 100000,1000000\n", rows);
				return 2;
			}
			bench_replay_rows(bin, n, lcmlog);
			r = *end == ',' ? end + 1 : end;
		}
	}
	if (fit)
		bench_fit();
	return 0;
}
