/* clock: the two clocks headingd reads. CLOCK_MONOTONIC for every interval, timeout and
 * sample time (it never jumps with NTP or the user); CLOCK_REALTIME only for the wall-clock
 * stamp LCM's utime carries. */
#ifndef HEADINGD_CLOCK_H
#define HEADINGD_CLOCK_H

#include <stdint.h>

/* Seconds of CLOCK_MONOTONIC. */
double clock_monotonic_s(void);

/* Microseconds since the Unix epoch (CLOCK_REALTIME). */
int64_t clock_realtime_us(void);

#endif
