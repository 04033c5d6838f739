/* `gait` on a full disk and on missing input: output that cannot be
 * written (/dev/full) fails the command with a message naming it, whether
 * the command writes a file (gait normative --out) or stdout (gait inspect
 * --json / --csv); a file named that does not exist exits 4, one that
 * cannot be used (empty, truncated, a folder, a named pipe: at once) 1,
 * for every offline command;
 * a file name with a quote and a control character gives valid JSON. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"

/* how many times s occurs in text */
static int occurs(const char *text, const char *s)
{
    int n = 0;
    for (const char *p = text; (p = strstr(p, s)) != NULL; p += strlen(s))
        n++;
    return n;
}

/* run `gait ARGS` with stdout to out_path, its stderr captured in err */
static int run(const char *args, const char *out_path, char *err, size_t cap)
{
    char a[20000];
    snprintf(a, sizeof a, "%s 2>&1 >%s", args, out_path);
    return gait_test_run_gait(a, err, cap);
}

int main(void)
{
    if (access("/dev/full", W_OK) != 0) {
        printf("SKIP: no /dev/full\n");
        return 77;
    }
    char dir[] = "/tmp/gait_cliXXXXXX", args[16384], err[8192], trial[1024];
    if (!mkdtemp(dir))
        return 1;
    snprintf(args, sizeof args, "synth --subjects 1 --strides 3 --out '%s' --seed 5", dir);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 0, "synth: %s", err);
    snprintf(trial, sizeof trial, "%s/synth_000.c3d", dir);

    /* the walker's body of gait replay and gait bridge: bad values are
     * usage errors named before any DDS (exit 2) */
    static const struct {
        const char *args, *says;
    } body[] = {
        { "replay --prosthesis r,shank,1.2,0.35,0.012 X", "--prosthesis SIDE,LINK" },
        { "replay --prosthesis r,knee,1.2,0.35,0.012,0.4 X", "--prosthesis SIDE,LINK" },
        { "replay --prosthesis r,shank,1.2,0.35,0.012,0.4 --prosthesis l,foot,0.8,0.4,0.002,0.2 X",
          "one side only" },
        { "replay --prosthesis r,shank,1,0.3,0.01,0.4 --prosthesis r,shank,1,0.3,0.01,0.4 X",
          "given twice" },
        { "replay --height 3 X", "--height" },
        { "bridge --rate 100 --body-mass 5", "--body-mass" },
    };
    for (size_t q = 0; q < sizeof body / sizeof body[0]; q++) {
        int brc = run(body[q].args, "/dev/null", err, sizeof err);
        GAIT_CHECK(brc == 2 && strstr(err, body[q].says), "gait %s: exit %d, %s", body[q].args,
                   brc, err);
    }

    /* --segment: one parser for gait invdyn, report and fit, the same
     * rules and message (a usage error, before any file is read) */
    static const struct {
        const char *v, *says;
    } seg[] = {
        { "l,shank,1,-50,0.05", "COM '-50' is not a fraction in [0, 1]" },
        { "l,shank,1,2,0.05", "COM '2' is not a fraction in [0, 1]" },
        { "r,shank,2.1,0.30,0.015junk", "INERTIA '0.015junk' is not a number in [0, 10] kg m^2" },
        { "r,shank,2.1,0.30,0.015,", "a comma after INERTIA" },
        { "r,shank,0,0.3,0.01", "MASS '0' is not a number in (0, 50] kg" },
        { "r,shank,1,nan,0.01", "COM 'nan' is not a fraction in [0, 1]" },
        { "r,shank,1,0.3", "no INERTIA" },
        { "left,shank,1,0.3,0.01", "SIDE 'left' is not l or r" },
        { "r,knee,1,0.3,0.01", "LINK 'knee' is not thigh, shank or foot" },
        { "r,shank,1,0.3,0.01 --segment r,shank,1.1,0.3,0.01", "the right shank given twice" },
    };
    static const char *const seg_cmd[] = { "invdyn", "report", "fit" };
    for (size_t q = 0; q < sizeof seg / sizeof seg[0]; q++)
        for (size_t c = 0; c < 3; c++) {
            char says[256];
            snprintf(args, sizeof args, "%s X --segment %s", seg_cmd[c], seg[q].v);
            snprintf(says, sizeof says, "gait %s: --segment '", seg_cmd[c]);
            int src = run(args, "/dev/null", err, sizeof err);
            GAIT_CHECK(src == 2 && strstr(err, says) && strstr(err, seg[q].says) &&
                           strstr(err, "SIDE,LINK,MASS,COM,INERTIA (e.g. r,shank,2.1,0.30,0.015"),
                       "gait %s: exit %d, %s", args, src, err);
        }
    /* the fit's own rule beside them: the links of one side */
    GAIT_CHECK(run("fit X --segment r,shank,1,0.3,0.01 --segment l,foot,1,0.5,0.01", "/dev/null", err,
                   sizeof err) == 2 && strstr(err, "one side only"),
               "fit with segments of both sides: %s", err);

    /* the example a measurement option's message gives is one it takes
     * (--leg-length said "e.g. 0.86,0.103", outside its own range) */
    static const char *const meas[] = { "--leg-length", "--knee-width", "--ankle-width", "--marker-diameter" };
    for (size_t q = 0; q < sizeof meas / sizeof meas[0]; q++) {
        snprintf(args, sizeof args, "inspect '%s/missing.c3d' %s 9", dir, meas[q]);
        GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 2, "%s 9: %s", meas[q], err);
        const char *eg = strstr(err, "(e.g. ");
        char ex[64] = "";
        if (eg)
            sscanf(eg + 6, "%63[^)]", ex);
        snprintf(args, sizeof args, "inspect '%s/missing.c3d' %s %s", dir, meas[q], ex);
        GAIT_CHECK(ex[0] && run(args, "/dev/null", err, sizeof err) == 4, "%s %s (its example): %s", meas[q],
                   ex, err);
    }
    /* gait normative --subject-file: one that does not exist is exit 4,
     * one that cannot be used 1, before any trial (it was "used without
     * its static trial", exit 0) */
    {
        char mp[1024];
        snprintf(mp, sizeof mp, "%s/bad.mp", dir);
        FILE *fm = fopen(mp, "w");
        GAIT_CHECK(fm && fputs("not a subject file\n", fm) >= 0, "%s", mp);
        if (fm)
            fclose(fm);
        snprintf(args, sizeof args, "normative --out '%s/s.json' --subject-file '%s/none.mp' '%s'", dir, dir,
                 trial);
        GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 4 && strstr(err, "none.mp: no such file") &&
                       !strstr(err, "used without"), "normative --subject-file missing: %s", err);
        snprintf(args, sizeof args, "normative --out '%s/s.json' --subject-file '%s' '%s'", dir, mp, trial);
        GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 1 && strstr(err, "subject file: ") &&
                       occurs(err, "bad.mp") == 1, "normative --subject-file unusable: %s", err);
        snprintf(args, sizeof args, "%s/s.json", dir);
        GAIT_CHECK(access(args, F_OK) != 0, "normative wrote a reference with its subject file refused");
        remove(mp);
    }

    /* gait calibrate's help lists what it takes: not --static (STATIC is
     * the standing trial itself) nor --events, both refused, named */
    {
        static char help[1 << 15];
        GAIT_CHECK(gait_test_run_gait("calibrate --help", help, sizeof help) == 0, "calibrate --help");
        GAIT_CHECK(!strstr(help, "--static FILE|auto") && !strstr(help, "--events") && strstr(help, "--subject-file") &&
                       strstr(help, "--knee-width") && strstr(help, "--thigh-rotation"),
                   "calibrate --help: %.200s", help);
        GAIT_CHECK(run("calibrate --static x.c3d y.c3d", "/dev/null", err, sizeof err) == 2 &&
                       strstr(err, "--static is not an option here"), "calibrate --static: %s", err);
        GAIT_CHECK(run("calibrate --events coord y.c3d", "/dev/null", err, sizeof err) == 2 &&
                       strstr(err, "--events is not an option here"), "calibrate --events: %s", err);
    }

    snprintf(args, sizeof args, "inspect '%s' --json", trial);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 0, "inspect --json: %s", err);
    GAIT_CHECK(run(args, "/dev/full", err, sizeof err) == 1, "inspect --json > /dev/full: exit");
    GAIT_CHECK(strstr(err, "writing the output failed") != NULL, "inspect --json message: %s", err);
    snprintf(args, sizeof args, "inspect '%s' --csv", trial);
    GAIT_CHECK(run(args, "/dev/full", err, sizeof err) == 1, "inspect --csv > /dev/full: exit");
    GAIT_CHECK(strstr(err, "No space left") != NULL, "inspect --csv message: %s", err);

    snprintf(args, sizeof args, "normative --out /dev/full '%s'", trial);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 1, "normative --out /dev/full: exit");
    GAIT_CHECK(strstr(err, "/dev/full") && strstr(err, "write failed"), "normative message: %s", err);
    char outp[1024];
    snprintf(outp, sizeof outp, "%s/n.json", dir);
    /* a file named that does not exist is exit 4 before any work (it was
     * skipped, exit 0, a reference written without it) */
    snprintf(args, sizeof args, "normative --out '%s' '%s' '%s/missing.c3d' --json", outp, trial, dir);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 4, "normative with a missing file: %s", err);
    GAIT_CHECK(strstr(err, "missing.c3d: no such file") != NULL, "normative names the missing file: %s", err);
    GAIT_CHECK(access(outp, F_OK) != 0, "normative wrote %s with a trial missing", outp);
    snprintf(args, sizeof args, "normative --out '%s' '%s' --json", outp, trial);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 0, "normative: %s", err);
    GAIT_CHECK(access(outp, R_OK) == 0, "normative wrote %s", outp);

    /* the exit codes of every offline command that reads a trial: 4 for
     * a file that does not exist, 1 for one that does but cannot be used
     * (empty, truncated, a folder), each named */
    {
        char empty[1024], cut[1024], folder[1024], rep[1024], nref[1024];
        snprintf(empty, sizeof empty, "%s/empty.c3d", dir);
        snprintf(cut, sizeof cut, "%s/cut.c3d", dir);
        snprintf(folder, sizeof folder, "%s/folder.c3d", dir);
        snprintf(rep, sizeof rep, "%s/r.html", dir);
        snprintf(nref, sizeof nref, "%s/r.json", dir);
        FILE *fe = fopen(empty, "wb");
        if (fe)
            fclose(fe);
        static char head[3000];
        FILE *fi = fopen(trial, "rb"), *fc = fopen(cut, "wb");
        size_t got = fi ? fread(head, 1, sizeof head, fi) : 0;
        GAIT_CHECK(fc && got == sizeof head && fwrite(head, 1, got, fc) == got, "%s", cut);
        if (fi)
            fclose(fi);
        if (fc)
            fclose(fc);
        GAIT_CHECK(mkdir(folder, 0700) == 0, "mkdir %s", folder);
        /* a named pipe: refused at once, not waited on (it hung) */
        char fifo[1024];
        snprintf(fifo, sizeof fifo, "%s/pipe.c3d", dir);
        GAIT_CHECK(mkfifo(fifo, 0600) == 0, "mkfifo %s", fifo);
        char report_cmd[1100], normative_cmd[1100];
        snprintf(report_cmd, sizeof report_cmd, "report --out '%s'", rep);
        snprintf(normative_cmd, sizeof normative_cmd, "normative --out '%s'", nref);
        const char *const cmds[] = { "inspect", "invdyn", "fit", "sim compare", report_cmd, normative_cmd,
                                     "enroll --subject a --dry-run", "calibrate" };
        char missing[1024];
        snprintf(missing, sizeof missing, "%s/missing.c3d", dir);
        const struct {
            const char *path;
            int code;
        } cases[] = { { missing, 4 }, { empty, 1 }, { cut, 1 }, { folder, 1 }, { fifo, 1 } };
        for (size_t c = 0; c < sizeof cmds / sizeof cmds[0]; c++)
            for (size_t q = 0; q < sizeof cases / sizeof cases[0]; q++) {
                snprintf(args, sizeof args, "%s '%s'", cmds[c], cases[q].path);
                int xrc = run(args, "/dev/null", err, sizeof err);
                GAIT_CHECK(xrc == cases[q].code && strstr(err, cases[q].path), "gait %s: exit %d (want %d), %s",
                           args, xrc, cases[q].code, err);
                /* the file named once ("x.c3d: x.c3d: ..." was said) */
                GAIT_CHECK(occurs(err, cases[q].path) == 1, "gait %s: the file named %d times: %s", args,
                           occurs(err, cases[q].path), err);
            }
        /* the other files named, alike: --forces, --grf, --static, --subject-file */
        static const char *const named[] = { "invdyn '%s' --forces '%s'", "inspect '%s' --grf '%s'",
                                              "fit '%s' --static '%s'", "invdyn '%s' --subject-file '%s'" };
        for (size_t c = 0; c < sizeof named / sizeof named[0]; c++)
            for (size_t q = 0; q < sizeof cases / sizeof cases[0]; q += q ? 1 : 3) { /* missing, folder, pipe */
                snprintf(args, sizeof args, named[c], trial, cases[q].path);
                int xrc = run(args, "/dev/null", err, sizeof err);
                GAIT_CHECK(xrc == cases[q].code && strstr(err, cases[q].path), "gait %s: exit %d (want %d), %s",
                           args, xrc, cases[q].code, err);
            }
        remove(empty);
        remove(cut);
        rmdir(folder);
        unlink(fifo);
        remove(rep);
        remove(nref);
    }

    snprintf(args, sizeof args, "inspect '%s/missing.c3d'", dir);
    GAIT_CHECK(run(args, "/dev/null", err, sizeof err) == 4, "inspect of a missing file: exit");
    GAIT_CHECK(strstr(err, "missing.c3d") != NULL, "inspect names the missing file: %s", err);

    /* JSON naming a file whose name has a quote and a tab: valid JSON,
     * the name escaped (gc_json_str), for every command that prints it */
    char odd[1024];
    snprintf(odd, sizeof odd, "%s/q\"uo\te.c3d", dir);
    GAIT_CHECK(link(trial, odd) == 0, "link %s", odd);
    static const char *const named[] = { "sim compare '%s' --json", "inspect '%s' --json",
                                         "invdyn '%s' --json", "fit '%s' --max-strides 1 --json" };
    static char json[1 << 20];
    for (size_t q = 0; q < sizeof named / sizeof named[0]; q++) {
        snprintf(args, sizeof args, named[q], odd);
        int jrc = gait_test_run_gait(args, json, sizeof json);
        GAIT_CHECK(jrc == 0, "gait %s: exit %d", args, jrc);
        GAIT_CHECK(gait_test_json_valid(json), "gait %s: invalid JSON: %.300s", args, json);
        GAIT_CHECK(strstr(json, "q\\\"uo\\u0009e.c3d") != NULL, "gait %s: the name not escaped: %.300s",
                   args, json);
    }
    GAIT_CHECK(!gait_test_json_valid("{\"file\":\"q\"uote.c3d\"}") &&
                   !gait_test_json_valid("{\"a\":nan}") && !gait_test_json_valid("{\"a\":1,}") &&
                   gait_test_json_valid(" {\"a\":[1,-2.5e3,null,true,\"\\u00e9\"]}\n"),
               "the JSON check itself");
    remove(odd);

    remove(outp);
    remove(trial);
    snprintf(outp, sizeof outp, "%s/synth.csv", dir);
    remove(outp);
    rmdir(dir);
    return gait_test_report();
}
