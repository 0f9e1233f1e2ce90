/* cmd_replay: placeholder until the command is built (see the open issues). */
#include <stdio.h>

#include "headingd/commands.h"

int cmd_replay_main(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	fprintf(stderr, "headingd replay: not built yet\n");
	return 1;
}
