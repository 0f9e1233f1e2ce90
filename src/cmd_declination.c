/* cmd_declination: placeholder until the command is built (see the open issues). */
#include <stdio.h>

#include "headingd/commands.h"

int cmd_declination_main(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	fprintf(stderr, "headingd declination: not built yet\n");
	return 1;
}
