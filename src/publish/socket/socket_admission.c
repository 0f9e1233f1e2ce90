/* socket_admission: who may have a client slot (socket_admission.h). */
#include "headingd/publish/socket/socket_admission.h"

#include <stdio.h>

enum socket_admission_verdict socket_admission_decide(const struct socket_admission_limits *limits,
						      const struct socket_admission_request *req, char *why,
						      size_t why_size)
{
	if (req->free_slots == 0) {
		snprintf(why, why_size, "the daemon has no free client slot: all %u are in use; try again later "
			 "or raise [socket] max_clients", limits->max_clients);
		return SOCKET_ADMISSION_REFUSE;
	}
	/* Descriptors come lowest first: a client's above the line means nearly all are taken. */
	if (req->fd_limit > 0 && (unsigned long long)req->fd + limits->reserved_fds >= req->fd_limit) {
		snprintf(why, why_size, "the daemon has no free client slot: it is keeping its last %u file "
			 "descriptors for itself (limit %llu); raise LimitNOFILE or lower [socket] max_clients",
			 limits->reserved_fds, req->fd_limit);
		return SOCKET_ADMISSION_REFUSE;
	}
	if (req->free_slots <= limits->reserved_clients) {
		snprintf(why, why_size, "the daemon has no free client slot: the last %u are kept for root, the "
			 "daemon's user and [socket] admin_group; try again later", limits->reserved_clients);
		return SOCKET_ADMISSION_PRIVILEGED_ONLY;
	}
	if (limits->max_clients_per_uid > 0 && req->of_uid >= limits->max_clients_per_uid) {
		snprintf(why, why_size, "the daemon has no free client slot for uid %ld: it holds %u connections, "
			 "the most [socket] max_clients_per_uid allows; close one", (long)req->uid, req->of_uid);
		return SOCKET_ADMISSION_PRIVILEGED_ONLY;
	}
	return SOCKET_ADMISSION_ADMIT;
}
