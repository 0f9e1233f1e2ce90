/* socket_admission: whether a new connection may have a client slot, and when not, the
 * sentence that tells it why. Pure: the server counts, this decides.
 *
 * The last reserved_clients slots, the top reserved_fds descriptors below the open-file limit
 * and more than max_clients_per_uid connections of one user are only for privileged peers
 * (root, the daemon's user, the admin group), so that no member of the socket group can lock
 * them out or leave the daemon without descriptors of its own. A full table or the top
 * descriptors refuse everyone. */
#ifndef HEADINGD_SOCKET_ADMISSION_H
#define HEADINGD_SOCKET_ADMISSION_H

#include <stddef.h>
#include <sys/types.h>

struct socket_admission_limits {
	unsigned max_clients;
	unsigned reserved_clients;     /* kept for privileged peers */
	unsigned max_clients_per_uid;  /* 0 = no limit */
	unsigned reserved_fds;         /* descriptors below the limit clients never take */
};

/* One connection as the server sees it. */
struct socket_admission_request {
	uid_t uid;
	int fd;                        /* its descriptor (they come lowest first) */
	unsigned long long fd_limit;   /* RLIMIT_NOFILE's soft limit; 0 = none */
	unsigned free_slots;
	unsigned of_uid;               /* connections this uid holds already */
};

enum socket_admission_verdict {
	SOCKET_ADMISSION_ADMIT,
	SOCKET_ADMISSION_PRIVILEGED_ONLY,  /* only a privileged peer: why says what the others hear */
	SOCKET_ADMISSION_REFUSE,           /* nobody: why says why */
};

/* why gets the refusal ("the daemon has no free client slot: ...") unless ADMIT. */
enum socket_admission_verdict socket_admission_decide(const struct socket_admission_limits *limits,
						      const struct socket_admission_request *req, char *why,
						      size_t why_size);

#endif
