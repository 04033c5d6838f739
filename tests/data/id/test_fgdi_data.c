/* The FGDI table in GAIT_DATA (fgdi/strides_healthy_pd.csv) through the
 * core reader (gait/fgdi.h), and the adult normative reference that
 * `gait normative --fgdi` builds from its healthy adults (ids 1-42,
 * Fukuchi et al. 2018), each against a slow reference: a separate reader
 * of the CSV below (strtok, no hashing) and the mean and SD (n - 1) it
 * computes per point. Then an adult walker (OpenSim subject01) in `gait
 * report` against the adult reference and the children's table (Schwartz
 * 2008): nearer the adults'. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gait/fgdi.h"
#include "gait/normative.h"
#include "testutil.h"

static char out[1 << 17];

/* Sums over ids 1-42 of each joint's sagittal value per point: the slow
 * reference. */
typedef struct ref_sums {
    double s[GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS], ss[GAIT_DEV_N_JOINTS][GAIT_DEV_POINTS];
    int n[GAIT_DEV_N_JOINTS];
    int rows_all;
} ref_sums;

static int slow_reference(const char *path, ref_sums *r)
{
    static const char *vars[GAIT_DEV_N_JOINTS] = { "PelvisAngles", "HipAngles", "KneeAngles",
                                                   "AnkleAngles" };
    memset(r, 0, sizeof *r);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    static char line[1 << 16];
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return -1;
    }
    /* the header is SubjectStudyID,GLID,SessionID,SessionName,TrialName,
     * Side,VariableName,Dim,StrideID,GCpc_0..GCpc_100 in this file */
    while (fgets(line, sizeof line, f)) {
        char *tok[120];
        int k = 0;
        for (char *p = strtok(line, ",\n"); p && k < 120; p = strtok(NULL, ",\n"))
            tok[k++] = p;
        if (k != 110)
            continue;
        int dim = atoi(tok[7]), id = atoi(tok[0]);
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            if (dim == 2 && !strcmp(tok[6], vars[j])) {
                if (j == GAIT_DEV_KNEE)
                    r->rows_all++;
                if (id < 1 || id > 42)
                    continue;
                for (int p = 0; p < GAIT_DEV_POINTS; p++) {
                    double v = atof(tok[9 + p]);
                    r->s[j][p] += v;
                    r->ss[j][p] += v * v;
                }
                r->n[j]++;
            }
    }
    fclose(f);
    return 0;
}

int main(void)
{
    gait_test_require_data();
    const char *data = gait_test_data_dir();
    char path[4096], dir[] = "/tmp/gait_fgdi_dataXXXXXX", a[8192], adult[600];
    gait_test_data_path(path, sizeof path, "fgdi/strides_healthy_pd.csv");
    if (!mkdtemp(dir))
        return 1;
    ref_sums *r = malloc(sizeof *r);
    GAIT_CHECK(r && slow_reference(path, r) == 0, "slow reference of %s", path);

    /* the core reader: one stride per (subject, session, trial, side,
     * stride id), the four sagittal curves of each */
    gait_fgdi *t = NULL;
    gait_error err;
    GAIT_CHECK(gait_fgdi_read(path, &t, &err) == 0, "%s", err.msg);
    size_t n = gait_fgdi_n(t), healthy = 0;
    for (size_t i = 0; i < n; i++) {
        const gait_fgdi_stride *s = gait_fgdi_get(t, i);
        healthy += s->subject >= 1 && s->subject <= 42;
        for (int j = 0; j < GAIT_DEV_N_JOINTS; j++)
            GAIT_CHECK(isfinite(s->curves[j][0]) && isfinite(s->curves[j][100]),
                       "stride %zu (line %zu) joint %d incomplete", i, s->line, j);
    }
    printf("FGDI table: %zu strides (%zu of the healthy adults 1-42); the slow reader: %d knee "
           "rows, %d of them healthy\n", n, healthy, r->rows_all, r->n[GAIT_DEV_KNEE]);
    GAIT_CHECK((int)n == r->rows_all, "%zu strides, %d knee rows", n, r->rows_all);
    GAIT_CHECK((int)healthy == r->n[GAIT_DEV_KNEE], "%zu healthy strides", healthy);
    gait_fgdi_free(t);

    /* the adult reference against the slow mean and SD */
    snprintf(adult, sizeof adult, "%s/adult.json", dir);
    snprintf(a, sizeof a, "normative --out '%s' --fgdi '%s' --ids 1-42 --json", adult, path);
    GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "gait normative --fgdi: %s", out);
    gait_normative ref;
    GAIT_CHECK(gait_normative_load_schwartz(adult, "Free", &ref, &err) == 0, "%s", err.msg);
    GAIT_CHECK(ref.joints == 0xFu, "joints %#x", ref.joints);
    double worst = 0;
    for (int j = 0; j < GAIT_DEV_N_JOINTS; j++) {
        double m = r->n[j];
        for (int p = 0; p < GAIT_DEV_POINTS; p++) {
            double mean = r->s[j][p] / m;
            double sd = sqrt((r->ss[j][p] - m * mean * mean) / (m - 1));
            double d = fmax(fabs(ref.mean[j][p] - mean), fabs(ref.sd[j][p] - sd));
            worst = fmax(worst, d);
        }
    }
    double kmax = -1e9;
    for (int p = 0; p < GAIT_DEV_POINTS; p++)
        kmax = fmax(kmax, ref.mean[GAIT_DEV_KNEE][p]);
    printf("adult reference (%d strides): largest difference from the slow mean and SD %.2e deg;"
           " peak knee flexion %.1f deg\n", r->n[GAIT_DEV_KNEE], worst, kmax);
    GAIT_CHECK(worst < 1e-6, "adult reference off the slow one by %g deg", worst);
    /* healthy adults' swing knee flexion: about 60 deg (Winter; Fukuchi 2018) */
    GAIT_CHECK(kmax > 55 && kmax < 68, "peak knee flexion %.1f", kmax);

    /* an adult walker: nearer the adults' reference than the children's */
    double gdi[2], gps[2];
    for (int k = 0; k < 2; k++) {
        char norm[4200];
        if (k)
            snprintf(norm, sizeof norm, "%s", adult);
        else
            snprintf(norm, sizeof norm, "%s/normative/Schwartz2008.json", data);
        snprintf(a, sizeof a, "report '%s/opensim/subject01_walk.trc' --normative '%s' "
                 "--out '%s/o.html' --json", data, norm, dir);
        GAIT_CHECK(gait_test_run_gait(a, out, sizeof out) == 0, "report OpenSim");
        const char *g = strstr(out, "\"gdi\":{");
        const char *o = strstr(out, "\"gps_overall_deg\":{");
        gdi[k] = g ? gait_test_json_number(g, "right") : NAN;
        gps[k] = o ? gait_test_json_number(o, "right") : NAN;
    }
    printf("OpenSim subject01 (adult), right strides: GDI %.1f, profile score %.2f deg against "
           "the children's table; GDI %.1f, %.2f deg against the adults'\n", gdi[0], gps[0],
           gdi[1], gps[1]);
    GAIT_CHECK(gdi[1] > gdi[0] && gps[1] < gps[0], "not nearer the adults' reference");
    snprintf(a, sizeof a, "%s/o.html", dir);
    unlink(a);
    unlink(adult);
    rmdir(dir);
    free(r);
    return 0;
}
