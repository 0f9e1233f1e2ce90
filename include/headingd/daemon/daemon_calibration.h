/* daemon_calibration: the calibration inside the running daemon: loading the stored file at
 * start-up (a corrupt file is refused with a clear message and the daemon runs uncalibrated,
 * its headings flagged), and recalibration through the socket: collect samples while the
 * user tumbles the robot, fit with the heading engine's ladder, save atomically and apply at
 * once, or roll back to the previous file. */
#ifndef HEADINGD_DAEMON_CALIBRATION_H
#define HEADINGD_DAEMON_CALIBRATION_H

#include <jansson.h>

#include "headingd/base/sample.h"
#include "headingd/publish/socket/socket_protocol.h"
#include "headingd/publish/socket/socket_server.h"

struct daemon_state;

/* Load cfg.calibration.file into d->engine (identity when absent or refused). */
void daemon_calibration_load(struct daemon_state *d);
/* Feed a sample to a recalibration in progress (no-op otherwise); sends progress. */
void daemon_calibration_offer(struct daemon_state *d, const struct sample *s);
/* {"cmd":"calibrate","action":...}: start, progress, cancel, fit, apply, rollback. */
json_t *daemon_calibration_command(struct daemon_state *d, const struct socket_command *cmd,
				   const struct socket_peer *peer);
/* The client that started a recalibration went away: cancel it. */
void daemon_calibration_client_gone(struct daemon_state *d, uint64_t client_id);
void daemon_calibration_free(struct daemon_state *d);

#endif
