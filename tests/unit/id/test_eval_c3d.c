/* `gait eval --dataset c3d DIR` on a synthetic folder: walkers of the
 * built-in synthetic gait (clients/synthwalk.c, Kinect joint labels at
 * 100 Hz) written by the C3D writer as DIR/walkerNN_runM.c3d (subjects by
 * the file-name rule) and DIR/walker07/w7_trialM.c3d (by the folder rule; alone, by the name rule); the
 * command's JSON must name the subjects and runs it found, identify the
 * walkers of run 2 from run 1, say "insufficient" (exit 0) for a
 * folder of one walker and "too_few" (figures, no open-set ones) for two. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "gait/c3d.h"
#include "gait/trial.h"
#include "synthwalk.h"
#include "testutil.h"


static int failures;

#define CHECK(c)                                                              \
    do {                                                                      \
        if (!(c)) {                                                           \
            fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #c);      \
            failures++;                                                       \
        }                                                                     \
    } while (0)

static int write_walk(const char *path, int subject, int run)
{
    gait_trial *t = NULL;
    gait_error err;
    if (gs_synth_walk_rate(subject, run, 6.0, 100.0, &t))
        return -1;
    int rc = gait_c3d_write(path, t, &err);
    if (rc)
        fprintf(stderr, "%s: %s\n", path, err.msg);
    gait_trial_free(t);
    return rc;
}

static int run(const char *args, char *out, size_t cap)
{
    char a[20000];
    snprintf(a, sizeof a, "eval %s --json 2>/dev/null", args);
    int st = gait_test_run_gait(a, out, cap);
    printf("$ gait eval %s --json\n%s", args, out);
    return st;
}

static double field(const char *json, const char *name)
{
    return gait_test_json_number(json, name);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    char dir[2048], one[4096], path[8192], args[16384];
    static char out[65536];
    snprintf(dir, sizeof dir, "%s/gait_c3d_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir))
        return 1;
    enum { W = 6 };
    for (int s = 0; s < W; s++)
        for (int r = 1; r <= 2; r++) {
            snprintf(path, sizeof path, "%s/walker%02d_run%d.c3d", dir, s + 1, r);
            CHECK(write_walk(path, s, r) == 0);
        }
    /* a seventh walker in a subfolder: subject by the folder rule */
    snprintf(path, sizeof path, "%s/walker07", dir);
    CHECK(mkdir(path, 0777) == 0);
    for (int r = 1; r <= 2; r++) {
        snprintf(path, sizeof path, "%s/walker07/w7_trial%d.c3d", dir, r);
        CHECK(write_walk(path, W, r) == 0);
    }
    /* a file no reader accepts: reported, skipped, still run 1 of its subject */
    snprintf(path, sizeof path, "%s/junk_1.c3d", dir);
    FILE *f = fopen(path, "wb");
    CHECK(f && fputs("not a c3d file", f) >= 0);
    if (f)
        fclose(f);

    snprintf(args, sizeof args, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 2", dir);
    CHECK(run(args, out, sizeof out) == 0);
    CHECK(strstr(out, "\"dataset\": \"c3d\"") && strstr(out, "\"status\": \"ok\""));
    CHECK(field(out, "n_subjects") == W + 1);
    CHECK(field(out, "n_probes") == W + 1);
    CHECK(field(out, "rank1") >= 0.99);
    CHECK(strstr(out, "\"name\": \"walker01\", \"rule\": \"name\", \"runs\": 2"));
    CHECK(strstr(out, "\"name\": \"walker07\", \"rule\": \"dir\", \"runs\": 2"));
    CHECK(strstr(out, "\"name\": \"junk\", \"rule\": \"name\", \"runs\": 1, \"strides\": 0"));

    /* the other stride fusions find the same walkers */
    static const char *const fusions[] = { "median", "znorm", "rank", "centroid" };
    for (size_t k = 0; k < sizeof fusions / sizeof *fusions; k++) {
        snprintf(args, sizeof args, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 2 "
                 "--stride-fusion %s", dir, fusions[k]);
        CHECK(run(args, out, sizeof out) == 0);
        CHECK(field(out, "rank1") >= 0.99);
    }

    snprintf(args, sizeof args, "deviation --dataset c3d %s --normal-runs 1 --abnormal-runs 2", dir);
    CHECK(run(args, out, sizeof out) == 0);
    CHECK(field(out, "n_normal_runs") == W + 1 && field(out, "n_abnormal_runs") == W + 1);

    /* one walker: no identification figure, said so, exit 0 */
    snprintf(one, sizeof one, "%s/walker07", dir);
    snprintf(args, sizeof args, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 2", one);
    CHECK(run(args, out, sizeof out) == 0);
    CHECK(strstr(out, "\"status\": \"insufficient\"") && strstr(out, "\"rank1\": null"));
    CHECK(field(out, "n_subjects") == 1);

    /* two walkers (one named with a quote): figures computed, "too_few",
     * the open-set ones null (one walker left cannot train a model to
     * probe the other as an unknown), exit 0, valid JSON */
    char two[4096];
    snprintf(two, sizeof two, "%s/two", dir);
    CHECK(mkdir(two, 0777) == 0);
    for (int r = 1; r <= 2; r++) {
        snprintf(path, sizeof path, "%s/q\"w_run%d.c3d", two, r);
        CHECK(write_walk(path, 0, r) == 0);
        snprintf(path, sizeof path, "%s/walker02_run%d.c3d", two, r);
        CHECK(write_walk(path, 1, r) == 0);
    }
    snprintf(args, sizeof args, "identify --dataset c3d %s --gallery-runs 1 --probe-runs 2", two);
    CHECK(run(args, out, sizeof out) == 0);
    CHECK(gait_test_json_valid(out));
    CHECK(strstr(out, "\"status\": \"too_few\"") && strstr(out, "\"dir_at_fpir_1pct\": null"));
    CHECK(field(out, "n_subjects") == 2 && field(out, "n_unknown_probes") == 0);
    CHECK(field(out, "rank1") >= 0.99);
    CHECK(strstr(out, "\"name\": \"q\\\"w\", \"rule\": \"name\", \"runs\": 2"));

    /* a folder that is not there: exit 4 (not found) */
    snprintf(args, sizeof args, "identify --dataset c3d %s/absent --gallery-runs 1 --probe-runs 2", dir);
    CHECK(run(args, out, sizeof out) == 4);

    snprintf(path, sizeof path, "rm -rf '%s'", dir);
    if (system(path) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return failures ? 1 : 0;
}
