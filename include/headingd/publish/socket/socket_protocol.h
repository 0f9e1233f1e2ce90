/* socket_protocol: the Unix socket's newline-delimited JSON, in the manner of gpsd.
 *
 * Pure: parses one command line into a struct and builds the objects the daemon sends.
 * No I/O, no globals, so it can be fuzzed (socket_protocol_parse_command over any bytes).
 *
 * Server -> client objects carry "class":
 *   VERSION  {"class":"VERSION","release":"0.1.0","proto_major":1,"proto_minor":0}  (on connect)
 *   HEADING  the fields of struct heading_output, named as `replay` prints them:
 *            t (s, the sample's monotonic time), utime (us since the Unix epoch), heading_mag,
 *            heading_true, heading_grid, declination, convergence, pitch, roll (deg), field (uT),
 *            dip (deg), valid, reject (array of heading_reject_name strings), reject_mask,
 *            age (s since the last good heading), declination_flagged. Angles that need a
 *            location (true, grid, declination, convergence) are null without one.
 *            The daemon writes it with fixed decimals (socket_line.h): t and
 *            age to 6, angles and field to 9.
 *   RAW      one sample for `record` (raw_csv column names): t, ax, ay, az, mx, my, mz,
 *            saturated, optional temp, optional true_heading_mag/true_pitch/true_roll
 *            (fixed decimals too: t to 6, the rest to 9).
 *   STATUS   struct socket_status (see below).
 *   WATCH    the watch state after a watch command: {"class":"WATCH","enable":..,"raw":..}
 *   ERROR    {"class":"ERROR","message":"..."} (plus "cmd" when the command name was read).
 *
 * Client -> server commands (one JSON object per line, "cmd" names it):
 *   {"cmd":"watch"} / {"cmd":"watch","enable":false} / {"cmd":"watch","raw":true}
 *   {"cmd":"poll"}      -> the latest HEADING
 *   {"cmd":"status"}    -> STATUS
 *   {"cmd":"version"}   -> VERSION
 *   {"cmd":"reload"}    -> re-read the configuration (authorised peers only)
 *   {"cmd":"calibrate","action":"start"|"progress"|"cancel"|"fit"|"apply"|"rollback", ...}
 *                       -> handed with the whole object to the daemon's control callback;
 *                          every action except "progress" needs an authorised peer.
 * Anything else (not JSON, not an object, no/unknown cmd, wrong field types, unknown fields
 * of watch/poll/status/version) is refused with an ERROR and changes nothing. */
#ifndef HEADINGD_SOCKET_PROTOCOL_H
#define HEADINGD_SOCKET_PROTOCOL_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "headingd/base/error_info.h"
#include "headingd/engine/heading.h"
#include "headingd/base/sample.h"

#define SOCKET_PROTO_MAJOR 1
#define SOCKET_PROTO_MINOR 0

enum socket_command_kind {
	SOCKET_CMD_NONE = 0,   /* empty line: nothing to do, no reply */
	SOCKET_CMD_WATCH,
	SOCKET_CMD_POLL,
	SOCKET_CMD_STATUS,
	SOCKET_CMD_VERSION,
	SOCKET_CMD_RELOAD,
	SOCKET_CMD_CALIBRATE,
	SOCKET_CMD_DISRUPTOR,  /* {"cmd":"disruptor","action":"forget","name":NAME}: drop a learnt field */
};

struct socket_command {
	enum socket_command_kind kind;
	const char *name;        /* "watch", ... (static string), NULL for SOCKET_CMD_NONE */
	bool requires_auth;      /* state-changing: root, the daemon's user or the admin group only */
	/* watch */
	bool watch_enable;       /* default true */
	bool watch_raw;          /* default false: also stream RAW objects */
	/* calibrate, disruptor */
	const char *action;      /* points into args; valid while args is held */
	json_t *args;            /* the whole command object (owned reference), NULL for NONE */
};

/* Parse one line (len bytes, no newline needed, need not be NUL-terminated; a trailing
 * '\r' and surrounding blanks are ignored). Returns 0 with *out filled (release it with
 * socket_command_release), or -EINVAL with err->text the message for the ERROR reply and
 * out->name set when the command name was readable (out holds no reference then). */
int socket_protocol_parse_command(const char *line, size_t len, struct socket_command *out,
				  struct error_info *err);
void socket_command_release(struct socket_command *cmd);

/* True for the calibrate actions this protocol knows. */
bool socket_protocol_calibrate_action_known(const char *action);

/* --- builders: each returns a new reference (NULL only when out of memory) --- */
json_t *socket_protocol_build_version(void);
/* utime_us: wall-clock time of the sample (LCM's utime); 0 leaves the field out. */
json_t *socket_protocol_build_heading(const struct heading_output *h, int64_t utime_us);
/* The HEADING reals between "utime" and "valid", in wire order (the LCM message's names):
 * key i and its value in h, for i below SOCKET_HEADING_REAL_COUNT. */
#define SOCKET_HEADING_REAL_COUNT 9
const char *socket_protocol_heading_real_key(size_t i);
double socket_protocol_heading_real(const struct heading_output *h, size_t i);
/* truth may be NULL (a real sensor). */
json_t *socket_protocol_build_raw(const struct sample *s, const struct raw_truth *truth);
/* Add the [disruptors] lines to a RAW object: "disruptors": {NAME: 0|1, ...} in names' order
 * (bit i of lines = names[i] active). -1 when out of memory. */
int socket_protocol_raw_add_lines(json_t *raw, const char *const *names, size_t count, unsigned lines);
json_t *socket_protocol_build_watch(bool enable, bool raw);
/* cmd may be NULL. */
json_t *socket_protocol_build_error(const char *cmd, const char *message);

/* What `status` reports. The daemon fills it; strings may be NULL (then null in JSON) and
 * are only borrowed. NAN numbers become null. */
struct socket_status {
	const char *part;                  /* "LSM303DLHC", "LSM303AGR", "simulator"; NULL = none */
	const char *sensor_state;          /* "ok", "absent", "failing", ... */
	const char *bus;                   /* "/dev/i2c-1", "sim" */
	double rate_configured_hz;
	double rate_measured_hz;
	/* calibration summary */
	bool calibrated;
	const char *calibration_path;
	const char *calibration_method;    /* "ellipsoid", "minmax", "planar", ... */
	const char *calibration_time;      /* ISO 8601 when saved */
	double calibration_residual_pct;   /* fit residual, % of the field */
	double calibration_expected_error_deg;
	bool calibration_has_accel;
	/* gates */
	struct heading_engine_counters counters;
	/* health */
	double uptime_s;
	bool has_heading;
	double last_heading_age_s;         /* seconds since the last good heading */
	unsigned long sensor_errors;
	unsigned long sensor_recoveries;
	const char *lcm_state;             /* "ok", "retrying: <why>" */
	unsigned long lcm_errors;
	const char *last_error;            /* latest error sentence, NULL when none */
	/* socket (the server fills these) */
	unsigned clients;
	unsigned watchers;
	unsigned long clients_dropped;     /* slow readers dropped */
	unsigned long clients_refused;     /* turned away: no free slot, per-uid limit, descriptors */
	unsigned long clients_idle_closed; /* closed after idle_timeout_s neither watching nor asking */
	unsigned long commands_denied;     /* control commands refused by peer_auth */
	/* anything else the daemon wants to add (calibration in progress, ...): its keys are
	 * merged into the object; borrowed, may be NULL. */
	const json_t *extra;
};

/* Defaults: numbers NAN or 0, strings NULL, calibrated false. */
void socket_status_init(struct socket_status *st);
json_t *socket_protocol_build_status(const struct socket_status *st);

/* Serialise obj compactly as one line with its '\n'. Returns a malloc'd buffer (free())
 * and its length in *len, or NULL when out of memory. */
char *socket_protocol_serialize(const json_t *obj, size_t *len);

/* --- the client side (`headingd watch`, `record`, tests) --- */
/* "HEADING", "ERROR", ... or NULL when obj is not an object with a string "class". */
const char *socket_protocol_message_class(const json_t *obj);
/* Read a HEADING object back (null angles -> NAN). Returns 0 or -EINVAL. */
int socket_protocol_parse_heading(const json_t *obj, struct heading_output *h, int64_t *utime_us,
				  struct error_info *err);
/* Read a RAW object back; *has_truth tells whether truth was present (truth may be NULL). */
int socket_protocol_parse_raw(const json_t *obj, struct sample *s, struct raw_truth *truth,
			      bool *has_truth, struct error_info *err);
/* A RAW object's lines: the number of entries in its "disruptors" object (0 without one, at
 * most max), their names (pointers into obj, valid while it is held) and states (bit i). */
size_t socket_protocol_parse_raw_lines(const json_t *obj, const char **names, size_t max, unsigned *lines);

#endif
