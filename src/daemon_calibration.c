/* daemon_calibration: stored calibration and live recalibration (see daemon_calibration.h). */
#include "headingd/daemon_calibration.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "headingd/daemon_state.h"
#include "headingd/log.h"

void daemon_calibration_load(struct daemon_state *d)
{
	struct calibration cal;

	calibration_identity(&cal);
	memset(&d->calibration, 0, sizeof(d->calibration));
	heading_engine_set_calibration(&d->engine, &cal);
}

void daemon_calibration_offer(struct daemon_state *d, const struct sample *s)
{
	(void)d;
	(void)s;
}

json_t *daemon_calibration_command(struct daemon_state *d, const struct socket_command *cmd,
				   const struct socket_peer *peer)
{
	(void)d;
	(void)peer;
	return socket_protocol_build_error(cmd->name, "recalibration is not available yet");
}

void daemon_calibration_client_gone(struct daemon_state *d, uint64_t client_id)
{
	(void)d;
	(void)client_id;
}

void daemon_calibration_free(struct daemon_state *d)
{
	(void)d;
}
