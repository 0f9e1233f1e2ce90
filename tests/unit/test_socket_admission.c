/* test_socket_admission: the slot policy against each of its limits, at and beside the
 * boundary (socket_server's tests exercise the same rules through real connections). */
#include <string.h>

#include "check.h"
#include "headingd/publish/socket/socket_admission.h"

static const struct socket_admission_limits limits = {
	.max_clients = 6, .reserved_clients = 2, .max_clients_per_uid = 3, .reserved_fds = 32,
};

static enum socket_admission_verdict decide(unsigned free_slots, unsigned of_uid, int fd, char *why)
{
	struct socket_admission_request req = {
		.uid = 1000, .fd = fd, .fd_limit = 1024, .free_slots = free_slots, .of_uid = of_uid,
	};

	why[0] = '\0';
	return socket_admission_decide(&limits, &req, why, 256);
}

int main(void)
{
	char why[256];

	CHECK_INT_EQ(decide(6, 0, 10, why), SOCKET_ADMISSION_ADMIT);
	CHECK(why[0] == '\0');
	/* the reserve: free slots above it admit anyone, at it only the privileged */
	CHECK_INT_EQ(decide(3, 0, 10, why), SOCKET_ADMISSION_ADMIT);
	CHECK_INT_EQ(decide(2, 0, 10, why), SOCKET_ADMISSION_PRIVILEGED_ONLY);
	CHECK_MSG(strstr(why, "the last 2 are kept for root") != NULL, "%s", why);
	/* per uid: below the limit admitted, at it only the privileged, naming the uid */
	CHECK_INT_EQ(decide(5, 2, 10, why), SOCKET_ADMISSION_ADMIT);
	CHECK_INT_EQ(decide(5, 3, 10, why), SOCKET_ADMISSION_PRIVILEGED_ONLY);
	CHECK_MSG(strstr(why, "for uid 1000") && strstr(why, "holds 3 connections"), "%s", why);
	/* a full table and the top descriptors refuse everyone */
	CHECK_INT_EQ(decide(0, 0, 10, why), SOCKET_ADMISSION_REFUSE);
	CHECK_MSG(strstr(why, "all 6 are in use") != NULL, "%s", why);
	CHECK_INT_EQ(decide(6, 0, 1024 - 33, why), SOCKET_ADMISSION_ADMIT);
	CHECK_INT_EQ(decide(6, 0, 1024 - 32, why), SOCKET_ADMISSION_REFUSE);
	CHECK_MSG(strstr(why, "its last 32 file descriptors") && strstr(why, "limit 1024"), "%s", why);
	/* no open-file limit: the descriptor never refuses */
	{
		struct socket_admission_request req = { .uid = 0, .fd = 1 << 30, .fd_limit = 0, .free_slots = 6 };

		CHECK_INT_EQ(socket_admission_decide(&limits, &req, why, sizeof(why)), SOCKET_ADMISSION_ADMIT);
	}
	return check_exit();
}
