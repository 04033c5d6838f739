/* Live plate assignment (gait_dyn_live_plates_frame: what gaitd does with
 * a capture system's unassigned plates, gait/v1 Frame.plates), checked on
 * OpenSim's subject01 walk (two plates) against the offline assignment of
 * the whole trial (gait_dyn_solve's loaded intervals, given per foot by
 * gait_dyn_foot_forces: the slow reference that sees the future):
 *
 *   - frame by frame, causally, the plates (gait_dyn_plate_at) and the
 *     feet's ankle, heel and toe in the lab (the joint centres);
 *   - every foot-frame the reference gives a plate force to gets the same
 *     force live (to 1e-9 N), except while a contact is undecided (its load
 *     between 20 and 100 N: the first frames of a heel strike): at least
 *     90 % of them; and every one of them once the undecided frames are
 *     given back at the decision (gait_dyn_live_plates_backfill), as the
 *     offline rule gives a contact from its onset;
 *   - no foot-frame gets a plate force live that the reference does not
 *     give it (no plate to the wrong foot);
 *   - bad input (an index twice or out of range, NaN) is refused, the
 *     state unchanged, and the function allocates nothing. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc_count.h"
#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/trc.h"
#include "gait/trial.h"
#include "subject01.h"
#include "testutil.h"

int main(void)
{
    gait_test_require_data();
    gait_error err = { 0, "" };
    gait_trial *t = NULL;
    if (gait_test_subject01(&t))
        return 1;
    gait_kin_result *k = NULL;
    gait_kin_joints *j = NULL;
    gait_dyn_motion m;
    gait_dyn_plane pl;
    if (gait_kin_analyse_trial(t, NULL, &k, &err) || gait_dyn_motion_from_kin(k, &m, &pl, &err) ||
        gait_kin_joints_from_trial(t, NULL, &j, &err)) {
        fprintf(stderr, "pipeline: %s\n", err.msg);
        return 1;
    }
    m.start_time_s = gait_trial_start_time(t);
    gait_dyn_body body;
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0;
    gait_dyn_result *rt = NULL;
    double *foot = malloc(m.n_frames * 2 * GAIT_DYN_FOOT_VALUES * sizeof *foot);
    if (!foot || gait_dyn_body_default(&body, 7, 2, 1.80, 72.6, &err) ||
        gait_dyn_solve(&body, &m, t, &pl, &o, &rt, &err) || gait_dyn_foot_forces(t, &pl, &m, rt, foot, &err)) {
        fprintf(stderr, "reference: %s\n", err.msg);
        return 1;
    }
    const size_t np = gait_trial_n_plates(t);
    const double dt = 1.0 / m.rate_hz;
    gait_dyn_live_plates lp;
    gait_dyn_live_plates_init(&lp);
    size_t ref_n = 0, same = 0, undecided = 0, wrong = 0, extra = 0;
    long allocs = 0;
    /* the live forces per foot-frame, given back as decided */
    double *live = malloc(m.n_frames * 2 * GAIT_DYN_FOOT_VALUES * sizeof *live);
    static gait_dyn_live_backfill bf;
    size_t given_back = 0;
    if (!live)
        return 1;
    for (size_t f = 0; f < m.n_frames; f++) {
        unsigned idx[GAIT_DYN_LIVE_PLATES];
        double vals[GAIT_DYN_LIVE_PLATES][GAIT_DYN_FOOT_VALUES];
        size_t n = 0;
        for (size_t p = 0; p < np && n < GAIT_DYN_LIVE_PLATES; p++) {
            double w;
            if (gait_dyn_plate_at(t, p, m.start_time_s + (double)f * dt, dt, pl.up, vals[n], &w, &err)) {
                fprintf(stderr, "plate: %s\n", err.msg);
                return 1;
            }
            if (w > 0.0) /* a plate without a centre of pressure is not sent */
                idx[n++] = (unsigned)p;
        }
        gait_kin_frame kf;
        gait_kin_joints_frame(j, f, &kf);
        double feet[2][3][3];
        static const int jn[2][3] = { { GAIT_JOINT_ANKLE_L, GAIT_JOINT_HEEL_L, GAIT_JOINT_TOE_L },
                                      { GAIT_JOINT_ANKLE_R, GAIT_JOINT_HEEL_R, GAIT_JOINT_TOE_R } };
        for (int s = 0; s < 2; s++)
            for (int q = 0; q < 3; q++)
                for (int c = 0; c < 3; c++)
                    feet[s][q][c] = (kf.valid & (1u << jn[s][q])) ? kf.xyz[jn[s][q]][c] : NAN;
        double out[2][GAIT_DYN_FOOT_VALUES];
        if (alloc_count_available())
            alloc_count_arm();
        int rc = gait_dyn_live_plates_frame(&lp, n, idx, (const double (*)[GAIT_DYN_FOOT_VALUES])vals,
                                            (const double(*)[3][3])feet, pl.up, out, &err);
        size_t nb = gait_dyn_live_plates_backfill(&lp, &bf);
        if (alloc_count_available())
            allocs += alloc_count_disarm();
        if (rc < 0) {
            fprintf(stderr, "FAIL: frame %zu: %s\n", f, err.msg);
            return 1;
        }
        memcpy(&live[f * 2 * GAIT_DYN_FOOT_VALUES], out, sizeof out);
        for (size_t b = 0; b < nb; b++) {
            GAIT_CHECK(bf.e[b].age >= 1 && bf.e[b].age <= f, "given back %u frames before frame %zu", bf.e[b].age, f);
            if (!(bf.e[b].age >= 1 && bf.e[b].age <= f))
                continue;
            gait_dyn_foot_merge(&live[((f - bf.e[b].age) * 2 + (size_t)bf.e[b].side) * GAIT_DYN_FOOT_VALUES],
                                bf.e[b].v, pl.up);
            given_back++;
        }
        for (int s = 0; s < 2; s++) {
            const double *r = &foot[(f * 2 + (size_t)s) * GAIT_DYN_FOOT_VALUES];
            int have_r = isfinite(r[0]), have_l = isfinite(out[s][0]);
            if (have_r) {
                ref_n++;
                if (!have_l) {
                    undecided++;
                } else {
                    double e = 0.0;
                    for (int q = 0; q < 3; q++)
                        e = fmax(e, fabs(out[s][q] - r[q]));
                    if (e < 1e-9)
                        same++;
                    else
                        wrong++;
                }
            } else if (have_l) {
                extra++;
            }
        }
    }
    printf("live plates on subject01: %zu foot-frames with a plate force offline; live: %zu the same, "
           "%zu undecided (onset), %zu other forces, %zu where offline has none; %lu contacts assigned, "
           "%lu dropped; %ld allocations\n",
           ref_n, same, undecided, wrong, extra, lp.n_assigned, lp.n_dropped, allocs);
    /* the undecided frames given back: every foot-frame as offline */
    size_t same_b = 0, other_b = 0;
    for (size_t f = 0; f < m.n_frames; f++)
        for (int s = 0; s < 2; s++) {
            const double *r = &foot[(f * 2 + (size_t)s) * GAIT_DYN_FOOT_VALUES];
            const double *l = &live[(f * 2 + (size_t)s) * GAIT_DYN_FOOT_VALUES];
            if (!isfinite(r[0]) && !isfinite(l[0]))
                continue;
            double e = INFINITY;
            if (isfinite(r[0]) && isfinite(l[0])) {
                e = 0.0;
                for (int q = 0; q < 6; q++)
                    e = fmax(e, fabs(l[q] - r[q]));
            }
            if (e < 1e-9)
                same_b++;
            else
                other_b++;
        }
    printf("with the undecided frames given back at the decision (%zu foot-frames): %zu of %zu the "
           "same, %zu other\n", given_back, same_b, ref_n, other_b);
    GAIT_CHECK(given_back == undecided, "%zu foot-frames given back, %zu were undecided", given_back, undecided);
    GAIT_CHECK(same_b == ref_n && other_b == 0, "given back: %zu of %zu the same, %zu other", same_b, ref_n, other_b);
    free(live);
    GAIT_CHECK(ref_n > 100, "only %zu foot-frames with plates", ref_n);
    GAIT_CHECK(same >= 0.9 * (double)ref_n, "%zu of %zu foot-frames the same live", same, ref_n);
    GAIT_CHECK(extra == 0, "%zu foot-frames with a plate force live and none offline", extra);
    GAIT_CHECK(allocs == 0, "%ld allocations", allocs);
    /* a load far from both feet: dropped (counted) until the plate is
     * unloaded; a load near a foot after that: that foot's */
    {
        gait_dyn_live_plates q;
        gait_dyn_live_plates_init(&q);
        double feet[2][3][3] = { { { 0.0, 0.1, 0.1 }, { -0.05, 0.05, 0.1 }, { 0.15, 0.02, 0.1 } },
                                 { { 0.6, 0.1, -0.1 }, { 0.55, 0.05, -0.1 }, { 0.75, 0.02, -0.1 } } };
        double far[1][GAIT_DYN_FOOT_VALUES] = { { 0, 600, 0, 2.5, 0, 0, 0 } };
        double near[1][GAIT_DYN_FOOT_VALUES] = { { 0, 600, 0, 0.62, 0, -0.1, 0 } };
        double upy[3] = { 0, 1, 0 }, ov[2][GAIT_DYN_FOOT_VALUES];
        unsigned i0[1] = { 4 };
        int r1 = gait_dyn_live_plates_frame(&q, 1, i0, (const double (*)[GAIT_DYN_FOOT_VALUES])far,
                                            (const double(*)[3][3])feet, upy, ov, &err);
        int r2 = gait_dyn_live_plates_frame(&q, 1, i0, (const double (*)[GAIT_DYN_FOOT_VALUES])near,
                                            (const double(*)[3][3])feet, upy, ov, &err);
        GAIT_CHECK(r1 == 0 && r2 == 0 && q.n_dropped == 1 && q.n_assigned == 0,
                   "a far load: %d %d, dropped %lu, assigned %lu", r1, r2, q.n_dropped, q.n_assigned);
        /* unloaded (left out of a frame), then loaded near the right foot */
        GAIT_CHECK(gait_dyn_live_plates_frame(&q, 0, NULL, NULL, (const double(*)[3][3])feet, upy, ov, &err) == 0,
                   "an empty frame");
        int r3 = gait_dyn_live_plates_frame(&q, 1, i0, (const double (*)[GAIT_DYN_FOOT_VALUES])near,
                                            (const double(*)[3][3])feet, upy, ov, &err);
        GAIT_CHECK(r3 == 1 && q.n_assigned == 1 && isnan(ov[0][0]) && ov[1][1] == 600.0,
                   "a near load after unloading: %d, assigned %lu", r3, q.n_assigned);
    }
    /* bad input: refused, state unchanged */
    gait_dyn_live_plates before = lp;
    unsigned idx2[2] = { 1, 1 };
    double v2[2][GAIT_DYN_FOOT_VALUES] = { { 0, 500, 0, 0, 0, 0, 0 }, { 0, 500, 0, 0, 0, 0, 0 } };
    double feet0[2][3][3], out2[2][GAIT_DYN_FOOT_VALUES];
    for (int q = 0; q < 18; q++)
        (&feet0[0][0][0])[q] = 0.0;
    GAIT_CHECK(gait_dyn_live_plates_frame(&lp, 2, idx2, (const double (*)[GAIT_DYN_FOOT_VALUES])v2,
                                          (const double(*)[3][3])feet0, pl.up, out2, &err) == GAIT_EINVAL,
               "a plate twice accepted");
    printf("twice: %s\n", err.msg);
    idx2[1] = GAIT_DYN_LIVE_PLATES;
    GAIT_CHECK(gait_dyn_live_plates_frame(&lp, 2, idx2, (const double (*)[GAIT_DYN_FOOT_VALUES])v2,
                                          (const double(*)[3][3])feet0, pl.up, out2, &err) == GAIT_EINVAL,
               "a plate out of range accepted");
    idx2[1] = 2;
    v2[1][4] = NAN;
    GAIT_CHECK(gait_dyn_live_plates_frame(&lp, 2, idx2, (const double (*)[GAIT_DYN_FOOT_VALUES])v2,
                                          (const double(*)[3][3])feet0, pl.up, out2, &err) == GAIT_EINVAL,
               "NaN accepted");
    printf("NaN: %s\n", err.msg);
    GAIT_CHECK(!memcmp(&before, &lp, sizeof lp), "state changed by bad input");
    GAIT_CHECK(isnan(out2[0][0]) && isnan(out2[1][0]), "out not NaN after bad input");
    free(foot);
    gait_dyn_result_free(rt);
    gait_dyn_motion_release(&m);
    gait_kin_joints_free(j);
    gait_kin_result_free(k);
    gait_trial_free(t);
    return gait_test_report();
}
