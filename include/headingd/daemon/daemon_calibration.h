/* daemon_calibration: the calibration inside the running daemon: loading the stored file at
 * start-up (a corrupt file is refused with a clear message and the daemon runs uncalibrated,
 * its headings flagged), and recalibration through the socket: collect samples while the
 * user tumbles the robot, fit with the heading engine's ladder, save atomically and apply at
 * once, or roll back to the previous file.
 *
 * The fit runs on a thread of its own (daemon_fit_worker), so sampling and the other clients
 * go on meanwhile: the loop watches daemon_calibration_fd and calls
 * daemon_calibration_fit_finished when it is readable, which sends the fit's reply.
 *
 * A leaf of the daemon: it is given the engine its calibrations go to and a note for the
 * problems it finds; the time, the file's settings and the socket server come with each call. */
#ifndef HEADINGD_DAEMON_CALIBRATION_H
#define HEADINGD_DAEMON_CALIBRATION_H

#include <jansson.h>
#include <stdbool.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/base/sample.h"
#include "headingd/calib/calib_session.h"
#include "headingd/config/config.h"
#include "headingd/daemon/daemon_fit_worker.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/engine/heading_engine.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "headingd/publish/socket/socket_server.h"

/* The calibration in force and where it came from (status, rollback). */
struct daemon_calibration_info {
	bool loaded;
	char method[32];
	char saved_at[40];
	double residual_pct;
	double expected_error_deg;
	bool has_accel;
	char problem[ERROR_INFO_TEXT_MAX];   /* why the file was refused at start-up, "" if fine */
};

/* A recalibration in progress (issue: recalibration). */
struct daemon_recalibration {
	bool active;
	uint64_t client_id;          /* who started it: progress goes there */
	bool accel;                  /* also fit the accelerometer */
	char method[16];             /* auto, ellipsoid, minmax, planar */
	double started_s;
	double timeout_s;
	double last_progress_s;
	struct calib_session session;
	bool fitting;                /* a fit runs on the worker: collection has stopped */
	uint64_t fit_id;             /* its daemon_fit_worker job */
	bool fit_samples;            /* its reply carries raw samples for the SVG report */
	bool fitted;                 /* a fit is ready to apply */
	struct calibration candidate;
	char *candidate_json;        /* the file text to save on apply */
};

/* Hard-iron tracking as the daemon runs it: whether it is on for the calibration in force,
 * what it logged, and the saves of what it learnt. */
struct daemon_hard_iron {
	enum config_hard_iron mode;      /* [tracking] hard_iron */
	double save_interval_s;          /* [tracking] hard_iron_save_interval_s */
	double saved_s;                  /* monotonic time of the last save, NaN = none yet */
	unsigned long saves;
	/* the changes saved since the calibration in force was fitted (body frame, uT): each save
	 * starts the tracker afresh from the new generation, so its own correction is only what
	 * came after the last one. Zero again when a calibration is loaded that is not a save of
	 * this daemon's (a start, a reload, an apply, a rollback). */
	double saved_change_ut[3];
	/* the tracker's counters as last logged */
	unsigned long detections_seen, accepted_seen, dismissed_seen;
	bool undecided_logged;           /* the hold ran out on this suspicion and that was said */
};

struct daemon_calibration {
	struct daemon_calibration_info info;
	struct daemon_hard_iron hard_iron;
	struct daemon_recalibration recal;
	struct heading_engine *engine;   /* where a loaded calibration goes; its site reference */
	struct daemon_note note;         /* a refused file is noted here */
	unsigned long files_refused;     /* damaged or implausible files refused (start, reload, apply) */
	struct daemon_fit_worker worker; /* where fits run */
};

/* Before the first load; 0, or a negative errno with err filled when the fit's eventfd cannot
 * be had. Either way daemon_calibration_free undoes it. */
int daemon_calibration_init(struct daemon_calibration *c, struct heading_engine *engine, struct daemon_note note,
			    struct error_info *err);
/* Readable (EPOLLIN) when a fit has finished: then call daemon_calibration_fit_finished. */
int daemon_calibration_fd(const struct daemon_calibration *c);
/* Collect the finished fits and send the reply of the one still wanted to its client
 * through server ({"action":"fit","state":"fitted",...} or an ERROR). */
void daemon_calibration_fit_finished(struct daemon_calibration *c, struct socket_server *server);
/* Load the file at path into the engine: identity when absent; when damaged, the
 * calibration in force stays if there is one, else identity with every heading flagged
 * "calibration" (HEADING_REJECT_CALIBRATION). */
void daemon_calibration_load(struct daemon_calibration *c, const char *path);
/* Feed a sample taken at monotonic now_s to a recalibration in progress (no-op otherwise);
 * sends progress to its client through server. */
void daemon_calibration_offer(struct daemon_calibration *c, const struct sample *s, struct socket_server *server,
			      double now_s);
/* {"cmd":"calibrate","action":...}: start, progress, cancel, fit, apply, rollback. cfg gives
 * the file and the fit's limit, sensor_part the part's name for the file ("" = unknown).
 * "fit" starts the fit and answers {"action":"progress","state":"fitting"} at once; its own
 * reply follows from daemon_calibration_fit_finished. */
json_t *daemon_calibration_command(struct daemon_calibration *c, const struct config_calibration *cfg,
				   const char *sensor_part, const struct socket_command *cmd,
				   const struct socket_peer *peer, double now_s);
/* The client that started a recalibration went away: cancel it (a fit running is dropped). */
void daemon_calibration_client_gone(struct daemon_calibration *c, uint64_t client_id);
/* [tracking]: hard_iron mode and save interval; they apply from the next
 * daemon_calibration_load (which turns the engine's tracking on or off for the calibration it
 * loads: config_hard_iron_apply, shared with `headingd replay`). */
void daemon_calibration_set_tracking(struct daemon_calibration *c, const struct config_tracking *cfg);
/* After each sample at monotonic now_s: log what the tracker decided, and save a correction
 * it has applied as a new calibration generation at path (the atomic save of apply, the file
 * before it kept as .bak for `calibrate --rollback`), at most once per save interval. */
void daemon_calibration_hard_iron_tick(struct daemon_calibration *c, const char *path, double now_s);
/* The status object's "hard_iron": {"state","offset_change_ut":[3] (since the calibration
 * was fitted: the saves included), "unsaved_change_ut":[3] (the tracker's correction in force,
 * not in the file yet),"sigma_ut":[3],"coverage_deg","detections","accepted","dismissed",
 * "saves"} (new reference). */
json_t *daemon_calibration_hard_iron_status(const struct daemon_calibration *c);
/* Cancels a fit running and waits for its thread (at most one fit step). */
void daemon_calibration_free(struct daemon_calibration *c);

#endif
