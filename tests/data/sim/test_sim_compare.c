/* Data test of `gait sim compare`: the knees of the 5- and 7-link MPC
 * simulations against the recordings themselves (Winter's table A.1,
 * OpenSim subject01, a C3D gait trial), as the paper's figures 4 to 7.
 * Prints every figure; asserts the paper's < 5 % of leg length bound for
 * the default reference (closed-form ballistic pieces between 5 recorded
 * poses per step, the stance knee's flexion held between them) on all four
 * recordings, newwalk.c3d included, and reports whether < 2 % is met. The
 * paper's pure two-pose ballistic reference and its reduction with the
 * stance knee a ballistic mode are run and printed too (not asserted: the
 * first departs from real swing, the second from newwalk's flexed stance
 * knee), the latter on newwalk at two control rates (the faster tracks
 * better). Also: the PNG plots, exit codes. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"


static double field(const char *json, const char *name)
{
    return gait_test_json_number(json, name);
}

/* Run gait with args; stdout into out; returns the exit status. */
static int run(const char *args, char *out, size_t cap)
{
    return gait_test_run_gait(args, out, cap);
}

static const char *keys[4] = { "knee_swing_x_pct_leg", "knee_swing_y_pct_leg", "knee_stance_x_pct_leg",
                               "knee_stance_y_pct_leg" };

static double compare(const char *path, const char *label, int model, const char *ref, const char *knee,
                      int assert_bound, int min_steps)
{
    char args[6000], out[8192];
    snprintf(args, sizeof args, "sim compare '%s' --model %d --reference %s --stance-knee %s --json", path, model,
             ref, knee);
    int rc = run(args, out, sizeof out);
    GAIT_CHECK(rc == 0, "%s: gait %s: exit %d", label, args, rc);
    if (rc)
        return 1e9;
    double mx = field(out, "max_pct_leg");
    printf("%-10s %d-link %-12s knee %-9s steps %2.0f  swing X %6.2f  Y %6.2f  stance X %6.2f  Y %6.2f  max %6.2f %% leg"
           "  (excursion %%: %.1f %.1f %.1f %.1f)  tracking %.2f deg\n",
           label, model, ref, knee, field(out, "steps"), field(out, keys[0]), field(out, keys[1]),
           field(out, keys[2]), field(out, keys[3]), mx, field(out, "knee_swing_x_pct_excursion"),
           field(out, "knee_swing_y_pct_excursion"), field(out, "knee_stance_x_pct_excursion"),
           field(out, "knee_stance_y_pct_excursion"), field(out, "tracking_rms_deg"));
    GAIT_CHECK((int)field(out, "model") == model, "%s: model field", label);
    GAIT_CHECK(field(out, "steps") >= min_steps, "%s: %g steps", label, field(out, "steps"));
    GAIT_CHECK(field(out, "mpc_not_solved") == 0, "%s: MPC not solved at some steps", label);
    if (assert_bound) {
        GAIT_CHECK(mx < 5.0, "%s %d-link %s, knee %s: max knee error %.2f %% of leg length >= 5 %%", label, model,
                   ref, knee, mx);
        printf("           -> paper's bound < 5 %%: %s; aim < 2 %%: %s\n", mx < 5 ? "met" : "NOT met",
               mx < 2 ? "met" : "not met");
    }
    return mx;
}

int main(void)
{
    gait_test_require_data();
    char winter[4096], s01[4096], pig[4096], nw[4096];
    gait_test_data_path(winter, sizeof winter, "bmc/WinterTableA1.txt");
    gait_test_data_path(s01, sizeof s01, "opensim/subject01_walk.trc");
    gait_test_data_path(pig, sizeof pig, "c3d/gait-pig.c3d");
    gait_test_data_path(nw, sizeof nw, "c3d/newwalk.c3d");
    struct { const char *path, *label; int min_steps; } files[] = {
        { winter, "winter", 2 }, { s01, "subject01", 2 }, { pig, "gait-pig", 2 }, { nw, "newwalk", 4 },
    };
    double held_nw = 0, paper_nw = 0;
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        for (int model = 5; model <= 7; model += 2) {
            double mh = compare(files[i].path, files[i].label, model, "ballistic:4", "held", 1, files[i].min_steps);
            /* the paper's reduction: newwalk's flexed stance knee buckles in
             * it (7 links: 15.8 % of the leg at 100 Hz), reported */
            double mb = compare(files[i].path, files[i].label, model, "ballistic:4", "ballistic", 0,
                                files[i].min_steps);
            if (files[i].path == nw && model == 7) {
                held_nw = mh;
                paper_nw = mb;
            }
            /* the paper's two-pose path can run away: a diverged step is
             * reported as data and skipped, so ask for one step only */
            compare(files[i].path, files[i].label, model, "ballistic", "held", 0, 1);
            compare(files[i].path, files[i].label, model, "recorded", "held", 0, files[i].min_steps);
        }
    GAIT_CHECK(held_nw < paper_nw, "newwalk: the held stance knee (%.2f %%) not better than the paper's reduction "
               "(%.2f %%)", held_nw, paper_nw);
    /* newwalk.c3d with the paper's reduction: the MPC tracks its reference
     * the better the faster it runs (8.0 % at 250 Hz; reported, the bound
     * not asserted) */
    char a2[4600], o2[8192];
    double mx_hz[2] = { 0, 0 };
    for (int k = 0; k < 2; k++) {
        snprintf(a2, sizeof a2, "sim compare '%s' --model 7 --stance-knee ballistic --control-hz %d --json", nw,
                 k ? 250 : 100);
        GAIT_CHECK(run(a2, o2, sizeof o2) == 0, "newwalk at %d Hz: exit", k ? 250 : 100);
        GAIT_CHECK(field(o2, "control_hz") == (k ? 250 : 100), "newwalk: control_hz %g", field(o2, "control_hz"));
        mx_hz[k] = field(o2, "max_pct_leg");
    }
    printf("newwalk    7-link ballistic:4, knee ballistic: max %.2f %% leg at 100 Hz, %.2f %% at 250 Hz\n", mx_hz[0],
           mx_hz[1]);
    GAIT_CHECK(mx_hz[1] < mx_hz[0], "newwalk: 250 Hz (%.2f %%) not better than 100 Hz (%.2f %%)", mx_hz[1], mx_hz[0]);
    GAIT_CHECK(run("sim compare --stance-knee bent x.trc", o2, sizeof o2) == 2, "--stance-knee bent: exit 2");
    GAIT_CHECK(run("sim compare --control-hz 5 x.trc", o2, sizeof o2) == 2, "--control-hz 5: exit 2");
    /* plots: four PNG files */
    char dir[] = "/tmp/gait_sim_plotXXXXXX", args[8192], out[8192];
    if (mkdtemp(dir)) {
        snprintf(args, sizeof args, "sim compare '%s' --plot '%s/w.png'", winter, dir);
        GAIT_CHECK(run(args, out, sizeof out) == 0, "plot run");
        static const char *sfx[4] = { "knee_swing_x", "knee_swing_y", "knee_stance_x", "knee_stance_y" };
        for (int k = 0; k < 4; k++) {
            char p[4200];
            snprintf(p, sizeof p, "%s/w_%s.png", dir, sfx[k]);
            FILE *f = fopen(p, "rb");
            unsigned char sig[8] = { 0 };
            GAIT_CHECK(f && fread(sig, 1, 8, f) == 8 && sig[0] == 0x89 && sig[1] == 'P' && sig[2] == 'N' && sig[3] == 'G',
                       "%s is not a PNG", p);
            if (f)
                fclose(f);
            remove(p);
        }
        rmdir(dir);
    }
    /* exit codes */
    GAIT_CHECK(run("sim compare /nonexistent/x.trc", out, sizeof out) == 4, "missing file: exit 4");
    GAIT_CHECK(run("sim compare --model 6 x", out, sizeof out) == 2, "bad model: exit 2");
    GAIT_CHECK(run("sim --help", out, sizeof out) == 0, "--help: exit 0");
    return gait_test_report();
}
