/* lcm_url: an LCM provider URL ("udpm://239.255.76.67:7667?ttl=0", "memq://", ...): the
 * multicast group and port a udpm URL names, and why lcm_create on a URL failed.
 *
 * LCM 1.3.1's lcm_create only returns NULL (and prints to stderr), so both the publisher and
 * the odometry receiver ask here what went wrong and what the user can do about it. */
#ifndef HEADINGD_LCM_URL_H
#define HEADINGD_LCM_URL_H

#include "headingd/base/error_info.h"

/* LCM's own udpm default group and port, with ttl=0 so packets never leave the host unless
 * the user asks for it. */
#define LCM_URL_DEFAULT "udpm://239.255.76.67:7667?ttl=0"

/* The reason lcm_create(url) failed, into err; returns the negative errno chosen. Judged from
 * the URL alone, except for udpm, where the kernel is asked whether there is a route to the
 * group (a UDP connect, which sends nothing). fallback: what else the user can do when the
 * network is at fault, appended as ", or ..."; NULL = the publisher's (set [lcm] url =
 * memq://). */
int lcm_url_diagnose(const char *url, const char *fallback, struct error_info *err);

/* For a udpm:// URL, the multicast group and port it names (LCM's defaults fill gaps):
 * 0, or -EINVAL for another provider or a malformed address. */
struct sockaddr_in;
int lcm_url_udpm_target(const char *url, struct sockaddr_in *addr);

#endif
