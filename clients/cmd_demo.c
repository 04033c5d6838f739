/* gait demo (stub until its issue lands) */
#include <stdio.h>

#include "commands.h"

int gait_cmd_demo(int argc, char **argv)
{
    (void)argc;
    fprintf(stderr, "gait %s: not implemented yet\n", argv[0]);
    return GAIT_EXIT_FAIL;
}
