/* gait: the command-line client of gaitid. One binary, subcommands. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "gait/error.h"
#include "commands.h"

static const struct {
    const char *name;
    gait_cmd_fn fn;
    const char *help;
} commands[] = {
    { "inspect", gait_cmd_inspect, "show what a trial file holds (points, forces, events, strides)" },
    { "sim", gait_cmd_sim, "simulate steps with the MPC gait model, compare with a recording" },
    { "calibrate", gait_cmd_calibrate, "what a session's standing trial measures (Plug-in Gait)" },
    { "invdyn", gait_cmd_invdyn, "joint moments, powers, energy criteria of a trial" },
    { "fit", gait_cmd_fit, "the body model fitted to each stride (MPC-driven simulation)" },
    { "eval", gait_cmd_eval, "identification and deviation figures on a dataset" },
    { "synth", gait_cmd_synth, "a synthetic population of walkers from the simulator" },
    { "normative", gait_cmd_normative, "a normative reference from healthy walkers' trials" },
    { "report", gait_cmd_report, "a gait report of a session's trials (HTML, JSON)" },
    { "enroll", gait_cmd_enroll, "enroll a subject with gaitd" },
    { "identify", gait_cmd_identify, "identify the walker of a trial file with gaitd" },
    { "list", gait_cmd_list, "list the subjects in gaitd's gallery" },
    { "show", gait_cmd_show, "show one subject of the gallery" },
    { "delete", gait_cmd_delete, "delete a subject from the gallery" },
    { "watch", gait_cmd_watch, "print live identification results" },
    { "status", gait_cmd_status, "gaitd's counters and health" },
    { "replay", gait_cmd_replay, "publish recorded trials as live capture streams" },
    { "bridge", gait_cmd_bridge, "publish a live text stream of joint positions as a capture stream" },
    { "demo", gait_cmd_demo, "run the end-to-end demo on built-in defaults" },
};

static void usage(FILE *f)
{
    fprintf(f, "usage: gait COMMAND [OPTIONS] ...\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].help);
    fprintf(f,
            "\n`gait COMMAND --help` describes each command.\n"
            "exit codes: 0 ok, 1 failed, 2 usage, 3 no daemon answered, 4 not found,\n"
            "            5 refused by the daemon, 6 walker not recognised\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return GAIT_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return GAIT_EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("gait %s\n", gait_version());
        return GAIT_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        if (!strcmp(argv[1], commands[i].name)) {
            int rc = commands[i].fn(argc - 1, argv + 1);
            /* output that did not reach its file (a full disk, a closed
             * pipe) is a failure of the command, whatever it printed */
            if (fflush(stdout) != 0 || ferror(stdout)) {
                fprintf(stderr, "gait %s: writing the output failed: %s\n", argv[1],
                        strerror(errno ? errno : EIO));
                if (rc == GAIT_EXIT_OK)
                    rc = GAIT_EXIT_FAIL;
            }
            return rc;
        }
    }
    fprintf(stderr, "gait: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return GAIT_EXIT_USAGE;
}
