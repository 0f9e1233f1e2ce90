/* daemon: `headingd run`, the imperative shell around the heading engine.
 *
 * One thread, one epoll loop (event_loop): a timerfd polls the sensor at [sensor] rate_hz
 * (or a data-ready GPIO line wakes it), a signalfd takes SIGHUP (reload) and SIGTERM/SIGINT
 * (stop), the socket server's epoll fd serves clients, and a watchdog timerfd pings systemd
 * while the loop is alive. Each sample goes through heading_engine_step and out on LCM and
 * the socket. A failing sensor or LCM is retried with backoff and reported, never fatal. */
#ifndef HEADINGD_DAEMON_H
#define HEADINGD_DAEMON_H

#include <stdbool.h>

#include "headingd/daemon/daemon_config.h"

#define DAEMON_DEFAULT_CONFIG "/etc/headingd/headingd.conf"

/* Run until SIGTERM/SIGINT (or run_seconds). Returns a process exit status: 0 on a clean
 * stop, 1 when start-up failed (bad config, socket in use), with the reason logged. */
int daemon_run(const struct daemon_options *opts);

#endif
