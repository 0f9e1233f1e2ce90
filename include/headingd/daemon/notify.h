/* notify: the daemon's side of the systemd notification protocol (sd_notify via libsystemd).
 *
 * READY=1 once the event loop runs, STATUS= for humans (systemctl status), WATCHDOG=1 only
 * while the daemon is healthy (so a wedged loop gets restarted by WatchdogSec=), RELOADING=1
 * around SIGHUP, STOPPING=1 on the way out. Outside systemd (no NOTIFY_SOCKET) every call is
 * a cheap no-op that returns 0.
 *
 * The watchdog interval comes from sd_watchdog_enabled() (WATCHDOG_USEC/WATCHDOG_PID); the
 * loop should ping at notify_watchdog_interval_us(), which is half the systemd timeout as
 * sd_watchdog_enabled(3) recommends. */
#ifndef HEADINGD_NOTIFY_H
#define HEADINGD_NOTIFY_H

#include <stdbool.h>
#include <stdint.h>

struct notify {
	bool watchdog_enabled;
	uint64_t watchdog_timeout_us;    /* systemd's WatchdogSec, 0 when disabled */
	uint64_t last_ping_us;           /* monotonic time of the last WATCHDOG=1 sent */
	bool have_ping;
	unsigned long pings_sent;
	unsigned long pings_withheld;    /* unhealthy ticks: systemd will notice */
	int last_rc;                     /* last sd_notify result (negative errno on failure) */
};

/* Read the watchdog settings from the environment. Never fails: a malformed WATCHDOG_USEC
 * just leaves the watchdog off (and is reported in last_rc). */
void notify_init(struct notify *n);

/* 0 when the watchdog is off. */
uint64_t notify_watchdog_interval_us(const struct notify *n);

/* Each returns 0 when sent or no NOTIFY_SOCKET is set, negative errno on failure. status may
 * be NULL. Strings with newlines are cut at the first one (one STATUS line). */
int notify_ready(struct notify *n, const char *status);
int notify_status(struct notify *n, const char *status);
int notify_reloading(struct notify *n, const char *status);
int notify_stopping(struct notify *n, const char *status);

/* Call from the loop every interval: sends WATCHDOG=1 when healthy, nothing otherwise.
 * now_us is CLOCK_MONOTONIC in microseconds (used for last_ping_us). */
int notify_watchdog(struct notify *n, bool healthy, uint64_t now_us);

/* Pure: whether a ping is due at now_us (interval elapsed since the last one, or none yet). */
bool notify_watchdog_due(const struct notify *n, uint64_t now_us);

#endif
