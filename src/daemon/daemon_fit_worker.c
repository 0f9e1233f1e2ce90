/* daemon_fit_worker: recalibration fits on their own threads (see daemon_fit_worker.h). */
#include "headingd/daemon/daemon_fit_worker.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "headingd/base/clock.h"
#include "headingd/base/log.h"

struct daemon_fit_job {
	struct daemon_fit_job *next;    /* the loop's list; the thread never touches it */
	uint64_t id;
	pthread_t thread;
	int event_fd;                   /* the worker's, written once when done */
	/* the thread's input: written before pthread_create, read-only after */
	struct sample *samples;
	size_t count;
	struct calib_pipeline_options opt;
	char sensor_part[32];
	size_t test_samples;
	unsigned test_slowdown;
	/* the thread's output: written by it before `done`, read by the loop after */
	int rc;
	struct calib_pipeline_result *res;
	struct error_info err;
	double elapsed_s;
	/* the hand-off */
	atomic_bool done;               /* release by the thread, acquire by the loop */
	atomic_bool cancelled;          /* set by the loop, polled by the thread between steps */
};

/* 0 when unset or not a positive number: the knobs are test-only and never refuse to start. */
static unsigned long env_count(const char *name)
{
	const char *text = getenv(name);
	char *end;
	unsigned long v;

	if (!text || !*text)
		return 0;
	v = strtoul(text, &end, 10);
	return *end ? 0 : v;
}

int daemon_fit_worker_init(struct daemon_fit_worker *w, struct error_info *err)
{
	memset(w, 0, sizeof(*w));
	w->next_id = 1;
	w->event_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (w->event_fd < 0)
		return error_info_set(err, -errno, "cannot create the calibration fit's eventfd: %s", strerror(errno));
	w->test_samples = env_count("HEADINGD_TEST_FIT_SAMPLES");
	w->test_slowdown = (unsigned)env_count("HEADINGD_TEST_FIT_SLOWDOWN");
	if (w->test_samples || w->test_slowdown)
		log_warning("HEADINGD_TEST_FIT_SAMPLES=%zu HEADINGD_TEST_FIT_SLOWDOWN=%u: every calibration fit is "
			    "slowed down on purpose (test only; unset them)", w->test_samples, w->test_slowdown);
	return 0;
}

int daemon_fit_worker_fd(const struct daemon_fit_worker *w)
{
	return w->event_fd;
}

/* The test-only slowdown: fits of the samples repeated up to test_samples, test_slowdown
 * times, their results dropped. Returns false when cancelled meanwhile. */
static bool job_slow_down(struct daemon_fit_job *job)
{
	size_t n = job->test_samples > job->count ? job->test_samples : job->count;
	unsigned rounds = job->test_slowdown ? job->test_slowdown : 1;
	struct calib_pipeline_result *scratch = malloc(sizeof(*scratch));
	struct sample *tiled = malloc(n * sizeof(*tiled));
	struct error_info err;

	for (size_t i = 0; tiled && i < n; i++)
		tiled[i] = job->samples[i % job->count];
	for (unsigned r = 0; scratch && tiled && r < rounds && !atomic_load(&job->cancelled); r++)
		calib_pipeline_run(tiled, n, &job->opt, scratch, &err);
	free(tiled);
	free(scratch);
	return !atomic_load(&job->cancelled);
}

static void *job_run(void *arg)
{
	struct daemon_fit_job *job = arg;
	double start_s = clock_monotonic_s();
	uint64_t one = 1;

	job->rc = -ECANCELED;
	if ((job->test_samples || job->test_slowdown) && job->count > 0 && !job_slow_down(job))
		goto out;
	if (atomic_load(&job->cancelled))
		goto out;
	job->res = calloc(1, sizeof(*job->res));
	if (!job->res) {
		job->rc = error_info_set(&job->err, -ENOMEM, "out of memory for the fit");
		goto out;
	}
	job->rc = calib_pipeline_run(job->samples, job->count, &job->opt, job->res, &job->err);
out:
	job->elapsed_s = clock_monotonic_s() - start_s;
	atomic_store_explicit(&job->done, true, memory_order_release);
	/* An eventfd write of 1 only fails when the counter would overflow: it is readable then. */
	if (write(job->event_fd, &one, sizeof(one)) < 0)
		return NULL;
	return NULL;
}

static void job_free(struct daemon_fit_job *job)
{
	free(job->samples);
	free(job->res);
	free(job);
}

int daemon_fit_worker_start(struct daemon_fit_worker *w, const struct sample *samples, size_t n,
			    const struct calib_pipeline_options *opt, uint64_t *id, struct error_info *err)
{
	struct daemon_fit_job *job = calloc(1, sizeof(*job));
	int rc;

	if (!job || !(job->samples = malloc((n ? n : 1) * sizeof(*samples)))) {
		free(job);
		return error_info_set(err, -ENOMEM, "out of memory for a copy of the calibration samples");
	}
	memcpy(job->samples, samples, n * sizeof(*samples));
	job->count = n;
	job->opt = *opt;
	snprintf(job->sensor_part, sizeof(job->sensor_part), "%s", opt->sensor_part ? opt->sensor_part : "");
	job->opt.sensor_part = job->sensor_part;
	job->test_samples = w->test_samples;
	job->test_slowdown = w->test_slowdown;
	job->event_fd = w->event_fd;
	job->id = w->next_id++;
	atomic_init(&job->done, false);
	atomic_init(&job->cancelled, false);
	rc = pthread_create(&job->thread, NULL, job_run, job);
	if (rc != 0) {
		job_free(job);
		return error_info_set(err, -rc, "cannot start the calibration fit's thread: %s", strerror(rc));
	}
	job->next = w->jobs;
	w->jobs = job;
	*id = job->id;
	return 0;
}

void daemon_fit_worker_cancel(struct daemon_fit_worker *w, uint64_t id)
{
	for (struct daemon_fit_job *job = w->jobs; job; job = job->next)
		if (job->id == id)
			atomic_store(&job->cancelled, true);
}

int daemon_fit_worker_collect(struct daemon_fit_worker *w, struct daemon_fit_outcome *out)
{
	struct daemon_fit_job **link = &w->jobs;
	uint64_t count;

	if (w->event_fd >= 0 && read(w->event_fd, &count, sizeof(count)) < 0 && errno != EAGAIN)
		log_warning("calibration fit: reading its eventfd: %s", strerror(errno));
	while (*link) {
		struct daemon_fit_job *job = *link;

		if (!atomic_load_explicit(&job->done, memory_order_acquire)) {
			link = &job->next;
			continue;
		}
		pthread_join(job->thread, NULL);
		*link = job->next;
		if (atomic_load(&job->cancelled)) {
			job_free(job);
			continue;
		}
		memset(out, 0, sizeof(*out));
		out->id = job->id;
		out->rc = job->rc;
		out->res = job->res;
		out->err = job->err;
		out->elapsed_s = job->elapsed_s;
		job->res = NULL;
		job_free(job);
		return 1;
	}
	return 0;
}

void daemon_fit_worker_close(struct daemon_fit_worker *w)
{
	while (w->jobs) {
		struct daemon_fit_job *job = w->jobs;

		atomic_store(&job->cancelled, true);
		pthread_join(job->thread, NULL);
		w->jobs = job->next;
		job_free(job);
	}
	if (w->event_fd >= 0)
		close(w->event_fd);
	w->event_fd = -1;
}
