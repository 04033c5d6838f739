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
 * moment. Then the whole pipeline's hip power (the pelvis axis as the
 * hip's reference, this being a lower-body set) against the file's
 * Plug-in Gait powers: r >= 0.9. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/c3d.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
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


/* The frames where both are finite: ours (joint j of side s in a result
 * array [frame][side][joint], times scale) into a, component comp of the
 * file's point id into b. Their number. */
/* 1 (said) when our curve correlates with Plug-in Gait's (ref) below 0.9 */
static int r_below(const char *ref, double rr)
{
    if (rr >= 0.9)
        return 0;
    fprintf(stderr, "FAIL: %s r = %.3f < 0.9\n", ref, rr);
    return 1;
}

static size_t pairs(const double *ours, int s, int j, double scale, const gait_trial *t, int id,
                    int comp, size_t nf, double *a, double *b)
{
    size_t n = 0;
    for (size_t f = 0; id >= 0 && f < nf; f++) {
        double mine = ours[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j] * scale;
        double pig = gait_trial_point(t, f, (size_t)id)[comp];
        if (!isfinite(mine) || !isfinite(pig))
            continue;
        a[n] = mine;
        b[n] = pig;
        n++;
    }
    return n;
}

/* The whole pipeline (joint centres of gait/kin.h, this lower-body set's
 * pelvis axis as the hip's reference: gait_kin_result_pelvis_axis) against
 * the file's Plug-in Gait joint powers (LHipPower ...: the Z component,
 * W/kg): hip power needs the pelvis' rotation, which the trunk-less
 * dynamics did not have. Check: hip r >= 0.9 on each side. */
static int hip_power(const gait_trial *t, const gait_dyn_body *body)
{
    gait_error err;
    gait_kin_result *k = NULL;
    gait_dyn_motion m;
    gait_dyn_plane pl;
    gait_dyn_result *r = NULL;
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0; /* the pipeline filtered the joints */
    if (gait_kin_analyse_trial(t, NULL, &k, &err) || gait_dyn_motion_from_kin(k, &m, &pl, &err)) {
        fprintf(stderr, "FAIL: pipeline: %s\n", err.msg);
        gait_kin_result_free(k);
        return 1;
    }
    m.start_time_s = gait_trial_start_time(t);
    int fail = 0;
    if (!m.pelvis_axis_xy || m.trunk_xy) {
        fprintf(stderr, "FAIL: no pelvis axis for this lower-body set\n");
        fail = 1;
    } else if (gait_dyn_solve(body, &m, t, &pl, &o, &r, &err)) {
        fprintf(stderr, "FAIL: solve: %s\n", err.msg);
        fail = 1;
    }
    static const char *const ref[2][3] = { { "LHipPower", "LKneePower", "LAnklePower" },
                                           { "RHipPower", "RKneePower", "RAnklePower" } };
    size_t nf = gait_trial_n_frames(t);
    double *a = malloc(nf * sizeof *a), *b = malloc(nf * sizeof *b);
    for (int s = 0; r && s < 2; s++)
        for (int j = 0; j < 3; j++) {
            /* W -> W/kg */
            size_t n = pairs(r->power, s, j, 1.0 / body->mass, t, find(t, ref[s][j]), 2,
                             nf < m.n_frames ? nf : m.n_frames, a, b);
            double rr = n >= 10 ? gait_test_corr(a, b, n) : NAN;
            printf("pig %s %-5s power against Plug-in Gait's: r = %.3f, %zu frames%s\n",
                   s ? "right" : "left ", gait_dyn_joint_name(j), rr, n,
                   j == 0 ? " (hip against the pelvis axis)" : "");
            if (j == 0)
                fail |= r_below(ref[s][j], rr);
        }
    free(a);
    free(b);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);
    gait_kin_result_free(k);
    return fail;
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
    gait_dyn_plane pl = { { 1, 0, 0 }, { 0, 0, 1 }, 0.0, NULL, 0 };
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
            /* ours in N m -> N mm/kg */
            size_t k = pairs(r->moment, s, j, 1000.0 / mass, t, find(t, ref[s][j]), 0, nf, a, b);
            double se = 0.0, pk = 0.0;
            for (size_t i = 0; i < k; i++) {
                se += (a[i] - b[i]) * (a[i] - b[i]);
                pk = fmax(pk, fabs(b[i]));
            }
            if (k < 10) {
                fprintf(stderr, "FAIL: %s: %zu common frames\n", ref[s][j], k);
                fail = 1;
                continue;
            }
            double rr = gait_test_corr(a, b, k);
            printf("pig %s %-5s r = %.3f  RMS diff %.0f N mm/kg (%.0f %% of peak %.0f), %zu frames\n",
                   s ? "right" : "left ", gait_dyn_joint_name(j), rr, sqrt(se / (double)k),
                   100.0 * sqrt(se / (double)k) / pk, pk, k);
            fail |= r_below(ref[s][j], rr);
        }
    free(a);
    free(b);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);
    fail |= hip_power(t, &body);
    gait_trial_free(t);
    return fail;
}
