/* test_daemon_config: which [socket] changes a reload can only warn about (the server takes
 * them at start), named so the warning tells the user which keys wait for a restart. */
#include <string.h>

#include "check.h"

#define CHECK_NAMES(expected) CHECK_MSG(strcmp(names, expected) == 0, "names \"%s\", expected \"%s\"", names, expected)
#include "headingd/config/config_settings.h"
#include "headingd/daemon/daemon_config.h"

int main(void)
{
	struct headingd_config cfg;
	struct config_socket old, fresh;
	char names[160];

	config_defaults(&cfg);
	old = fresh = cfg.socket;
	CHECK_INT_EQ((int)daemon_config_socket_restart_keys(&fresh, &old, names, sizeof(names)), 0);
	CHECK_NAMES("");

	/* admin_group is applied live (socket_server_set_admin_group): never listed */
	strcpy(fresh.admin_group, "robots");
	CHECK_INT_EQ((int)daemon_config_socket_restart_keys(&fresh, &old, names, sizeof(names)), 0);

	fresh.max_clients = old.max_clients + 4;
	fresh.idle_timeout_s = old.idle_timeout_s + 1.0;
	strcpy(fresh.path, "/run/elsewhere.sock");
	CHECK_INT_EQ((int)daemon_config_socket_restart_keys(&fresh, &old, names, sizeof(names)), 3);
	CHECK_NAMES("path, max_clients, idle_timeout_s");

	/* a short buffer truncates the names, never the count */
	CHECK_INT_EQ((int)daemon_config_socket_restart_keys(&fresh, &old, names, 8), 3);
	CHECK_NAMES("path, m");
	return check_exit();
}
