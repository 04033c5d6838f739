/* Inverse dynamics on gait-pig.c3d (c3d.org sample03 after Vicon Plug-in
 * Gait) with its own force plates, against the Plug-in Gait moments stored
 * in the file as points (LHipMoment, RKneeMoment, ...: the X component is
 * sagittal, internal, extensor / plantarflexor positive as Winter, in
 * N mm/kg). Joint centres are the Plug-in Gait ones stored in the file
 * (FEP hip, FEO knee, TIO ankle) and the TOE marker; body segment
 * parameters Dempster via Winter (what Plug-in Gait uses) from the file's
 * PROCESSING:Bodymass and Height; this file has no PROCESSING group, so
 * 70 kg and 1.75 m are assumed (that scales our N mm/kg figures and the
 * segment masses, not much the correlation). Check: r >= 0.9 per sagittal
 * moment. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/c3d.h"
#include "gait/invdyn.h"
#include "gait/model.h"
#include "gait/trial.h"
#include "testutil.h"

static int find(const gait_trial *t, const char *label)
{
    int i = gait_trial_find(t, label);
    if (i < 0) {
        fprintf(stderr, "point %s not found\n", label);
        exit(1);
    }
    return i;
}

static double corr(const double *a, const double *b, size_t n)
{
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (size_t i = 0; i < n; i++) {
        sa += a[i];
        sb += b[i];
        saa += a[i] * a[i];
        sbb += b[i] * b[i];
        sab += a[i] * b[i];
    }
    double k = (double)n;
    return (sab - sa * sb / k) / sqrt((saa - sa * sa / k) * (sbb - sb * sb / k));
}

int main(void)
{
    gait_test_require_data();
    char path[1024];
    gait_test_data_path(path, sizeof path, "c3d/gait-pig.c3d");
    gait_error err = { 0, "" };
    gait_trial *t = NULL;
    if (gait_c3d_read(path, &t, &err)) {
        fprintf(stderr, "read: %s\n", err.msg);
        return 1;
    }
    size_t nf = gait_trial_n_frames(t);
    double rate = gait_trial_rate(t);
    double mass, height;
    gait_trial_subject(t, &mass, &height); /* PROCESSING:Bodymass, Height */
    if (!(mass > 0.0))
        mass = 70.0;
    if (!(height > 0.0))
        height = 1.75;
    printf("gait-pig: %zu frames at %.0f Hz, %zu plates, mass %.1f kg, height %.2f m\n", nf, rate,
           gait_trial_n_plates(t), mass, height);

    gait_model_spec sp;
    gait_dyn_body body;
    if (gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_FLOATING,
                                GAIT_BSP_DEMPSTER_WINTER, height, mass, &err) ||
        gait_dyn_body_from_model(&sp, GAIT_SIDE_RIGHT, &body, &err)) {
        fprintf(stderr, "body: %s\n", err.msg);
        return 1;
    }
    body.mass = mass;

    /* lab: +X forward (ASIS ahead of SACR), +Z up, plates at z = 0 */
    gait_dyn_plane pl = { { 1, 0, 0 }, { 0, 0, 1 }, 0.0 };
    gait_dyn_motion m;
    if (gait_dyn_motion_alloc(&m, nf, rate, 3, 0, 0, 0, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    m.start_time_s = gait_trial_start_time(t);
    static const char *const pts[2][4] = { { "LFEP", "LFEO", "LTIO", "LTOE" },
                                           { "RFEP", "RFEO", "RTIO", "RTOE" } };
    static const int slot[4] = { GAIT_DYN_PT_HIP, GAIT_DYN_PT_KNEE, GAIT_DYN_PT_ANKLE,
                                 GAIT_DYN_PT_TOE };
    for (int s = 0; s < 2; s++)
        for (int k = 0; k < 4; k++) {
            int id = find(t, pts[s][k]);
            for (size_t f = 0; f < nf; f++) {
                const double *p = gait_trial_point(t, f, (size_t)id);
                double *q = &m.leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS + (size_t)slot[k]) * 2];
                q[0] = p[0];
                q[1] = p[2];
            }
        }
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    gait_dyn_result *r = NULL;
    if (gait_dyn_solve(&body, &m, t, &pl, &o, &r, &err)) {
        fprintf(stderr, "solve: %s\n", err.msg);
        return 1;
    }
    static const char *const ref[2][3] = { { "LHipMoment", "LKneeMoment", "LAnkleMoment" },
                                           { "RHipMoment", "RKneeMoment", "RAnkleMoment" } };
    double *a = malloc(nf * sizeof *a), *b = malloc(nf * sizeof *b);
    int fail = 0;
    size_t nplate[2] = { 0, 0 };
    for (size_t f = 0; f < nf; f++)
        for (int s = 0; s < 2; s++)
            nplate[s] += r->source[f * 2 + (size_t)s] == GAIT_DYN_SRC_PLATE;
    printf("frames on a plate: left %zu, right %zu\n", nplate[0], nplate[1]);
    for (int s = 0; s < 2; s++)
        for (int j = 0; j < 3; j++) {
            int id = find(t, ref[s][j]);
            size_t k = 0;
            double se = 0.0, pk = 0.0;
            for (size_t f = 0; f < nf; f++) {
                /* ours in N m -> N mm/kg */
                double mine = r->moment[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j] *
                              1000.0 / mass;
                double pig = gait_trial_point(t, f, (size_t)id)[0];
                if (!isfinite(mine) || !isfinite(pig))
                    continue;
                a[k] = mine;
                b[k] = pig;
                se += (mine - pig) * (mine - pig);
                if (fabs(pig) > pk)
                    pk = fabs(pig);
                k++;
            }
            if (k < 10) {
                fprintf(stderr, "FAIL: %s: %zu common frames\n", ref[s][j], k);
                fail = 1;
                continue;
            }
            double rr = corr(a, b, k);
            printf("pig %s %-5s r = %.3f  RMS diff %.0f N mm/kg (%.0f %% of peak %.0f), %zu frames\n",
                   s ? "right" : "left ", gait_dyn_joint_name(j), rr, sqrt(se / (double)k),
                   100.0 * sqrt(se / (double)k) / pk, pk, k);
            if (!(rr >= 0.9)) {
                fprintf(stderr, "FAIL: %s r = %.3f < 0.9\n", ref[s][j], rr);
                fail = 1;
            }
        }
    free(a);
    free(b);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);
    gait_trial_free(t);
    return fail;
}
