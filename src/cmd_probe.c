/* cmd_probe: placeholder until the command is built (see the open issues). */
#include <stdio.h>

#include "headingd/commands.h"

int cmd_probe_main(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	fprintf(stderr, "headingd probe: not built yet\n");
	return 1;
}
