/* daemon_fit_worker: recalibration fits on a thread of their own, so that the event loop
 * keeps sampling and answering while a fit of many samples runs (a Raspberry Pi takes
 * several times longer than a PC: seconds for a large session).
 *
 * The fit (calib_pipeline_run) is pure; a job owns a copy of the samples and the options and
 * writes only its own result, so the one thing shared between the threads is the hand-off:
 * a job's atomic done flag and an eventfd the loop watches (daemon_fit_worker_fd), written
 * once per finished job. The loop then collects the result with daemon_fit_worker_collect,
 * which joins the finished threads. A cancelled job runs on to the end of its current fit
 * step and its result is dropped at collection; daemon_fit_worker_close cancels and joins
 * whatever still runs (shutdown waits for at most one fit step).
 *
 * Test only: HEADINGD_TEST_FIT_SAMPLES=N and HEADINGD_TEST_FIT_SLOWDOWN=F in the daemon's
 * environment make every fit slower, to stand for a slow machine: before the real fit the
 * worker fits the session's samples repeated up to N samples, F times, discarding those
 * results and checking for cancellation between them. The real fit and its result are
 * unchanged. Never set them in production. */
#ifndef HEADINGD_DAEMON_FIT_WORKER_H
#define HEADINGD_DAEMON_FIT_WORKER_H

#include <stddef.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"
#include "headingd/calib/calib_pipeline.h"

struct daemon_fit_job;

struct daemon_fit_worker {
	int event_fd;                 /* readable when a job has finished; -1 before init */
	struct daemon_fit_job *jobs;  /* started and not yet collected, newest first */
	uint64_t next_id;
	size_t test_samples;          /* HEADINGD_TEST_FIT_SAMPLES, 0 = unset */
	unsigned test_slowdown;       /* HEADINGD_TEST_FIT_SLOWDOWN, 0 = unset */
};

/* What a finished job gives back (res is the caller's to free). */
struct daemon_fit_outcome {
	uint64_t id;
	int rc;                               /* calib_pipeline_run's */
	struct calib_pipeline_result *res;    /* filled when rc == 0 */
	struct error_info err;                /* when rc < 0 */
	double elapsed_s;                     /* wall time of the job, slowdown included */
};

/* Creates the eventfd and reads the test-only environment. 0 or a negative errno. */
int daemon_fit_worker_init(struct daemon_fit_worker *w, struct error_info *err);
/* The eventfd to watch for EPOLLIN. */
int daemon_fit_worker_fd(const struct daemon_fit_worker *w);
/* Start fitting a copy of samples[0..n) with a copy of opt (sensor_part included). *id names
 * the job. 0, or -ENOMEM / the pthread_create error with err filled. */
int daemon_fit_worker_start(struct daemon_fit_worker *w, const struct sample *samples, size_t n,
			    const struct calib_pipeline_options *opt, uint64_t *id, struct error_info *err);
/* The job's result will be dropped; it stops at its next step. Unknown ids are ignored. */
void daemon_fit_worker_cancel(struct daemon_fit_worker *w, uint64_t id);
/* Drain the eventfd, join the finished jobs, free the cancelled ones; give back one finished
 * job that was not cancelled: 1 with out filled, 0 when there is none (call until 0). */
int daemon_fit_worker_collect(struct daemon_fit_worker *w, struct daemon_fit_outcome *out);
/* Cancel and join every job, close the eventfd. */
void daemon_fit_worker_close(struct daemon_fit_worker *w);

#endif
