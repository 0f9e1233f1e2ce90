/* fuzz_socket_command: socket_protocol_parse_command over any bytes (one line from any local
 * client of the daemon's socket: the most exposed parser).
 *
 * Properties besides memory safety and no leaked reference (LeakSanitizer): 0 or -EINVAL; an
 * error always has a message and holds no JSON; a parsed command has a kind, a name and the
 * whole object; calibrate carries a known action and needs authorisation except "progress";
 * reload needs authorisation; the read-only commands never do. */
#include <errno.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/publish/socket/socket_protocol.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct socket_command cmd;
	struct error_info err;
	char *line = fuzz_exact(data, size);
	int rc = socket_protocol_parse_command(line, size, &cmd, &err);

	FUZZ_REQUIRE(rc == 0 || rc == -EINVAL, "rc %d", rc);
	FUZZ_NOTE("%s", rc == 0 ? (cmd.name ? cmd.name : "(empty line)") : err.text);
	if (rc != 0) {
		FUZZ_REQUIRE(err.code == rc && err.text[0] != '\0', "failure without a message");
		FUZZ_REQUIRE(cmd.args == NULL, "a refused command holds its JSON");
	} else if (cmd.kind == SOCKET_CMD_NONE) {
		FUZZ_REQUIRE(cmd.args == NULL && cmd.name == NULL, "an empty line carries a command");
	} else {
		FUZZ_REQUIRE(cmd.name != NULL && json_is_object(cmd.args), "command without name or object");
		FUZZ_REQUIRE(strcmp(json_string_value(json_object_get(cmd.args, "cmd")), cmd.name) == 0,
			     "name %s does not match the object's cmd", cmd.name);
		switch (cmd.kind) {
		case SOCKET_CMD_CALIBRATE:
			FUZZ_REQUIRE(cmd.action && socket_protocol_calibrate_action_known(cmd.action), "action");
			FUZZ_REQUIRE(cmd.requires_auth == (strcmp(cmd.action, "progress") != 0),
				     "calibrate %s: requires_auth %d", cmd.action, cmd.requires_auth);
			break;
		case SOCKET_CMD_RELOAD:
			FUZZ_REQUIRE(cmd.requires_auth, "reload without authorisation");
			break;
		case SOCKET_CMD_DISRUPTOR:
			FUZZ_REQUIRE(cmd.requires_auth, "disruptor without authorisation");
			FUZZ_REQUIRE(cmd.action && strcmp(cmd.action, "forget") == 0 &&
					     json_is_string(json_object_get(cmd.args, "name")),
				     "disruptor: action or name");
			break;
		case SOCKET_CMD_WATCH:
		case SOCKET_CMD_POLL:
		case SOCKET_CMD_STATUS:
		case SOCKET_CMD_VERSION:
			FUZZ_REQUIRE(!cmd.requires_auth, "%s needs authorisation", cmd.name);
			break;
		case SOCKET_CMD_NONE:
			break;
		}
		socket_command_release(&cmd);
	}
	free(line);
	return 0;
}
