/* peer_auth: who may change the daemon's state through the socket.
 *
 * State-changing commands (reload, calibrate start/cancel/fit/apply/rollback) are allowed
 * for root, for the daemon's own user and for members (primary or supplementary) of a
 * configured admin group; everyone else who can reach the socket (its group) may read.
 * The identity comes from SO_PEERCRED, which the kernel fills at connect time, so a client
 * cannot forge it.
 *
 * peer_auth_decide is pure; peer_auth_lookup_groups is the shell part (NSS lookup). */
#ifndef HEADINGD_PEER_AUTH_H
#define HEADINGD_PEER_AUTH_H

#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

#include "headingd/base/error_info.h"

#define PEER_AUTH_MAX_GROUPS 64

struct peer_identity {
	pid_t pid;
	uid_t uid;
	gid_t gid;                              /* primary gid from SO_PEERCRED */
	size_t group_count;                     /* supplementary groups of uid (may include gid) */
	gid_t groups[PEER_AUTH_MAX_GROUPS];
	bool groups_known;                      /* false when the lookup failed or was not done */
};

struct peer_auth_policy {
	uid_t daemon_uid;
	bool has_admin_group;
	gid_t admin_gid;
	const char *admin_group_name;           /* for messages; may be NULL */
};

/* Decide; writes a sentence for the client into message (either "allowed: ..." or the
 * refusal with what to do about it). Returns true when allowed. message may be NULL. */
bool peer_auth_decide(const struct peer_auth_policy *policy, const struct peer_identity *peer,
		      char *message, size_t message_size);

/* peer_auth_decide on a peer known only by its SO_PEERCRED (groups not looked up): the
 * groups are looked up only when the quick checks (root, the daemon's user) do not decide
 * and an admin group is configured. message may be NULL. */
bool peer_auth_check(const struct peer_auth_policy *policy, const struct peer_identity *peer,
		     char *message, size_t message_size);

/* Fill peer->groups with the supplementary groups of peer->uid from the user database
 * (getpwuid_r + getgrouplist). On failure groups_known stays false and the decision falls
 * back to uid/primary gid only. Returns 0 or a negative errno. */
int peer_auth_lookup_groups(struct peer_identity *peer, struct error_info *err);

/* Resolve a group name for the policy. Returns 0, or -ENOENT with a message naming the
 * group and how to create it. */
int peer_auth_resolve_group(const char *name, gid_t *gid, struct error_info *err);

#endif
