/* `gait synth` end to end: a small population is written, every C3D file
 * reads back through the io readers and the kinematics (strides found) in
 * `gait sim compare`, whose knee figures on the synthetic walkers stay
 * within 10 % of leg length. Exit codes of bad usage. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

static int run(const char *args, char *out, size_t cap)
{
    return gait_test_run_gait(args, out, cap);
}

static double field(const char *json, const char *name)
{
    return gait_test_json_number(json, name);
}

/* a synth output folder of n walkers removed */
static void remove_synth(const char *dir, int n)
{
    char path[4200];
    for (int s = 0; s < n; s++) {
        snprintf(path, sizeof path, "%s/synth_%03d.c3d", dir, s);
        remove(path);
    }
    snprintf(path, sizeof path, "%s/synth.csv", dir);
    remove(path);
    rmdir(dir);
}

int main(void)
{
    char dir[] = "/tmp/gait_synthXXXXXX", args[8192], out[8192];
    if (!mkdtemp(dir))
        return 1;
    snprintf(args, sizeof args, "synth --subjects 2 --strides 2 --out '%s' --seed 3 --asymmetry left:0.15", dir);
    GAIT_CHECK(run(args, out, sizeof out) == 0, "synth run");
    char path[4200];
    snprintf(path, sizeof path, "%s/synth.csv", dir);
    FILE *f = fopen(path, "r");
    int lines = 0;
    char line[1024];
    while (f && fgets(line, sizeof line, f))
        lines++;
    if (f)
        fclose(f);
    GAIT_CHECK(lines == 3, "synth.csv has %d lines", lines);
    for (int s = 0; s < 2; s++) {
        snprintf(path, sizeof path, "%s/synth_%03d.c3d", dir, s);
        unsigned char h[4] = { 0 };
        f = fopen(path, "rb");
        GAIT_CHECK(f && fread(h, 1, 4, f) == 4 && h[1] == 0x50, "%s is not a C3D file", path);
        if (f)
            fclose(f);
        snprintf(args, sizeof args, "sim compare '%s' --json", path);
        int rc = run(args, out, sizeof out);
        printf("synth_%03d: %s", s, out);
        GAIT_CHECK(rc == 0, "compare on %s: exit %d", path, rc);
        GAIT_CHECK(field(out, "steps") >= 2, "compare on %s: steps", path);
        /* a plausible walker: its own knees within 10 % of leg length of the
         * model re-fitted to it (real recordings: < 5 %, tests/data/sim) */
        GAIT_CHECK(field(out, "max_pct_leg") < 10.0, "compare on %s: max %.2f %%", path, field(out, "max_pct_leg"));
        remove(path);
    }
    snprintf(path, sizeof path, "%s/synth.csv", dir);
    remove(path);
    rmdir(dir);
    /* every walker walks all its strides: a draw the model cannot carry
     * through is drawn again (seed 17 had a subject diverge in its second
     * step, which cut its walk to 0.47 s) */
    char dir2[] = "/tmp/gait_synthXXXXXX";
    GAIT_CHECK(mkdtemp(dir2) != NULL, "mkdtemp");
    snprintf(args, sizeof args, "synth --subjects 3 --strides 10 --out '%s' --seed 17", dir2);
    GAIT_CHECK(run(args, out, sizeof out) == 0, "synth run, seed 17");
    snprintf(path, sizeof path, "%s/synth.csv", dir2);
    f = fopen(path, "r");
    lines = 0;
    while (f && fgets(line, sizeof line, f)) {
        unsigned frames = 0, draws = 0;
        char *c = strrchr(line, ',');
        if (lines++ == 0 || !c)
            continue;
        draws = (unsigned)atoi(c + 1);
        *c = 0;
        c = strrchr(line, ',');
        frames = c ? (unsigned)atoi(c + 1) : 0;
        /* 20 steps of >= 0.34 s at 100 Hz */
        GAIT_CHECK(frames >= 680 && draws >= 1, "subject line %d: %u frames, %u draws", lines - 1,
                   frames, draws);
    }
    if (f)
        fclose(f);
    GAIT_CHECK(lines == 4, "synth.csv (seed 17) has %d lines", lines);
    remove_synth(dir2, 3);
    GAIT_CHECK(run("synth --subjects 0 --strides 1 --out /tmp/x", out, sizeof out) == 2, "bad count: exit 2");
    GAIT_CHECK(run("synth --subjects 1 --strides 1 --out /tmp/x --asymmetry up:0.1", out, sizeof out) == 2,
               "bad asymmetry: exit 2");
    GAIT_CHECK(run("synth --subjects 1 --strides 1 --out /tmp/x --mass-spread 0.4", out, sizeof out) == 2,
               "--mass-spread beyond 0.3: exit 2");
    /* walkers off the table: their log mass scales in synth.csv, within
     * the uniform draw's range (sd 0.2: +-0.35, the foot's +-0.52) */
    char dir3[] = "/tmp/gait_synthXXXXXX";
    GAIT_CHECK(mkdtemp(dir3) != NULL, "mkdtemp");
    snprintf(args, sizeof args, "synth --subjects 2 --strides 1 --out '%s' --seed 5 --mass-spread 0.2", dir3);
    GAIT_CHECK(run(args, out, sizeof out) == 0, "synth --mass-spread run");
    snprintf(path, sizeof path, "%s/synth.csv", dir3);
    f = fopen(path, "r");
    lines = 0;
    int off_table = 0;
    while (f && fgets(line, sizeof line, f)) {
        double ml[3];
        char file[64], side[16];
        int subj;
        double leg, kg, T, amp, asym;
        if (lines++ == 0) {
            GAIT_CHECK(strstr(line, ",thigh_mass_log,shank_mass_log,foot_mass_log,frames,draws") != NULL,
                       "synth.csv header: %s", line);
            continue;
        }
        GAIT_CHECK(sscanf(line, "%d,%63[^,],%lf,%lf,%lf,%lf,%15[^,],%lf,%lf,%lf,%lf", &subj, file, &leg, &kg, &T,
                          &amp, side, &asym, &ml[0], &ml[1], &ml[2]) == 11,
                   "synth.csv line: %s", line);
        for (int q = 0; q < 3; q++) {
            GAIT_CHECK(fabs(ml[q]) <= (q == 2 ? 0.52 : 0.35), "log mass scale %d: %g", q, ml[q]);
            off_table += ml[q] != 0.0;
        }
    }
    if (f)
        fclose(f);
    GAIT_CHECK(lines == 3 && off_table == 6, "synth.csv: %d lines, %d scales off the table", lines, off_table);
    remove_synth(dir3, 2);
    GAIT_CHECK(run("synth --help", out, sizeof out) == 0, "--help");
    return gait_test_report();
}
