/* calib_session: collecting samples for a recalibration while the user tumbles the robot.
 *
 * Pure state over samples: a sample is kept only when it is at least min_spacing_deg (as a
 * chord on a sphere of field_radius_ut) away from every kept sample, so lingering in one pose
 * adds nothing once its noise cloud is filled and the fit sees the sphere evenly. Distances between raw vectors do not depend
 * on the unknown hard-iron offset; directions for coverage do, so they are taken about a
 * least-squares sphere centre of the kept samples (robust even for a hemisphere), refreshed on
 * each progress query, or, once 200 samples are in and a quick ellipsoid fit of them passes the
 * ladder's plausibility check, taken through that fit's correction (strong soft iron bunches
 * directions about a centre along its long axis), refitted once the samples grew by a tenth;
 * a refresh with no new sample since the last changes nothing and costs nothing. Progress is the share of the equal-area
 * cells of sphere_coverage that hold at least 3 samples, with the worst missing direction as
 * guidance. Planar mode (a ground robot
 * that can only yaw) counts 10-degree sectors of azimuth about the x/y centre of a fitted
 * circle instead, once that circle is a ring and not the noise cloud of a sensor standing
 * still (whose azimuths about its own middle fill every sector): its radius at least 8x the
 * noise seen between successive readings. While the arc is short its centre is pulled
 * towards the arc, so the progress runs ahead (a quarter turn after standing still shows
 * about half); the goal comes with the circle. */
#ifndef HEADINGD_CALIB_SESSION_H
#define HEADINGD_CALIB_SESSION_H

#include <stdbool.h>
#include <stddef.h>

#include "headingd/base/sample.h"
#include "headingd/calib/sphere_coverage.h"
#include "headingd/engine/calib_model.h"

struct calib_session_config {
	double min_spacing_deg;    /* default 0.7 */
	double coverage_goal;      /* share of cells, 0..1, default 0.9 */
	size_t max_samples;        /* default 8000 */
	double field_radius_ut;    /* expected |m| for the spacing chord; default 50 */
	unsigned cells;            /* default SPHERE_COVERAGE_DEFAULT_CELLS */
	bool planar;               /* ground robot: only yaw; goal is a full circle of azimuths */
};

struct calib_session {
	struct calib_session_config config;
	struct sample *samples;    /* kept samples, in arrival order */
	size_t count;
	size_t seen;               /* samples offered */
	double box_min[3], box_max[3];
	struct sphere_coverage coverage;   /* recomputed by calib_session_refresh */
	unsigned azimuth_hits[36];         /* planar: 10-degree sectors, recomputed likewise */
	double centre_ut[3];               /* current centre estimate */
	bool shape_corrected;              /* the last refresh counted ellipsoid-corrected directions */
	bool shape_ok;                     /* shape holds a plausible fit of the first shape_count */
	struct calib_model shape;          /* samples (calib_session.c: refitted as they grow) */
	size_t shape_count;                /* 0 = not fitted yet */
	unsigned long shape_fits;          /* ellipsoid fits run (what the refreshes cost) */
	bool refreshed;                    /* the last refresh saw count samples and */
	size_t refreshed_count, refreshed_pairs; /* noise_pairs pairs: nothing new since */
	bool ring_found;                   /* planar: the last refresh found a ring: a fitted */
	double ring_centre_ut[2];          /* circle (x/y centre, mean radius) at least 8x */
	double ring_radius_ut;             /* wider than the noise */
	double noise_ut;                   /* planar: per-axis noise from successive readings */
	double noise_sum_sq_ut2;           /* sum of |successive x/y difference|^2 */
	size_t noise_pairs;
	double last_mag_ut[3];
	bool has_last;
};

void calib_session_config_defaults(struct calib_session_config *cfg);
/* Allocates max_samples entries. Returns 0 or -ENOMEM / -EINVAL. */
int calib_session_init(struct calib_session *session, const struct calib_session_config *cfg);
void calib_session_free(struct calib_session *session);

/* Offer one sample (needs has_mag and no saturated mag axis). Returns true when kept. */
bool calib_session_offer(struct calib_session *session, const struct sample *s);

/* Re-estimate the centre and recount coverage over all kept samples (O(count)); the
 * progress functions below report the state of the last refresh. */
void calib_session_refresh(struct calib_session *session);

/* Share of cells (or planar sectors) holding samples, 0..1, as of the last refresh. */
double calib_session_coverage(const struct calib_session *session);
bool calib_session_goal_reached(const struct calib_session *session);

/* Guidance: a sentence naming the sensor direction still missing most, e.g.
 * "turn the sensor so its -z axis points along the field (upside down)". Empty when done. */
void calib_session_guidance(const struct calib_session *session, char *buf, size_t len);

#endif
