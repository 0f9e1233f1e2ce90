/* daemon_sample: the per-sample path of the running daemon: the sample timer's and the
 * data-ready line's events, one poll of the sensor, the heading engine's step and the
 * heading (and raw sample) out on the socket and LCM.
 *
 * Private to src/daemon/: it runs on struct daemon (daemon_state.h); daemon.c opens the
 * timer and the line and watches them with these handlers. */
#ifndef HEADINGD_SRC_DAEMON_SAMPLE_H
#define HEADINGD_SRC_DAEMON_SAMPLE_H

#include <stdint.h>

struct daemon;

/* One poll of the sensor and, when it has new data, one heading out. */
void daemon_sample_process(struct daemon *d);

/* The sample timer's handler (ctx = the daemon): one sample per expiration read. */
void daemon_sample_on_timer(void *ctx, int fd, uint32_t events);

/* The data-ready line's handler (ctx = the daemon): the edge serviced, then one sample. */
void daemon_sample_on_drdy_edge(void *ctx, int fd, uint32_t events);

#endif
