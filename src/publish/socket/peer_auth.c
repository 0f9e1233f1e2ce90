/* peer_auth: authorisation of socket peers (see include/headingd/publish/socket/peer_auth.h). */
#include "headingd/publish/socket/peer_auth.h"

#include <errno.h>
#include <grp.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void say_allowed(char *message, size_t size, const struct peer_identity *peer, const char *reason)
{
	if (message && size > 0)
		snprintf(message, size, "allowed: uid %lu (pid %ld) %s", (unsigned long)peer->uid,
			 (long)peer->pid, reason);
}

bool peer_auth_decide(const struct peer_auth_policy *policy, const struct peer_identity *peer,
		      char *message, size_t message_size)
{
	size_t i;

	if (peer->uid == 0) {
		say_allowed(message, message_size, peer, "is root");
		return true;
	}
	if (peer->uid == policy->daemon_uid) {
		say_allowed(message, message_size, peer, "is the daemon's user");
		return true;
	}
	if (policy->has_admin_group) {
		bool member = peer->gid == policy->admin_gid;

		for (i = 0; !member && peer->groups_known && i < peer->group_count && i < PEER_AUTH_MAX_GROUPS; i++)
			member = peer->groups[i] == policy->admin_gid;
		if (member) {
			say_allowed(message, message_size, peer, "is in the admin group");
			return true;
		}
		if (message && message_size > 0) {
			const char *name = policy->admin_group_name ? policy->admin_group_name : "the admin group";

			snprintf(message, message_size,
				 "permission denied: uid %lu is not root, the daemon's user or a member of %s "
				 "(gid %lu); run it with sudo or add the user to that group and log in again",
				 (unsigned long)peer->uid, name, (unsigned long)policy->admin_gid);
		}
		return false;
	}
	if (message && message_size > 0)
		snprintf(message, message_size,
			 "permission denied: uid %lu is not root or the daemon's user and no admin_group is "
			 "configured; run it with sudo or set admin_group in the daemon's config",
			 (unsigned long)peer->uid);
	return false;
}

bool peer_auth_check(const struct peer_auth_policy *policy, const struct peer_identity *peer,
		     char *message, size_t message_size)
{
	struct peer_identity id = *peer;

	if (id.uid != 0 && id.uid != policy->daemon_uid && policy->has_admin_group)
		peer_auth_lookup_groups(&id, NULL);
	return peer_auth_decide(policy, &id, message, message_size);
}

int peer_auth_lookup_groups(struct peer_identity *peer, struct error_info *err)
{
	struct passwd pw, *found = NULL;
	char buf[4096];
	int n = PEER_AUTH_MAX_GROUPS;
	int rc;

	peer->groups_known = false;
	peer->group_count = 0;
	rc = getpwuid_r(peer->uid, &pw, buf, sizeof(buf), &found);
	if (rc != 0 || !found)
		return error_info_set(err, rc ? -rc : -ENOENT,
				      "uid %lu has no user database entry: only its primary group is checked",
				      (unsigned long)peer->uid);
	/* getgrouplist returns -1 when more than n groups exist: the first n are still filled
	 * and n is set to the real count; a truncated list can only under-authorise. */
	if (getgrouplist(pw.pw_name, peer->gid, peer->groups, &n) < 0 && n > PEER_AUTH_MAX_GROUPS)
		n = PEER_AUTH_MAX_GROUPS;
	if (n < 0)
		n = 0;
	peer->group_count = (size_t)n;
	peer->groups_known = true;
	return 0;
}

int peer_auth_resolve_group(const char *name, gid_t *gid, struct error_info *err)
{
	struct group gr, *found = NULL;
	char buf[4096];
	char *end;
	unsigned long numeric;
	int rc;

	if (!name || !name[0])
		return error_info_set(err, -EINVAL, "empty group name: give a group name or leave the key out");
	rc = getgrnam_r(name, &gr, buf, sizeof(buf), &found);
	if (rc == 0 && found) {
		*gid = gr.gr_gid;
		return 0;
	}
	errno = 0;
	numeric = strtoul(name, &end, 10);
	if (errno == 0 && *end == '\0' && numeric < (unsigned long)(gid_t)-1) {
		*gid = (gid_t)numeric;
		return 0;
	}
	return error_info_set(err, -ENOENT,
			      "group \"%s\" does not exist: create it (groupadd %s, or install the package's "
			      "sysusers file) or change the setting", name, name);
}
