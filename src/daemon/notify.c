/* notify: sd_notify wrapper (see include/headingd/daemon/notify.h). */
#include "headingd/daemon/notify.h"

#include <stdio.h>
#include <string.h>
#include <systemd/sd-daemon.h>

/* STATUS= is a single line; systemd shows it verbatim in `systemctl status`. */
#define NOTIFY_STATUS_MAX 256

void notify_init(struct notify *n)
{
	uint64_t usec = 0;
	int rc;

	memset(n, 0, sizeof(*n));
	/* unset_environment = 0: a re-exec after a crash keeps the settings; WATCHDOG_PID makes
	 * sure children never inherit the duty. */
	rc = sd_watchdog_enabled(0, &usec);
	n->last_rc = rc < 0 ? rc : 0;
	n->watchdog_enabled = rc > 0 && usec > 0;
	n->watchdog_timeout_us = n->watchdog_enabled ? usec : 0;
}

uint64_t notify_watchdog_interval_us(const struct notify *n)
{
	return n->watchdog_enabled ? n->watchdog_timeout_us / 2 : 0;
}

static void copy_line(char *dst, size_t size, const char *src)
{
	size_t i;

	for (i = 0; src && src[i] && src[i] != '\n' && i + 1 < size; i++)
		dst[i] = src[i];
	dst[i] = '\0';
}

/* state is "READY=1", "RELOADING=1", ... or NULL for a status-only message. */
static int send_state(struct notify *n, const char *state, const char *status)
{
	char line[NOTIFY_STATUS_MAX];
	char message[NOTIFY_STATUS_MAX + 32];
	int rc;

	copy_line(line, sizeof(line), status);
	if (state && status)
		snprintf(message, sizeof(message), "%s\nSTATUS=%s", state, line);
	else if (state)
		snprintf(message, sizeof(message), "%s", state);
	else
		snprintf(message, sizeof(message), "STATUS=%s", line);
	rc = sd_notify(0, message);
	n->last_rc = rc < 0 ? rc : 0;
	return rc < 0 ? rc : 0;
}

int notify_ready(struct notify *n, const char *status)
{
	return send_state(n, "READY=1", status);
}

int notify_status(struct notify *n, const char *status)
{
	return send_state(n, NULL, status ? status : "");
}

int notify_reloading(struct notify *n, const char *status)
{
	return send_state(n, "RELOADING=1", status);
}

int notify_stopping(struct notify *n, const char *status)
{
	return send_state(n, "STOPPING=1", status);
}

bool notify_watchdog_due(const struct notify *n, uint64_t now_us)
{
	uint64_t interval = notify_watchdog_interval_us(n);

	if (interval == 0)
		return false;
	return !n->have_ping || now_us - n->last_ping_us >= interval;
}

int notify_watchdog(struct notify *n, bool healthy, uint64_t now_us)
{
	int rc;

	if (!n->watchdog_enabled)
		return 0;
	if (!healthy) {
		/* Withholding the ping is the point: systemd restarts a daemon that stays unhealthy
		 * for WatchdogSec. */
		n->pings_withheld++;
		return 0;
	}
	rc = send_state(n, "WATCHDOG=1", NULL);
	if (rc == 0) {
		n->last_ping_us = now_us;
		n->have_ping = true;
		n->pings_sent++;
	}
	return rc;
}
