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

/* Whether url may be handed to lcm_create: only the providers the README documents, with
 * the options LCM 1.3.1 reads for them:
 *   udpm://[GROUP][:PORT][?OPT=V&...]  GROUP an IPv4 multicast address; OPT ttl (0-255),
 *                                      recv_buf_size (1 to 2^30 bytes), transmit_only
 *                                      (true/false), each once
 *   memq://                            no address, no options
 *   tcpq://[HOST][:PORT]               HOST a name or IPv4 address, no options
 * Everything else is refused: file:// above all (LCM's log provider creates or overwrites
 * the file it names, as the daemon's user: root outside systemd), unknown providers and
 * unknown or repeated options (LCM would only print them to stderr). Pure: no I/O, nothing
 * is resolved or opened. 0, or -EINVAL with the reason in why ("provider 'file' is not
 * allowed: ..."). */
int lcm_url_check(const char *url, char *why, size_t why_len);

/* For a udpm:// URL, the multicast group and port it names (LCM's defaults fill gaps):
 * 0, or -EINVAL for another provider or a malformed address. */
struct sockaddr_in;
int lcm_url_udpm_target(const char *url, struct sockaddr_in *addr);

/* LCM's udpm provider tests itself when the first subscription starts: it sends a packet to
 * its own group and waits up to 10 s for it to come back, blocking the caller (the event
 * loop, past the watchdog) whenever the route exists but multicast is not looped back (a
 * firewall, an interface without MULTICAST). This asks the same question bounded by
 * timeout_ms: join the group, send a nonce, wait for it. 0 when it came back, or when the
 * question cannot be asked here (not udpm, no socket: LCM then tries itself); -EHOSTUNREACH
 * when it did not come back in time, or the negative errno of the send. */
int lcm_url_udpm_loopback_probe(const char *url, int timeout_ms);

#endif
