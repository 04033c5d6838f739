/* Inverse dynamics of one stride on its own (gait_dyn_stride_work: what the
 * signature's energy group and the live path use), on OpenSim's subject01
 * walk (markers and two force plates), checked three ways:
 *
 * (a) against a slow reference: the same stride through the allocating
 *     path (a motion built here from the stride's raw_xy with the feet
 *     down as the events say, gait_dyn_solve, gait_dyn_stride): moments
 *     and criteria equal to 1e-9 relative;
 * (b) against the measured ground reaction: the whole trial with its
 *     plates (gait_dyn_solve on gait_dyn_motion_from_kin) over the same
 *     stride's frames (a stride whose feet are on the plates on at least
 *     90 % of its frames). The estimate is whole-body dynamics: in single
 *     support the force follows the plates closely, but its centre of
 *     pressure carries the noise of the trunk's second derivatives (a
 *     rigid HAT, no arms), and double support is split by assumption
 *     (vertical by a cosine transfer, horizontal along the line to the
 *     centre of mass). Bounds, from subject01's figures (README): J2 of
 *     the ankle within 20 %, the knee 30 %, the hip 50 % (underestimated),
 *     J4 total within 30 %, the centre of mass' lower limit of losses
 *     within 10 %; every moment curve r >= 0.7. The signature compares
 *     walkers measured the same way: what matters most there is that the
 *     estimate is the same on every path;
 * (b') a marker set's estimate keeps its centre of pressure on the foot:
 *     held at the foot's edge on at most 10 % of the estimated foot-frames
 *     (subject01: none of 102), the stride not flagged
 *     (GAIT_DYN_STRIDE_COP_CLAMPED; a Kinect's is, test_kinect_cop.c);
 * (c) no allocation inside the solve (counting allocator);
 * (d) the plates' forces given to the stride as measured per foot
 *     (gait_dyn_foot_forces: what a capture system streams), from the lab
 *     through the stride's own frame (gait_dyn_stride_grf_from_lab):
 *     the trial path's moments with the plates, J2 within 1 %, r >= 0.999;
 * and bad input: a stride without the neck or without the opposite
 * foot's events is refused with GAIT_ENODATA, the output untouched. */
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


/* The slow reference: the stride's motion written out here from the
 * header's description (hip, knee, ankle, toe per leg, the neck as the
 * trunk's top, the pelvis axis when flagged; feet down from the events). */
static int reference(const gait_stride *st, const gait_dyn_body *body, gait_dyn_result **out,
                     gait_dyn_stride_summary *sum, gait_error *err)
{
    size_t n = st->n_raw;
    gait_dyn_motion m;
    int rc = gait_dyn_motion_alloc(&m, n, 1.0 / st->raw_dt_s, 3, 1, 0, 1, err);
    if (rc)
        return rc;
    m.start_time_s = st->start_time_s;
    m.legs = 3u;
    double *axis = NULL;
    if (st->quality.flags & GAIT_STRIDE_HIP_PELVIS)
        axis = m.pelvis_axis_xy = malloc(n * 2 * sizeof *axis);
    static const int pts[5] = { GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L, -1,
                                GAIT_JOINT_TOE_L };
    int own = st->side == GAIT_SIDE_RIGHT;
    for (size_t i = 0; i < n; i++) {
        double u = (double)i / (double)(n - 1);
        for (int s = 0; s < 2; s++) {
            for (int p = 0; p < 5; p++) {
                if (pts[p] < 0)
                    continue;
                int j = pts[p] + (s ? GAIT_JOINT_SIDE_OFFSET : 0);
                m.leg_xy[((i * 2 + (size_t)s) * 5 + (size_t)p) * 2] = st->raw_xy[i][j][0];
                m.leg_xy[((i * 2 + (size_t)s) * 5 + (size_t)p) * 2 + 1] = st->raw_xy[i][j][1];
            }
            int down = s == own ? (u <= st->foot_off || i == n - 1)
                                : (u <= st->opp_foot_off || u >= st->opp_foot_strike);
            m.contact[i * 2 + (size_t)s] = (unsigned char)down;
        }
        m.trunk_xy[i * 2] = st->raw_xy[i][GAIT_JOINT_NECK][0];
        m.trunk_xy[i * 2 + 1] = st->raw_xy[i][GAIT_JOINT_NECK][1];
        if (axis) {
            axis[i * 2] = st->raw_xy[i][GAIT_JOINT_PELVIS_UP][0];
            axis[i * 2 + 1] = st->raw_xy[i][GAIT_JOINT_PELVIS_UP][1];
        }
    }
    double S = 0.5 * (st->raw_xy[n - 1][GAIT_JOINT_HIP_L][0] - st->raw_xy[0][GAIT_JOINT_HIP_L][0] +
                      st->raw_xy[n - 1][GAIT_JOINT_HIP_R][0] - st->raw_xy[0][GAIT_JOINT_HIP_R][0]);
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0;
    o.force_cutoff_hz = 0.0;
    rc = gait_dyn_solve(body, &m, NULL, NULL, &o, out, err);
    if (!rc)
        rc = gait_dyn_stride(*out, body, 0, n - 1, st->st.stride_length_m, S, sum, err);
    gait_dyn_motion_release(&m);
    return rc;
}

int main(void)
{
    gait_test_require_data();
    gait_error err = { 0, "" };
    gait_trial *t = NULL;
    if (gait_test_subject01(&t))
        return 1;
    gait_kin_result *k = NULL;
    gait_dyn_motion m;
    gait_dyn_plane pl;
    if (gait_kin_analyse_trial(t, NULL, &k, &err) || gait_dyn_motion_from_kin(k, &m, &pl, &err)) {
        fprintf(stderr, "pipeline: %s\n", err.msg);
        return 1;
    }
    m.start_time_s = gait_trial_start_time(t);
    /* body: OpenSim's subject01 is 72.6 kg (its model), 1.80 m */
    gait_dyn_body body;
    if (gait_dyn_body_default(&body, 7, 2, 1.80, 72.6, &err)) {
        fprintf(stderr, "body: %s\n", err.msg);
        return 1;
    }
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0; /* the pipeline filtered the joints */
    gait_dyn_result *rt = NULL;
    if (gait_dyn_solve(&body, &m, t, &pl, &o, &rt, &err)) {
        fprintf(stderr, "trial solve: %s\n", err.msg);
        return 1;
    }
    /* the plates per foot in the lab, as a capture system streams them */
    double *foot = malloc(m.n_frames * 2 * GAIT_DYN_FOOT_VALUES * sizeof *foot);
    if (!foot || gait_dyn_foot_forces(t, &pl, &m, rt, foot, &err)) {
        fprintf(stderr, "foot forces: %s\n", err.msg);
        return 1;
    }
    gait_dyn_stride_work *w = NULL;
    if (gait_dyn_stride_work_setup(&w, &err)) {
        fprintf(stderr, "setup: %s\n", err.msg);
        return 1;
    }
    int fail = 0;
    size_t ns = gait_kin_result_n_strides(k), n_plate = 0;
    double worst_ref = 0.0;
    for (size_t i = 0; i < ns; i++) {
        const gait_stride *st = gait_kin_result_stride(k, i);
        gait_dyn_stride_summary sw, sr, sm;
        if (alloc_count_available())
            alloc_count_arm();
        int rc = gait_dyn_stride_work_solve(w, &body, st, NULL, NULL, &sw, &err);
        long na = alloc_count_available() ? alloc_count_disarm() : 0;
        if (rc) {
            printf("stride %zu (%s): %s\n", i, st->side == GAIT_SIDE_LEFT ? "left" : "right",
                   err.msg);
            continue;
        }
        if (na) {
            fprintf(stderr, "FAIL: stride %zu: %ld allocations inside the solve\n", i, na);
            fail = 1;
        }
        /* (a) the slow reference */
        gait_dyn_result *rr = NULL;
        if (reference(st, &body, &rr, &sr, &err)) {
            fprintf(stderr, "FAIL: stride %zu: reference: %s\n", i, err.msg);
            fail = 1;
            continue;
        }
        const gait_dyn_result *rw = gait_dyn_stride_work_result(w);
        size_t n = st->n_raw;
        for (size_t q = 0; q < n * 2 * GAIT_DYN_MAX_JOINTS; q++) {
            double a = rw->moment[q], b = rr->moment[q];
            if (isnan(a) != isnan(b) || (isfinite(a) && fabs(a - b) > 1e-9 * (1.0 + fabs(b)))) {
                fprintf(stderr, "FAIL: stride %zu: moment %zu: %g against %g\n", i, q, a, b);
                fail = 1;
                break;
            }
            if (isfinite(a))
                worst_ref = fmax(worst_ref, fabs(a - b));
        }
        for (int s = 0; s < 2; s++)
            for (int j = 0; j < 3; j++)
                if (fabs(sw.joint[s][j].crit.J2 - sr.joint[s][j].crit.J2) >
                    1e-9 * sr.joint[s][j].crit.J2) {
                    fprintf(stderr, "FAIL: stride %zu: J2 differs from the reference\n", i);
                    fail = 1;
                }
        if (isnan(sw.com.loss_lower_limit) != isnan(sr.com.loss_lower_limit) ||
            fabs(sw.com.loss_lower_limit - sr.com.loss_lower_limit) > 1e-9 * (1.0 + fabs(sr.com.loss_lower_limit))) {
            fprintf(stderr, "FAIL: stride %zu: centre-of-mass losses differ\n", i);
            fail = 1;
        }
        /* (b') the centre of pressure held on the foot, rarely */
        size_t n_fe = sw.est_frames[0] + sw.est_frames[1], n_cl = sw.cop_clamped[0] + sw.cop_clamped[1];
        printf("stride %zu: centre of pressure held at the foot's edge on %zu of %zu estimated "
               "foot-frames%s\n", i, n_cl, n_fe,
               (sw.flags & GAIT_DYN_STRIDE_COP_CLAMPED) ? " (flagged)" : "");
        if (10 * n_cl > n_fe || (sw.flags & GAIT_DYN_STRIDE_COP_CLAMPED)) {
            fprintf(stderr, "FAIL: stride %zu: centre of pressure held on %zu of %zu foot-frames\n",
                    i, n_cl, n_fe);
            fail = 1;
        }
        /* (b) the measured forces over the same frames, where both feet's
         * contacts of the stride fall on the plates */
        size_t f0 = st->start_frame, f1 = st->end_frame;
        int measured = f1 < rt->n_frames && f1 == f0 + n - 1;
        size_t n_est = 0;
        for (size_t f = f0; measured && f <= f1; f++) {
            if (rt->flags[f] & GAIT_DYN_FLAG_GAP)
                measured = 0;
            n_est += (rt->flags[f] & GAIT_DYN_FLAG_ESTIMATED) != 0;
        }
        /* the plates' loading edges lag the kinematic strikes by a frame
         * or two (estimated there, as the live path does throughout) */
        if (10 * n_est > n)
            measured = 0;
        if (measured &&
            gait_dyn_stride(rt, &body, f0, f1, st->st.stride_length_m, NAN, &sm, &err) == 0) {
            n_plate++;
            printf("stride %zu (%s, %zu samples), estimated against measured forces (plates "
                   "on %zu of its frames):\n", i, st->side == GAIT_SIDE_LEFT ? "left" : "right", n,
                   n - n_est);
            double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
            for (int s = 0; s < 2; s++)
                for (int j = 0; j < 3; j++) {
                    double e = sw.joint[s][j].crit.J2, g = sm.joint[s][j].crit.J2;
                    size_t c = 0;
                    for (size_t f = 0; f < n; f++) {
                        a[c] = rw->moment[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                        b[c] = rt->moment[((f0 + f) * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                        if (isfinite(a[c]) && isfinite(b[c]))
                            c++;
                    }
                    double r = gait_test_corr(a, b, c), rel = (e - g) / g;
                    static const double relmax[3] = { 0.5, 0.3, 0.2 }, rmins[3] = { 0.7, 0.7, 0.7 };
                    double rmin = rmins[j];
                    printf("  %s %-5s J2 %.2f against %.2f N m s (%+.1f %%), moment r = %.3f\n",
                           s ? "right" : "left ", gait_dyn_joint_name(j), e, g, 100.0 * rel, r);
                    if (!(fabs(rel) <= relmax[j]) || !(r >= rmin)) {
                        fprintf(stderr, "FAIL: stride %zu %s %s: J2 %+.1f %% (within %.0f %%), "
                                "r = %.3f (>= %.1f)\n", i, s ? "right" : "left",
                                gait_dyn_joint_name(j), 100.0 * rel, 100.0 * relmax[j], r, rmin);
                        fail = 1;
                    }
                }
            double rel4 = (sw.total.J4 - sm.total.J4) / sm.total.J4;
            printf("  J4 total %.3f against %.3f N m s^2 (%+.1f %%); COM loss lower limit %.1f "
                   "against %.1f J\n", sw.total.J4, sm.total.J4, 100.0 * rel4,
                   sw.com.loss_lower_limit, sm.com.loss_lower_limit);
            double rell = (sw.com.loss_lower_limit - sm.com.loss_lower_limit) /
                          sm.com.loss_lower_limit;
            if (!(fabs(rel4) <= 0.3) || !(fabs(rell) <= 0.1)) {
                fprintf(stderr, "FAIL: stride %zu: J4 total %+.1f %% (within 30 %%), losses "
                        "%+.1f %% (within 10 %%)\n", i, 100.0 * rel4, 100.0 * rell);
                fail = 1;
            }
            free(a);
            free(b);
        }
        /* (d) the plates' forces given to the stride as measured per foot
         * (what a capture system that assigns its plates to the feet would
         * send): from the lab through the stride's own frame
         * (gait_dyn_stride_grf_from_lab), each plate to the foot the trial
         * path gave it, the mean over each frame's interval as the trial
         * path takes it: the trial path's moments with the plates, frame
         * by frame */
        if (measured) {
            static double fgrf[GAIT_STRIDE_MAX_RAW * 2 * 3];
            for (size_t q = 0; q < n * 2 * 3; q++)
                fgrf[q] = NAN;
            for (size_t f = 0; f < n; f++)
                for (int sd = 0; sd < 2; sd++) {
                    const double *q7 = &foot[((f0 + f) * 2 + (size_t)sd) * GAIT_DYN_FOOT_VALUES];
                    if (isfinite(q7[0]) &&
                        gait_dyn_stride_grf_from_lab(st, f, q7, q7 + 3, &fgrf[(f * 2 + (size_t)sd) * 3],
                                                     &err)) {
                        fprintf(stderr, "FAIL: stride %zu: %s\n", i, err.msg);
                        fail = 1;
                    }
                }
            gait_dyn_stride_summary sp;
            if (gait_dyn_stride_work_solve(w, &body, st, fgrf, NULL, &sp, &err)) {
                fprintf(stderr, "FAIL: stride %zu with measured forces: %s\n", i, err.msg);
                fail = 1;
            } else {
                const gait_dyn_result *rp = gait_dyn_stride_work_result(w);
                double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
                printf("stride %zu with the plates' forces as measured per foot, against the "
                       "trial path with the plates:\n", i);
                for (int sd = 0; sd < 2; sd++)
                    for (int j = 0; j < 3; j++) {
                        size_t c = 0;
                        for (size_t f = 0; f < n; f++) {
                            a[c] = rp->moment[(f * 2 + (size_t)sd) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                            b[c] = rt->moment[((f0 + f) * 2 + (size_t)sd) * GAIT_DYN_MAX_JOINTS + (size_t)j];
                            if (isfinite(a[c]) && isfinite(b[c]) &&
                                rp->source[f * 2 + (size_t)sd] != GAIT_DYN_SRC_ESTIMATED)
                                c++;
                        }
                        double r = gait_test_corr(a, b, c);
                        double e = sp.joint[sd][j].crit.J2, g = sm.joint[sd][j].crit.J2;
                        printf("  %s %-5s J2 %.2f against %.2f N m s (%+.1f %%), moment r = %.4f\n",
                               sd ? "right" : "left ", gait_dyn_joint_name(j), e, g,
                               100.0 * (e - g) / g, r);
                        if (!(fabs(e - g) <= 0.01 * g) || !(r >= 0.999)) {
                            fprintf(stderr, "FAIL: stride %zu %s %s, measured per foot: J2 %+.1f %% "
                                    "(within 1 %%), r = %.4f (>= 0.999)\n", i, sd ? "right" : "left",
                                    gait_dyn_joint_name(j), 100.0 * (e - g) / g, r);
                            fail = 1;
                        }
                    }
                free(a);
                free(b);
            }
        }
        gait_dyn_result_free(rr);
    }
    printf("%zu strides; against the allocating reference within %.3g N m; %zu with both feet "
           "on plates\n", ns, worst_ref, n_plate);
    if (!alloc_count_available())
        printf("allocation count skipped: allocator not interposable (sanitizer build)\n");
    if (n_plate == 0) {
        fprintf(stderr, "FAIL: no stride with measured forces to compare\n");
        fail = 1;
    }

    /* bad input: the output is left as it was */
    if (ns) {
        static gait_stride bad;
        bad = *gait_kin_result_stride(k, 0);
        gait_dyn_stride_summary keep;
        memset(&keep, 0x5a, sizeof keep);
        gait_dyn_stride_summary before = keep;
        bad.raw_xy[3][GAIT_JOINT_NECK][0] = NAN;
        int rc1 = gait_dyn_stride_work_solve(w, &body, &bad, NULL, NULL, &keep, &err);
        printf("without the neck: %d, %s\n", rc1, err.msg);
        bad = *gait_kin_result_stride(k, 0);
        bad.opp_foot_strike = NAN;
        int rc2 = gait_dyn_stride_work_solve(w, &body, &bad, NULL, NULL, &keep, &err);
        printf("without the opposite strike: %d, %s\n", rc2, err.msg);
        double ev[GAIT_DYN_N_SIG_ENERGY];
        int rc3 = gait_dyn_stride_energy(w, &bad, 0.1, ev, NULL, &err);
        printf("stature 0.1 m: %d, %s\n", rc3, err.msg);
        if (rc1 != GAIT_ENODATA || rc2 != GAIT_ENODATA || rc3 != GAIT_EINVAL ||
            memcmp(&keep, &before, sizeof keep) || gait_dyn_stride_work_result(w) != NULL) {
            fprintf(stderr, "FAIL: bad strides not refused cleanly\n");
            fail = 1;
        }
    }
    gait_dyn_stride_work_cleanup(w);
    gait_dyn_stride_work_cleanup(NULL);
    free(foot);
    gait_dyn_result_free(rt);
    gait_dyn_motion_release(&m);
    gait_kin_result_free(k);
    gait_trial_free(t);
    return fail;
}
