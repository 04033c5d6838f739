/* The evaluation protocols of `gait eval` on GAIT_DATA: runs the real
 * command, reads its JSON and checks the figures. Targets that are met are
 * asserted; the others (see the report) have regression floors only and
 * are printed as MISSED. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"


static int failures;

/* Run `gait eval ARGS --json` and keep its stdout. */
static int run(const char *args, char *out, size_t cap)
{
    char a[20000];
    snprintf(a, sizeof a, "eval %s --json", args);
    int st = gait_test_run_gait(a, out, cap);
    printf("$ gait eval %s --json\n%s", args, out);
    return st;
}

static double field(const char *json, const char *name)
{
    return gait_test_json_number(json, name);
}

static void expect(const char *what, double v, double target, int asserted, double floor)
{
    int met = v >= target;
    printf("  %-44s %.4f  target >= %.2f: %s\n", what, v, target, met ? "met" : "MISSED");
    if ((asserted && !met) || !(v >= floor)) {
        fprintf(stderr, "FAIL: %s = %.4f (target %.2f, floor %.2f)\n", what, v, target, floor);
        failures++;
    }
}

int main(void)
{
    gait_test_require_data();
    char kin[4096], fgdi[4096], a[12288];
    static char out[65536];
    gait_test_data_path(kin, sizeof kin, "kinect-ucalgary");
    gait_test_data_path(fgdi, sizeof fgdi, "fgdi/strides_healthy_pd.csv");

    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1 --probe-runs 2", kin);
    if (run(a, out, sizeof out))
        return 1;
    double r1 = field(out, "rank1"), eer = field(out, "eer");
    expect("normal Run1 -> Run2: rank-1", r1, 0.95, 1, 0.95);
    expect("normal Run1 -> Run2: 1 - EER", 1.0 - eer, 0.95, 1, 0.95);
    /* floors: the snapshot's figures (FNMR 0 of 13 probes' comparisons,
     * DIR 12 of 13) less about one probe */
    expect("normal Run1 -> Run2: 1 - FNMR at FMR 1 %", 1.0 - field(out, "fnmr_at_fmr_1pct"), 0.0, 0, 0.90);
    expect("normal Run1 -> Run2: DIR at FPIR 1 %", field(out, "dir_at_fpir_1pct"), 0.0, 0, 0.84);
    /* one condition (normal) in gallery and probes: --nuisance auto learns nothing */
    if (field(out, "n_nuisance_strides") != 0) {
        fprintf(stderr, "FAIL: Run1 -> Run2 used %g nuisance strides\n", field(out, "n_nuisance_strides"));
        failures++;
    }
    /* 16 subjects less sub10 (a copy of sub4) and sub7 (no valid Run1 stride) */
    if (!(field(out, "n_subjects") >= 14)) {
        fprintf(stderr, "FAIL: %g subjects enrolled\n", field(out, "n_subjects"));
        failures++;
    }

    /* the model fit with the stance knee held in its reference (--fit
     * --fit-stance-knee held): every normal stride fitted, rank-1 at the
     * target (snapshot 1.000, EER 0.018, DIR 0.923); without --fit the
     * option is a usage error */
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1 --probe-runs 2 --fit --fit-stance-knee held",
             kin);
    if (run(a, out, sizeof out))
        return 1;
    expect("normal, fit (stance knee held): rank-1", field(out, "rank1"), 0.95, 1, 0.95);
    if (!(field(out, "n_strides_fitted") >= 100)) {
        fprintf(stderr, "FAIL: %g strides fitted with the stance knee held\n", field(out, "n_strides_fitted"));
        failures++;
    }
    snprintf(a, sizeof a, "eval identify --dataset kinect %s --gallery-runs 1 --probe-runs 2 --fit-stance-knee held",
             kin);
    if (gait_test_run_gait(a, out, sizeof out) != 2) {
        fprintf(stderr, "FAIL: --fit-stance-knee without --fit not a usage error\n");
        failures++;
    }

    /* the energy group: each stride's own inverse dynamics (forces
     * estimated), filled for nearly every stride, identifying on its own
     * well above chance (1/14; snapshot 0.538, floor less one probe); not
     * computed when the group is out (the default) */
    if (isfinite(field(out, "n_strides_energy"))) {
        fprintf(stderr, "FAIL: energy computed (%g strides) with the group out\n", field(out, "n_strides_energy"));
        failures++;
    }
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1 --probe-runs 2 "
             "--features energy", kin);
    if (run(a, out, sizeof out))
        return 1;
    expect("normal Run1 -> Run2, energy group alone: rank-1", field(out, "rank1"), 0.0, 0, 0.45);
    if (!(field(out, "n_strides_energy") >= 0.9 * (field(out, "n_strides_energy") +
                                                  field(out, "n_strides_energy_failed")))) {
        fprintf(stderr, "FAIL: energy of %g strides, %g failed\n", field(out, "n_strides_energy"),
                field(out, "n_strides_energy_failed"));
        failures++;
    }

    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1 --probe-runs 2 "
             "--upper-lengths", kin);
    if (run(a, out, sizeof out))
        return 1;
    expect("normal Run1 -> Run2, upper lengths: rank-1", field(out, "rank1"), 0.95, 1, 0.95);
    expect("normal Run1 -> Run2, upper lengths: DIR at FPIR 1 %", field(out, "dir_at_fpir_1pct"),
           0.0, 0, 0.84);

    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1,2 --probe-runs 3-6", kin);
    if (run(a, out, sizeof out))
        return 1;
    double ra = field(out, "rank1");
    /* 15 subjects x 4 abnormal runs, less sub5 Run3 and Run6 (no usable
     * stride) and sub6 Run6 (a byte-identical copy of its Run5) */
    if (field(out, "n_probes") != 57 || field(out, "n_duplicate_runs_left_out") != 1) {
        fprintf(stderr, "FAIL: %g abnormal probe runs (expected 57)\n", field(out, "n_probes"));
        failures++;
    }
    /* the nuisance (default --nuisance auto): the other walkers' _AR/_AL strides */
    if (!(field(out, "n_nuisance_strides") > 100)) {
        fprintf(stderr, "FAIL: abnormal Run3-6: %g nuisance strides\n", field(out, "n_nuisance_strides"));
        failures++;
    }
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1,2 --probe-runs 3-6 "
             "--nuisance off", kin);
    if (run(a, out, sizeof out))
        return 1;
    double r0 = field(out, "rank1");
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1,2 --probe-runs 3-6 "
             "--upper-lengths", kin);
    if (run(a, out, sizeof out))
        return 1;
    double ru = field(out, "rank1");
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1,2 --probe-runs 3-6 "
             "--features lengths", kin);
    if (run(a, out, sizeof out))
        return 1;
    double rl = field(out, "rank1");
    snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1,2 --probe-runs 3-6 "
             "--fusion lengths+all", kin);
    if (run(a, out, sizeof out))
        return 1;
    double rf = field(out, "rank1");
    /* floors: the figures of the snapshot less about two probes of 57 */
    expect("abnormal Run3-6: rank-1 (all features)", ra, 0.85, 1, 0.85);
    expect("abnormal Run3-6: rank-1 (all + upper-body lengths)", ru, 0.85, 1, 0.85);
    expect("abnormal Run3-6: rank-1 (no nuisance)", r0, 0.85, 0, 0.71);
    expect("abnormal Run3-6: rank-1 (fusion lengths+all)", rf, 0.85, 0, 0.73);
    expect("abnormal Run3-6: rank-1 (lengths only)", rl, 0.0, 0, 0.0);
    expect("abnormal Run3-6: all - lengths (points)", ra - rl, 0.15, 1, 0.15);

    snprintf(a, sizeof a, "deviation --dataset kinect %s --normal-runs 1,2 --abnormal-runs 3,4,5,6", kin);
    if (run(a, out, sizeof out))
        return 1;
    expect("kinect deviation: AUC normal vs abnormal runs", field(out, "auc"), 0.90, 1, 0.90);
    expect("kinect deviation: side accuracy (own baseline)", field(out, "side_accuracy"), 0.85, 0, 0.75);
    expect("kinect deviation: side accuracy (vote z, knee range, stance)", field(out, "side_accuracy_vote"), 0.85, 0, 0.80);
    expect("kinect deviation: side accuracy (own legs only)", field(out, "side_accuracy_own_legs_only"), 0.85, 0, 0.73);
    expect("kinect deviation: side accuracy (population)", field(out, "side_accuracy_population"), 0.85, 0, 0.68);
    expect("kinect deviation: side accuracy (own curves)", field(out, "side_accuracy_curves"), 0.85, 0, 0.60);
    expect("kinect deviation: side accuracy (own curves, z)", field(out, "side_accuracy_curves_z"), 0.85, 0, 0.60);

    snprintf(a, sizeof a, "deviation --dataset fgdi %s --reference-ids 1-42 --test-ids 43-64", fgdi);
    if (run(a, out, sizeof out))
        return 1;
    expect("fgdi: AUC healthy vs Parkinson's (LOSO)", field(out, "auc"), 0.85, 1, 0.85);
    /* the side table of the Parkinson's patients (PDGinfo.csv: the UPDRS-III
     * asymmetry of each visit, ON and OFF medication): 44 visits, three
     * without a side ("-", "Undetermined"); the AUC as without it. The
     * accuracy is printed, not asserted: a motor score's side, not gait's. */
    double auc_pd = field(out, "auc");
    char info[4096];
    gait_test_data_path(info, sizeof info, "fgdi/PDGinfo.csv");
    snprintf(a, sizeof a, "deviation --dataset fgdi %s --reference-ids 1-42 --test-ids 43-64 "
             "--sides %s", fgdi, info);
    if (run(a, out, sizeof out))
        return 1;
    if (field(out, "auc") != auc_pd || field(out, "n_side_units") != 41 ||
        field(out, "n_side_unknown") != 3 || !(field(out, "side_accuracy") >= 0) ||
        !(field(out, "side_accuracy_gdi") >= 0)) {
        fprintf(stderr, "FAIL: gait eval deviation --dataset fgdi --sides: unexpected JSON\n");
        failures++;
    }
    printf("  %-44s %.4f (GDI side %.4f, %g visits)\n", "fgdi: side vs UPDRS-III asymmetry",
           field(out, "side_accuracy"), field(out, "side_accuracy_gdi"), field(out, "n_side_units"));

    /* the C3D folder: four gait trials with strides (gait-pig and gait-raw
     * of subject A22 by SUBJECTS:NAMES, gait-pig-nz of "Sylvia", newwalk by
     * its file name), the conformance samples skipped. Too few walkers for
     * figures: the command must run and say so. */
    char c3d[4096];
    gait_test_data_path(c3d, sizeof c3d, "c3d");
    snprintf(a, sizeof a, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 2", c3d);
    if (run(a, out, sizeof out))
        return 1;
    if (!strstr(out, "\"dataset\": \"c3d\"") || !strstr(out, "\"status\": \"too_few\"") ||
        !strstr(out, "\"name\": \"A22\", \"rule\": \"param\", \"runs\": 2, \"strides\": 4") ||
        field(out, "n_subjects") != 3 || field(out, "n_probes") != 1) {
        fprintf(stderr, "FAIL: gait eval identify --dataset c3d: unexpected JSON\n");
        failures++;
    }
    /* Kinect subsets of one, two and three walkers (sub1..sub3 linked in a
     * folder of their own): one "insufficient", two and three "too_few"
     * with figures, exit 0 each; two have no open-set figure (one walker
     * left cannot train a model) */
    char sub[4096], lnk[8192], src[8192];
    const char *tmp = getenv("TMPDIR");
    snprintf(sub, sizeof sub, "%s/gait_kin_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(sub))
        return 1;
    for (int n = 1; n <= 3; n++) {
        snprintf(src, sizeof src, "%s/sub%d", kin, n);
        snprintf(lnk, sizeof lnk, "%s/sub%d", sub, n);
        if (symlink(src, lnk) != 0) {
            fprintf(stderr, "FAIL: symlink %s\n", lnk);
            failures++;
        }
        snprintf(a, sizeof a, "identify --dataset kinect %s --gallery-runs 1 --probe-runs 2", sub);
        int st = run(a, out, sizeof out);
        const char *status = n == 1 ? "\"status\": \"insufficient\"" : "\"status\": \"too_few\"";
        if (st != 0 || !gait_test_json_valid(out) || !strstr(out, status) ||
            field(out, "n_subjects") != n || (n == 2 && field(out, "n_unknown_probes") != 0) ||
            (n > 1 && !(field(out, "rank1") >= 0.0)) ||
            (n == 3 && !(field(out, "n_unknown_probes") > 0))) {
            fprintf(stderr, "FAIL: gait eval identify of %d Kinect subjects: exit %d, unexpected JSON\n",
                    n, st);
            failures++;
        }
    }
    for (int n = 1; n <= 3; n++) {
        snprintf(lnk, sizeof lnk, "%s/sub%d", sub, n);
        unlink(lnk);
    }
    rmdir(sub);

    snprintf(a, sizeof a, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 3", c3d);
    if (run(a, out, sizeof out))
        return 1;
    if (!strstr(out, "\"status\": \"insufficient\"") || !strstr(out, "\"rank1\": null")) {
        fprintf(stderr, "FAIL: gait eval identify --dataset c3d (no probe): unexpected JSON\n");
        failures++;
    }
    return failures ? 1 : 0;
}
