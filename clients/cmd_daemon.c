/* gait enroll/identify/list/show/delete/watch/status (stubs until the daemon lands) */
#include <stdio.h>

#include "commands.h"

static int stub(char **argv)
{
    fprintf(stderr, "gait %s: not implemented yet\n", argv[0]);
    return GAIT_EXIT_FAIL;
}

int gait_cmd_enroll(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_identify(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_list(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_show(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_delete(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_watch(int argc, char **argv) { (void)argc; return stub(argv); }
int gait_cmd_status(int argc, char **argv) { (void)argc; return stub(argv); }
