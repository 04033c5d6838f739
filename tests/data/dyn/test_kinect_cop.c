/* The estimated centre of pressure on Kinect strides (UCalgary sub1-5
 * Run1, gait_dyn_stride_energy: what the signature's energy group and
 * gaitd take, a 70 kg body from Dempster and Winter's table at the
 * walker's stature): the ground reaction of a 30 Hz skeleton estimated from
 * whole-body dynamics, whose moment carries every segment's second
 * derivatives. Without a bound it put the centre of pressure up to a metre
 * off the foot on most loaded foot-frames and gave peak ankle moments of
 * 260-560 N m (3.7-7.9 N m/kg; normal walking peaks near 1.5 N m/kg,
 * Winter's tables). Checked, independently of the clamp's own code:
 *
 * (a) every estimated foot-frame's centre of pressure (M0 / Fy) within the
 *     foot's extent as gait/invdyn.h states it, from the stride's own raw
 *     points: [min(ankle - 0.09, toe), max(ankle + 0.18, toe + 0.05)];
 * (b) the frames flagged (GAIT_DYN_FLAG_COP_CLAMPED, cop_clamped) are those
 *     whose centre of pressure sits on an edge of that extent, the stride's
 *     counts are the frames', and GAIT_DYN_STRIDE_COP_CLAMPED is set
 *     exactly when a leg's clamped frames exceed GAIT_DYN_COP_CLAMP_MAX of
 *     its estimated ones;
 * (c) all forces estimated, the trunk's residual moment is the excess the
 *     clamps left out, frame by frame (the whole-body moment is the sum of
 *     the ground's and the residual);
 * (d) peak ankle moments within twice the normal peak, 3 N m/kg.
 * The moment the clamps leave out rides up the chain: the bottom-up hip
 * moments and the trunk residual carry it (printed, not bounded). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait/trial.h"
#include "testutil.h"

static const char *const runs[] = {
    "kinect-ucalgary/sub1/Run1/subject1_Seq_1_Gen_F_GeometricPositions_N.csv",
    "kinect-ucalgary/sub2/Run1/subject2_Seq_1_Gen_M_GeometricPositions_N.csv",
    "kinect-ucalgary/sub3/Run1/subject3_Seq_1_Gen_F_GeometricPositions_N.csv",
    "kinect-ucalgary/sub4/Run1/subject4_Seq_1_Gen_M_GeometricPositions_N.csv",
    "kinect-ucalgary/sub5/Run1/subject5_Seq_1_Gen_F_GeometricPositions_N.csv",
};

int main(void)
{
    gait_test_require_data();
    gait_error err = { 0, "" };
    gait_dyn_stride_work *w = NULL;
    if (gait_dyn_stride_work_setup(&w, &err)) {
        fprintf(stderr, "setup: %s\n", err.msg);
        return 1;
    }
    const double mass = 70.0; /* gait_dyn_stride_energy's nominal body */
    size_t n_strides = 0, n_flagged = 0, n_est = 0, n_clamped = 0;
    double worst_peak = 0.0, worst_hip = 0.0, worst_res = 0.0, j2[3] = { 0, 0, 0 };
    for (size_t q = 0; q < sizeof runs / sizeof runs[0]; q++) {
        char path[1024];
        gait_test_data_path(path, sizeof path, runs[q]);
        gait_trial *t = NULL;
        gait_kin_result *k = NULL;
        if (gait_kinect_read(path, &t, &err) || gait_kin_analyse_trial(t, NULL, &k, &err)) {
            fprintf(stderr, "FAIL: %s: %s\n", runs[q], err.msg);
            return 1;
        }
        for (size_t i = 0; i < gait_kin_result_n_strides(k); i++) {
            const gait_stride *st = gait_kin_result_stride(k, i);
            gait_body_dims dims;
            gait_stride_body_dims(st, &dims);
            double ev[GAIT_DYN_N_SIG_ENERGY];
            gait_dyn_stride_summary s;
            if (gait_dyn_stride_energy(w, st, gait_body_dims_stature(&dims), ev, &s, &err)) {
                printf("%s stride %zu: %s\n", runs[q] + 16, i, err.msg);
                continue;
            }
            const gait_dyn_result *r = gait_dyn_stride_work_result(w);
            const size_t n = st->n_raw;
            size_t est[2] = { 0, 0 }, cl[2] = { 0, 0 };
            double peak = 0.0, hip = 0.0, res = 0.0, exmax = 0.0;
            for (size_t f = 0; f < n; f++) {
                int any = 0, all = 1, down = 0;
                for (int sd = 0; sd < 2; sd++) {
                    size_t c = f * 2 + (size_t)sd;
                    peak = fmax(peak, fabs(r->moment[c * GAIT_DYN_MAX_JOINTS + GAIT_DYN_ANKLE]));
                    hip = fmax(hip, fabs(r->moment[c * GAIT_DYN_MAX_JOINTS + GAIT_DYN_HIP]));
                    if (r->source[c] != GAIT_DYN_SRC_ESTIMATED) {
                        GAIT_CHECK(!r->cop_clamped[c], "%s stride %zu sample %zu: clamped, "
                                   "not estimated", runs[q], i, f);
                        all &= r->source[c] == GAIT_DYN_SRC_NONE;
                        continue;
                    }
                    est[sd]++;
                    down = 1;
                    cl[sd] += r->cop_clamped[c];
                    any |= r->cop_clamped[c];
                    /* (a) the extent from the stride's own points */
                    int o = sd ? GAIT_JOINT_SIDE_OFFSET : 0;
                    double xa = st->raw_xy[f][GAIT_JOINT_ANKLE_L + o][0];
                    double xt = st->raw_xy[f][GAIT_JOINT_TOE_L + o][0];
                    double lo = fmin(xa - 0.09, xt), hi = fmax(xa + 0.18, xt + 0.05);
                    const double *g = &r->grf[c * 3];
                    if (g[1] == 0.0)
                        continue;
                    double x = g[2] / g[1], tol = 1e-9;
                    GAIT_CHECK(x >= lo - tol && x <= hi + tol, "%s stride %zu sample %zu %s: "
                               "centre of pressure %.3f m outside the foot [%.3f, %.3f]", runs[q],
                               i, f, sd ? "right" : "left", x, lo, hi);
                    /* (b) flagged = on an edge */
                    int edge = fabs(x - lo) < 1e-9 || fabs(x - hi) < 1e-9;
                    GAIT_CHECK(edge == r->cop_clamped[c], "%s stride %zu sample %zu %s: on an "
                               "edge %d, flagged %d", runs[q], i, f, sd ? "right" : "left", edge,
                               r->cop_clamped[c]);
                }
                GAIT_CHECK(!any == !(r->flags[f] & GAIT_DYN_FLAG_COP_CLAMPED),
                           "%s stride %zu sample %zu: frame flag", runs[q], i, f);
                /* (c) a foot down and every force estimated (no plate):
                 * the trunk residual is what the ground no longer gives
                 * (with no foot down, between one foot's toe off and the
                 * other's strike as a Kinect's events may put them, it is
                 * the whole-body load) */
                if (all && down) {
                    double dr = fabs(r->residual[f * 3 + 2] - r->cop_excess[f]);
                    GAIT_CHECK(dr < 1e-6 * mass, "%s stride %zu sample %zu: trunk residual "
                               "%.6g N m, excess %.6g N m", runs[q], i, f, r->residual[f * 3 + 2],
                               r->cop_excess[f]);
                }
                res = fmax(res, fabs(r->residual[f * 3 + 2]));
                exmax = fmax(exmax, fabs(r->cop_excess[f]));
            }
            for (int sd = 0; sd < 2; sd++) {
                GAIT_CHECK(s.est_frames[sd] == est[sd] && s.cop_clamped[sd] == cl[sd],
                           "%s stride %zu %s: summary %zu/%zu, frames %zu/%zu", runs[q], i,
                           sd ? "right" : "left", s.cop_clamped[sd], s.est_frames[sd], cl[sd],
                           est[sd]);
                int most = (double)cl[sd] > GAIT_DYN_COP_CLAMP_MAX * (double)est[sd];
                GAIT_CHECK(most == (int)((s.cop_legs >> sd) & 1u), "%s stride %zu: cop_legs",
                           runs[q], i);
            }
            GAIT_CHECK(!s.cop_legs == !(s.flags & GAIT_DYN_STRIDE_COP_CLAMPED),
                       "%s stride %zu: stride flag", runs[q], i);
            GAIT_CHECK(fabs(s.cop_excess_max - exmax) < 1e-12, "%s stride %zu: excess max",
                       runs[q], i);
            /* (d) */
            GAIT_CHECK(peak <= 3.0 * mass, "%s stride %zu: peak ankle moment %.0f N m "
                       "(%.2f N m/kg, bound 3)", runs[q], i, peak, peak / mass);
            printf("%s stride %zu (%s): centre of pressure held on %zu/%zu (left) %zu/%zu "
                   "(right) estimated frames%s; peak ankle %.0f N m (%.2f N m/kg), hip %.0f N "
                   "m, trunk residual %.0f N m\n", runs[q] + 16, i,
                   st->side == GAIT_SIDE_LEFT ? "left" : "right", cl[0], est[0], cl[1], est[1],
                   (s.flags & GAIT_DYN_STRIDE_COP_CLAMPED) ? ", most of a stance: flagged" : "",
                   peak, peak / mass, hip, res);
            for (int j = 0; j < 3; j++)
                j2[j] += 0.5 * ev[j]; /* per leg */
            n_strides++;
            n_flagged += (s.flags & GAIT_DYN_STRIDE_COP_CLAMPED) != 0;
            n_est += est[0] + est[1];
            n_clamped += cl[0] + cl[1];
            worst_peak = fmax(worst_peak, peak);
            worst_hip = fmax(worst_hip, hip);
            worst_res = fmax(worst_res, res);
        }
        gait_kin_result_free(k);
        gait_trial_free(t);
    }
    printf("%zu strides: centre of pressure held on the foot on %zu of %zu estimated "
           "foot-frames, %zu strides flagged; peak ankle at most %.0f N m (%.2f N m/kg), hip "
           "%.0f N m, trunk residual %.0f N m\n", n_strides, n_clamped, n_est, n_flagged,
           worst_peak, worst_peak / mass, worst_hip, worst_res);
    if (n_strides)
        printf("mean J2 per leg: hip %.3f, knee %.3f, ankle %.3f N m s/kg\n", j2[0] / (double)n_strides,
               j2[1] / (double)n_strides, j2[2] / (double)n_strides);
    GAIT_CHECK(n_strides >= 10, "%zu strides (expected the 13 of sub1-5 Run1)", n_strides);
    gait_dyn_stride_work_cleanup(w);
    return gait_test_report();
}
