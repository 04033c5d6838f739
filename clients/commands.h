/* The subcommands of `gait`. Each lives in its own cmd_*.c file and has the
 * signature of gait_cmd_fn: argv[0] is the subcommand's name. Return values
 * are the process exit codes documented in clients/README.md. */
#ifndef GAIT_CLIENT_COMMANDS_H
#define GAIT_CLIENT_COMMANDS_H

/* Exit codes of `gait` (documented in `gait --help` and clients/README.md). */
enum {
    GAIT_EXIT_OK = 0,
    GAIT_EXIT_FAIL = 1,       /* the operation failed (bad file, bad data, ...) */
    GAIT_EXIT_USAGE = 2,      /* wrong command line */
    GAIT_EXIT_NODAEMON = 3,   /* no daemon answered within the timeout */
    GAIT_EXIT_NOTFOUND = 4,   /* unknown subject / stream / file */
    GAIT_EXIT_REFUSED = 5,    /* the daemon refused the request (quality, limits) */
    GAIT_EXIT_UNKNOWN = 6     /* identify: the walker was not recognised (open set) */
};

typedef int (*gait_cmd_fn)(int argc, char **argv);

/* Offline work on files, through core/ */
int gait_cmd_inspect(int argc, char **argv);
int gait_cmd_calibrate(int argc, char **argv);
int gait_cmd_sim(int argc, char **argv);
int gait_cmd_invdyn(int argc, char **argv);
int gait_cmd_fit(int argc, char **argv);
int gait_cmd_eval(int argc, char **argv);
int gait_cmd_synth(int argc, char **argv);
int gait_cmd_normative(int argc, char **argv);

/* A list of non-negative integers like "1,3,5-9" into set[0..cap) (1 = in
 * it). 0, or -1 when malformed, empty or beyond cap. */
int gc_parse_set(const char *s, unsigned char *set, size_t cap);
/* s one of names[0..n): *out its index, 0; else -1 with "gait CMD: WHAT a|b|..., not 's'". */
int gc_parse_choice(const char *s, const char *const *names, int n, int *out, const char *what, const char *cmd);
int gait_cmd_report(int argc, char **argv);
/* Work with a running gaitd, over DDS only */
int gait_cmd_enroll(int argc, char **argv);
int gait_cmd_identify(int argc, char **argv);
int gait_cmd_list(int argc, char **argv);
int gait_cmd_show(int argc, char **argv);
int gait_cmd_delete(int argc, char **argv);
int gait_cmd_watch(int argc, char **argv);
int gait_cmd_status(int argc, char **argv);
int gait_cmd_replay(int argc, char **argv);
int gait_cmd_bridge(int argc, char **argv);
int gait_cmd_demo(int argc, char **argv);

#endif
