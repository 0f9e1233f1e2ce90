/* test_daemon_fit_worker: recalibration fits on a thread give the very result of the same fit
 * on the caller's thread, hand it back once through the eventfd, and drop cancelled jobs.
 *   - a sphere of 2000 samples about a known hard iron (20, -35, 10) uT: the worker's result
 *     is bit-identical to calib_pipeline_run's (every number of the calibration) and its offset
 *     within 0.2 uT of the truth; the eventfd is readable once it is done, not before the
 *     start; collect gives it once, then 0;
 *   - the caller's copy may change as soon as start returns (the job owns a copy);
 *   - a cancelled job (slowed down with the test-only knobs) never comes back from collect,
 *     and is freed (ASan: no leak);
 *   - close with a job still running (slowed down) joins it: returns, no leak. */
#include <math.h>
#include <poll.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/calib/calib_pipeline.h"
#include "headingd/daemon/daemon_fit_worker.h"

enum { N = 2000 };
static struct sample samples[N], pristine[N];
static const double hard_iron_ut[3] = { 20.0, -35.0, 10.0 };

static uint64_t rng_state = 0x5EEDF00D1234ull;

static double uniform01(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return ((double)(rng_state >> 11) + 0.5) / 9007199254740992.0;
}

static void make_sphere(void)
{
	for (int i = 0; i < N; i++) {
		double z = 2.0 * uniform01() - 1.0, phi = 2.0 * M_PI * uniform01(), rho = sqrt(1.0 - z * z);
		double f[3] = { 48.0 * rho * cos(phi), 48.0 * rho * sin(phi), 48.0 * z };

		memset(&samples[i], 0, sizeof(samples[i]));
		samples[i].t_s = 0.01 * i;
		samples[i].has_mag = true;
		for (int a = 0; a < 3; a++)
			samples[i].mag_ut[a] = f[a] + hard_iron_ut[a] + 0.2 * (uniform01() - 0.5);
	}
}

/* Every number the heading pipeline takes from a calibration, compared exactly (no padding). */
static bool calibration_same(const struct calibration *a, const struct calibration *b)
{
	return a->has_mag == b->has_mag && a->has_accel == b->has_accel && a->has_dip_reference == b->has_dip_reference &&
	       !memcmp(a->mag.offset, b->mag.offset, sizeof(a->mag.offset)) &&
	       !memcmp(a->mag.matrix, b->mag.matrix, sizeof(a->mag.matrix)) &&
	       !memcmp(a->mag_alignment, b->mag_alignment, sizeof(a->mag_alignment)) &&
	       a->field_reference_ut == b->field_reference_ut && a->dip_reference_deg == b->dip_reference_deg &&
	       !memcmp(a->accel.offset, b->accel.offset, sizeof(a->accel.offset)) &&
	       !memcmp(a->accel.matrix, b->accel.matrix, sizeof(a->accel.matrix));
}

static bool fd_readable(int fd, int timeout_ms)
{
	struct pollfd p = { .fd = fd, .events = POLLIN };

	return poll(&p, 1, timeout_ms) == 1;
}

static void wait_done(struct daemon_fit_worker *w)
{
	CHECK(fd_readable(daemon_fit_worker_fd(w), 60000));
}

int main(void)
{
	struct daemon_fit_worker w;
	struct daemon_fit_outcome out;
	struct calib_pipeline_options opt;
	struct calib_pipeline_result *direct = calloc(1, sizeof(*direct));
	struct error_info err;
	uint64_t id, cancelled_id;

	make_sphere();
	memcpy(pristine, samples, sizeof(samples));
	calib_pipeline_options_defaults(&opt);
	opt.expected_field_ut = 48.0;
	opt.sensor_part = "lsm303agr";
	CHECK_INT_EQ(calib_pipeline_run(samples, N, &opt, direct, &err), 0);

	unsetenv("HEADINGD_TEST_FIT_SAMPLES");
	unsetenv("HEADINGD_TEST_FIT_SLOWDOWN");
	CHECK_INT_EQ(daemon_fit_worker_init(&w, &err), 0);
	CHECK(!fd_readable(daemon_fit_worker_fd(&w), 0));
	CHECK_INT_EQ(daemon_fit_worker_collect(&w, &out), 0);
	CHECK_INT_EQ(daemon_fit_worker_start(&w, samples, N, &opt, &id, &err), 0);
	/* the job fits its own copy: spoiling ours now must not change its result */
	for (int i = 0; i < N; i++)
		samples[i].mag_ut[0] += 100.0;
	wait_done(&w);
	CHECK_INT_EQ(daemon_fit_worker_collect(&w, &out), 1);
	CHECK_INT_EQ(out.id, id);
	CHECK_INT_EQ(out.rc, 0);
	CHECK(out.res != NULL);
	if (out.res) {
		CHECK(calibration_same(&out.res->calibration, &direct->calibration));
		CHECK(!strcmp(out.res->meta.sensor_part, "lsm303agr"));
		CHECK(out.res->quality.accepted == direct->quality.accepted);
		for (int a = 0; a < 3; a++)
			CHECK_NEAR(out.res->calibration.mag.offset[a], hard_iron_ut[a], 0.2);
	}
	free(out.res);
	CHECK_INT_EQ(daemon_fit_worker_collect(&w, &out), 0);
	daemon_fit_worker_close(&w);
	memcpy(samples, pristine, sizeof(samples));

	/* Slowed down so that the cancel lands while it runs; cancelled: never collected. */
	setenv("HEADINGD_TEST_FIT_SAMPLES", "20000", 1);
	setenv("HEADINGD_TEST_FIT_SLOWDOWN", "3", 1);
	CHECK_INT_EQ(daemon_fit_worker_init(&w, &err), 0);
	CHECK_INT_EQ(w.test_samples, 20000);
	CHECK_INT_EQ(w.test_slowdown, 3);
	CHECK_INT_EQ(daemon_fit_worker_start(&w, samples, N, &opt, &cancelled_id, &err), 0);
	CHECK_INT_EQ(daemon_fit_worker_start(&w, samples, N, &opt, &id, &err), 0);
	CHECK(id != cancelled_id);
	daemon_fit_worker_cancel(&w, cancelled_id);
	/* the other one comes back, with the unslowed fit's result */
	for (int tries = 0; tries < 100; tries++) {
		wait_done(&w);
		if (daemon_fit_worker_collect(&w, &out) == 1)
			break;
	}
	CHECK_INT_EQ(out.id, id);
	CHECK_INT_EQ(out.rc, 0);
	if (out.res)
		CHECK(calibration_same(&out.res->calibration, &direct->calibration));
	free(out.res);
	/* the cancelled one has finished by now or will: it never comes back */
	for (int tries = 0; tries < 20 && w.jobs; tries++) {
		fd_readable(daemon_fit_worker_fd(&w), 3000);
		CHECK_INT_EQ(daemon_fit_worker_collect(&w, &out), 0);
	}
	CHECK(w.jobs == NULL);

	/* Closing with a job running joins it. */
	CHECK_INT_EQ(daemon_fit_worker_start(&w, samples, N, &opt, &id, &err), 0);
	daemon_fit_worker_close(&w);
	CHECK(w.jobs == NULL);
	CHECK_INT_EQ(w.event_fd, -1);

	unsetenv("HEADINGD_TEST_FIT_SAMPLES");
	unsetenv("HEADINGD_TEST_FIT_SLOWDOWN");
	free(direct);
	return check_exit();
}
