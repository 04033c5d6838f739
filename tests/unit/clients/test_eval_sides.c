/* `gait eval deviation --dataset fgdi --sides`: the deviating side per
 * walker against a side table, on a synthetic FGDI table whose truth is
 * known by construction.
 *
 *   - 24 reference walkers: both legs the same curves (pelvic tilt, hip,
 *     knee, ankle over the cycle) with per-walker offsets and scales and a
 *     little per-leg noise;
 *   - 12 test walkers ("TF01".."TF12", SessionID): one leg as a stiff
 *     prosthetic knee would make it (knee flexion range x 0.35, the hip
 *     flexed 8 deg more, the ankle's range x 0.5), the other leg a milder
 *     compensation (knee x 0.9), the side alternating;
 *   - the side table (Amp_Info.csv's layout) names ten of them, one with
 *     "-", one not at all: 10 scored walker-visits, side_accuracy and
 *     side_accuracy_gdi 1, the worst joint on that side never the pelvis;
 *     the same table with the sides swapped: 0; the AUC as without --sides;
 *   - a stride whose SubjectStudyID is outside 1..4095: left out, said,
 *     counted (n_rejected_strides);
 *   - bad use: --side-column without --sides, --sides with another dataset,
 *     --reg and --angle-pcs out of their range or not numbers (usage, exit
 *     2), a missing table (exit 4) and a missing named column (exit 1),
 *     the message naming them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

static char out[1 << 16], errbuf[1 << 14];
static char dir[256];

static int run(const char *args)
{
    char a[8192], ep[512];
    snprintf(ep, sizeof ep, "%s/err.txt", dir);
    snprintf(a, sizeof a, "%s 2>%s", args, ep);
    int rc = gait_test_run_gait(a, out, sizeof out);
    FILE *f = fopen(ep, "r");
    errbuf[0] = 0;
    if (f) {
        size_t n = fread(errbuf, 1, sizeof errbuf - 1, f);
        errbuf[n] = 0;
        fclose(f);
    }
    printf("$ gait %s\n%s%s", args, out, errbuf);
    return rc;
}

/* joint curves at cycle fraction p (deg): pelvic tilt, hip, knee, ankle */
static double base(int j, double p)
{
    const double w = 2 * M_PI * p;
    switch (j) {
    case 0: return 10 + 2 * sin(2 * w);
    case 1: return 10 + 22 * cos(w);
    case 2: return 5 + 28 * exp(-pow((p - 0.72) / 0.12, 2)) + 10 * exp(-pow((p - 0.15) / 0.06, 2));
    default: return 3 + 10 * sin(w + 0.5) * (p < 0.6 ? 1 : 0.5);
    }
}

static void put_row(FILE *f, int subject, const char *sid, int stride, char side, int j,
                    const double *v)
{
    static const char *const var[4] = { "PelvisAngles", "HipAngles", "KneeAngles", "AnkleAngles" };
    fprintf(f, "%d,%d,%s,FirstCondition,%s_walk_1,%c,%s,2,%d", subject, subject, sid, sid, side,
            var[j], stride);
    for (int p = 0; p <= 100; p++)
        fprintf(f, ",%.5f", v[p]);
    fputc('\n', f);
}

static void write_table(const char *path)
{
    FILE *f = fopen(path, "w");
    GAIT_CHECK(f != NULL, "cannot write %s", path);
    if (!f)
        exit(1);
    fprintf(f, "SubjectStudyID,GLID,SessionID,SessionName,TrialName,Side,VariableName,Dim,StrideID");
    for (int p = 0; p <= 100; p++)
        fprintf(f, ",GCpc_%d", p);
    fputc('\n', f);
    unsigned long long rng = 12345;
    int stride = 1;
    for (int s = 1; s <= 36; s++) {
        int test = s > 24;
        int bad_side = test ? (s % 2) : -1; /* 0 left, 1 right */
        char sid[16];
        if (test)
            snprintf(sid, sizeof sid, "TF%02d", s - 24);
        else
            snprintf(sid, sizeof sid, "WBDS%02d", s);
        double off[4], sc[4];
        for (int j = 0; j < 4; j++) {
            off[j] = gait_test_rand(&rng, -3, 3);
            sc[j] = gait_test_rand(&rng, 0.92, 1.08);
        }
        for (int leg = 0; leg < 2; leg++) {
            double v[4][101];
            for (int j = 0; j < 4; j++) {
                double m = 0;
                for (int p = 0; p <= 100; p++)
                    m += base(j, p / 100.0) / 101.0;
                for (int p = 0; p <= 100; p++) {
                    double b = base(j, p / 100.0), k = 1, add = 0;
                    if (test && leg == bad_side) {
                        k = j == 2 ? 0.35 : j == 3 ? 0.5 : 1;
                        add = j == 1 ? 8 : 0;
                    } else if (test && j == 2) {
                        k = 0.9;
                    }
                    v[j][p] = m + (b - m) * k * sc[j] + off[j] + add +
                              gait_test_rand(&rng, -0.5, 0.5);
                }
                put_row(f, s, sid, stride, leg ? 'R' : 'L', j, v[j]);
            }
            stride++;
        }
    }
    fclose(f);
}

/* Amp_Info.csv's layout: TF01..TF10 with their side (swapped when flip),
 * TF11 "-", TF12 absent */
static void write_sides(const char *path, int flip)
{
    FILE *f = fopen(path, "w");
    if (!f)
        exit(1);
    fprintf(f, "Subject Code,Age(yrs),Gender,Amputation side,Etiology\n");
    for (int k = 1; k <= 11; k++) {
        int s = 24 + k, bad = s % 2;
        const char *side = k == 11 ? "-" : (bad ^ flip) ? "Right" : "Left";
        fprintf(f, "TF%02d,50,Male,%s,\"Traumatic, road\"\n", k, side);
    }
    fclose(f);
}

int main(void)
{
    snprintf(dir, sizeof dir, "/tmp/gait_eval_sides.XXXXXX");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    char table[512], sides[512], flipped[512], a[4096];
    snprintf(table, sizeof table, "%s/strides.csv", dir);
    snprintf(sides, sizeof sides, "%s/Amp_Info.csv", dir);
    snprintf(flipped, sizeof flipped, "%s/flipped.csv", dir);
    write_table(table);
    write_sides(sides, 0);
    write_sides(flipped, 1);
    const char *ids = "--reference-ids 1-24 --test-ids 25-36";

    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --json", table, ids);
    GAIT_CHECK(run(a) == 0, "eval without --sides failed: %s", errbuf);
    double auc = gait_test_json_number(out, "auc");
    /* per stride: the test walkers' other legs are near normal */
    GAIT_CHECK(auc > 0.75, "AUC %g: the test walkers' deviating legs are far out", auc);
    GAIT_CHECK(!strstr(out, "side_accuracy"), "side figures without --sides");

    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --sides %s --json --verbose", table,
             ids, sides);
    GAIT_CHECK(run(a) == 0, "eval --sides failed: %s", errbuf);
    GAIT_CHECK(gait_test_json_number(out, "auc") == auc, "AUC moved with --sides");
    GAIT_CHECK(gait_test_json_number(out, "side_accuracy") == 1.0, "side_accuracy %g, expected 1",
               gait_test_json_number(out, "side_accuracy"));
    GAIT_CHECK(gait_test_json_number(out, "side_accuracy_gdi") == 1.0,
               "side_accuracy_gdi %g, expected 1", gait_test_json_number(out, "side_accuracy_gdi"));
    GAIT_CHECK(gait_test_json_number(out, "n_side_units") == 10, "n_side_units %g, expected 10",
               gait_test_json_number(out, "n_side_units"));
    GAIT_CHECK(gait_test_json_number(out, "n_side_unknown") == 2, "n_side_unknown %g, expected 2",
               gait_test_json_number(out, "n_side_unknown"));
    GAIT_CHECK(gait_test_json_number(out, "n_side_undecided") == 0, "n_side_undecided %g",
               gait_test_json_number(out, "n_side_undecided"));
    GAIT_CHECK(strstr(errbuf, "side TF03: 2 strides, table right, attribution right") != NULL,
               "--verbose does not list TF03");
    /* the joint that deviates most on the table's side: one of the three
     * the prosthetic leg changes, never the pelvis (the same in both legs) */
    double wj[4];
    static const char *const jn[4] = { "n_worst_joint_pelvis", "n_worst_joint_hip", "n_worst_joint_knee",
                                       "n_worst_joint_ankle" };
    for (int j = 0; j < 4; j++)
        wj[j] = gait_test_json_number(out, jn[j]);
    GAIT_CHECK(wj[0] == 0 && wj[1] + wj[2] + wj[3] == 10, "worst joints %g %g %g %g", wj[0], wj[1], wj[2],
               wj[3]);

    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --sides %s --side-column "
             "'amputation SIDE' --json", table, ids, flipped);
    GAIT_CHECK(run(a) == 0, "eval --sides (flipped) failed: %s", errbuf);
    GAIT_CHECK(gait_test_json_number(out, "side_accuracy") == 0.0,
               "swapped sides: side_accuracy %g, expected 0", gait_test_json_number(out, "side_accuracy"));
    GAIT_CHECK(gait_test_json_number(out, "side_accuracy_gdi") == 0.0,
               "swapped sides: side_accuracy_gdi %g", gait_test_json_number(out, "side_accuracy_gdi"));

    /* a stride of a SubjectStudyID outside 1..4095 (here -3): left out,
     * said and counted, the rest scored as before */
    char bad[512], cmd[2048];
    snprintf(bad, sizeof bad, "%s/bad.csv", dir);
    snprintf(cmd, sizeof cmd, "cp '%s' '%s'", table, bad);
    GAIT_CHECK(system(cmd) == 0, "cp");
    FILE *bf = fopen(bad, "a");
    if (bf) {
        double v[101];
        for (int p = 0; p <= 100; p++)
            v[p] = base(2, p / 100.0);
        put_row(bf, -3, "TF99", 999, 'L', 2, v);
        fclose(bf);
    }
    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --sides %s --json", bad, ids, sides);
    GAIT_CHECK(run(a) == 0 && strstr(errbuf, "SubjectStudyID -3 outside 1..4095: stride left out") &&
                   gait_test_json_number(out, "n_rejected_strides") == 1 &&
                   gait_test_json_number(out, "side_accuracy") == 1.0,
               "a negative SubjectStudyID: %s", errbuf);

    /* bad use */
    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --side-column X", table, ids);
    GAIT_CHECK(run(a) == 2 && strstr(errbuf, "--side-column needs --sides"), "--side-column alone");
    snprintf(a, sizeof a, "eval deviation --dataset kinect %s --normal-runs 1 --abnormal-runs 3 "
             "--sides %s", dir, sides);
    GAIT_CHECK(run(a) == 2 && strstr(errbuf, "go with deviation --dataset fgdi"), "--sides on kinect");
    /* --reg and --angle-pcs: a number in their range, else a usage error
     * naming the option, the range and the value (not silently 0 or the
     * default) */
    static const struct {
        const char *opt, *val, *says;
    } nums[] = {
        { "--reg", "abc", "--reg must be a number in [0, 1], got 'abc'" },
        { "--reg", "5", "--reg must be a number in [0, 1], got '5'" },
        { "--reg", "nan", "got 'nan'" },
        { "--reg", "inf", "got 'inf'" },
        { "--reg", "0.2x", "got '0.2x'" },
        { "--angle-pcs", "-1", "--angle-pcs must be an integer in [1, 64], got '-1'" },
        { "--angle-pcs", "0", "got '0'" },
        { "--angle-pcs", "65", "got '65'" },
        { "--angle-pcs", "3.5", "got '3.5'" },
    };
    for (size_t q = 0; q < sizeof nums / sizeof nums[0]; q++) {
        snprintf(a, sizeof a, "eval identify --dataset kinect %s --gallery-runs 1 --probe-runs 2 %s %s",
                 dir, nums[q].opt, nums[q].val);
        GAIT_CHECK(run(a) == 2 && strstr(errbuf, nums[q].says), "%s %s: %s", nums[q].opt, nums[q].val,
                   errbuf);
    }
    /* a LIST or RANGE given but wrong: said what is wrong with it, not
     * that it is "required" */
    snprintf(a, sizeof a, "eval identify --dataset kinect %s --gallery-runs 99 --probe-runs 2", dir);
    GAIT_CHECK(run(a) == 2 && strstr(errbuf, "--gallery-runs '99': not a LIST of runs in 0..31") &&
                   !strstr(errbuf, "required"), "--gallery-runs 99: %s", errbuf);
    snprintf(a, sizeof a, "eval identify --dataset kinect %s --gallery-runs 1", dir);
    GAIT_CHECK(run(a) == 2 && strstr(errbuf, "--probe-runs LIST is required"), "no --probe-runs: %s", errbuf);
    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s --reference-ids 1-5000 --test-ids 25-36", table);
    GAIT_CHECK(run(a) == 2 && strstr(errbuf, "--reference-ids '1-5000': not a RANGE of ids in 0..4095"),
               "--reference-ids 1-5000: %s", errbuf);
    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --sides %s/none.csv", table, ids, dir);
    GAIT_CHECK(run(a) == 4 && strstr(errbuf, "none.csv: no such file (--sides)"), "a missing side table");
    snprintf(a, sizeof a, "eval deviation --dataset fgdi %s %s --sides %s --side-column Limb",
             table, ids, sides);
    GAIT_CHECK(run(a) == 1 && strstr(errbuf, "no column 'Limb'"), "a missing side column");

    char p[600];
    const char *files[] = { "strides.csv", "Amp_Info.csv", "flipped.csv", "err.txt", "bad.csv" };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, files[i]);
        remove(p);
    }
    rmdir(dir);
    return gait_test_report();
}
