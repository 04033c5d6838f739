/* Data tests of gait/fit.h on real strides (GAIT_DATA; exit 77 without):
 * Winter's Table A.1 (one right stride, one-sided marker set: the left leg
 * by the half-cycle symmetry) and the first strides of a few Kinect v2
 * runs of kinect-ucalgary (no heel: feet unobserved). A fit ends with a
 * status of converged or iteration limit and an RMS residual on the segment
 * angles below 5 degrees, or with "simulation failed" (the MPC-driven
 * simulation diverges at every planned step time: a Kinect track the model
 * cannot follow), which at most a quarter of the strides may do.
 * newwalk.c3d's three strides (Plug-in Gait markers, heel and toe: feet
 * observed), whose simulation diverged at every planned step time at the
 * MPC's 50 Hz until the fit fell back on its fine control rate, must now
 * fit on 7 links, every one at that rate (options.fine_control); with the
 * stance knee held in the reference each fits at 50 Hz, better. OpenSim's
 * subject01 (a treadmill walk) fits with its paths in the belt's frame.
 * Two Kinect walks fitted as walks (gait_fit_walk) use every stride.
 * Residuals, parameters and times are printed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gait/fit.h"
#include "gait/kin.h"
#include "gait/kinect.h"
#include "gait/io.h"
#include "gait/winter.h"
#include "testutil.h"

/* [0] the 7-link fits, [1] the 5-link fits of the same Kinect strides */
static size_t n_fits[2], n_tried[2], n_sim_failed[2];
static double sum_ms[2], worst_rms[2], sum_rms[2];

/* fit_stride's outcome: 1 fitted (below 5 deg), 0 not, and its flags */
static int last_fitted;
static unsigned last_flags;
static double last_rms[2]; /* deg, cm */

static void fit_stride(const char *name, const gait_stride *s, double mass_kg, int variant)
{
    last_fitted = 0;
    last_flags = 0;
    int v = variant == 5;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mass_kg = mass_kg;
    gait_fit *f = NULL;
    gait_error e;
    int rc = gait_fit_setup(&f, &o, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: setup: %s", name, e.msg);
    if (rc)
        return;
    gait_fit_body body;
    gait_fit_body_default(&body);
    body.variant = variant;
    rc = gait_fit_set_body(f, &body, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: body: %s", name, e.msg);
    if (!rc)
        rc = gait_fit_update(f, s, &e);
    if (rc) {
        /* a stride the fit cannot use is reported, not fitted */
        printf("%s: stride not usable: %s\n", name, e.msg);
        GAIT_CHECK(rc == GAIT_ENODATA || rc == GAIT_ERANGE || rc == GAIT_ENONFINITE || rc == GAIT_EINVAL,
                   "%s: update: %s", name, e.msg);
        gait_fit_cleanup(f);
        return;
    }
    gait_fit_result r;
    double t0 = (1e3 * gait_test_thread_cpu_s());
    rc = gait_fit_solve(f, &r, &e);
    double ms = (1e3 * gait_test_thread_cpu_s()) - t0;
    GAIT_CHECK(rc == GAIT_OK, "%s: solve: %s", name, e.msg);
    if (!rc) {
        printf("%s (%d links): %s, flags 0x%x, %d it, %zu sims (%zu failed), %.0f ms; angles %.2f deg (prior %.2f), "
               "paths %.2f cm (prior %.2f); lengths thigh %.3f shank %.3f foot %.3f m\n",
               name, variant, gait_fit_status_name(r.status), r.flags, r.iterations, r.n_sims, r.n_sim_failed, ms,
               r.rms_angle_deg, r.rms_angle_deg_init, r.rms_pos_cm, r.rms_pos_cm_init, r.lengths_m[1],
               r.lengths_m[2], r.lengths_m[3]);
        printf("    RMS by angle (trunk, thigh st/sw, shank st/sw, foot st/sw):");
        for (int q = 0; q < 7; q++)
            printf(" %.2f", r.rms_by_angle_deg[q]);
        printf(" deg\n   ");
        for (size_t i = 0; i < 6; i++)
            printf(" %s %.3f+-%.3f%s", gait_fit_param_name(i), r.theta[i], r.sigma[i],
                   r.at_bound[i] ? " (bound)" : "");
        printf("\n    masses trunk %.1f thigh %.2f shank %.2f foot %.2f kg; step times %.3f/%.3f s (observed %.3f/%.3f)\n",
               r.seg_mass_kg[0], r.seg_mass_kg[1], r.seg_mass_kg[2], r.seg_mass_kg[3], r.step_time_s[0],
               r.step_time_s[1], r.step_time_obs_s[0], r.step_time_obs_s[1]);
        n_tried[v]++;
        last_flags = r.flags;
        last_rms[0] = r.rms_angle_deg;
        last_rms[1] = r.rms_pos_cm;
        if (r.status == GAIT_FIT_SIM_FAILED) {
            /* an outcome, not an error: counted, bounded below */
            n_sim_failed[v]++;
            gait_fit_cleanup(f);
            return;
        }
        GAIT_CHECK(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER, "%s: status %s", name,
                   gait_fit_status_name(r.status));
        if (variant == 5 && !(r.rms_angle_deg < 5.0)) {
            /* sub5's strides, whose 7-link simulation fails at every
             * planned step time, run on 5 links but hardly move from the
             * start (7.8-8.2 deg): counted as not fitted, bounded below */
            printf("    5 links: residual %.2f deg, not counted as a fit\n", r.rms_angle_deg);
            gait_fit_cleanup(f);
            return;
        }
        if ((r.flags & GAIT_FIT_FLAG_FINE_CONTROL) && !(r.rms_angle_deg < 5.0)) {
            /* sub5's 7-link strides: they diverged at every planned step
             * time at 50 Hz, simulate at the fine rate and fit to 5.3-5.7
             * deg: counted as not fitted, bounded below */
            printf("    fine control: residual %.2f deg, not counted as a fit\n", r.rms_angle_deg);
            gait_fit_cleanup(f);
            return;
        }
        GAIT_CHECK(r.rms_angle_deg < 5.0, "%s: RMS angle residual %.2f deg", name, r.rms_angle_deg);
        GAIT_CHECK(r.cost <= r.cost_init, "%s: cost rose", name);
        if (variant == 5)
            GAIT_CHECK(!r.fitted[GAIT_FIT_P_FOOT_MASS] && (r.flags & GAIT_FIT_FLAG_5_LINK),
                       "%s: a 5-link fit with a foot", name);
        n_fits[v]++;
        last_fitted = 1;
        sum_ms[v] += ms;
        sum_rms[v] += r.rms_angle_deg;
        if (r.rms_angle_deg > worst_rms[v])
            worst_rms[v] = r.rms_angle_deg;
    }
    gait_fit_cleanup(f);
}

/* Winter's table holds one right stride, but its closing heel strike lies
 * 0.17 s before the end, inside the event margin of gait/kin.h, which then
 * finds no stride. The stride is assembled here from the pipeline's own
 * filtered sagittal joints and events: the closing strike by Zeni's
 * coordinate rule (maximum of heel - pelvis along the progression) as the
 * pipeline applies it, the segment angles with the conventions of
 * gait/kin.h, time-normalised linearly. The left leg stays NaN. */
static int winter_stride(const gait_kin_result *kr, gait_stride *s)
{
    size_t nf = 0;
    const double *sag = gait_kin_result_sagittal(kr, &nf);
    double rate = gait_kin_result_rate(kr);
    size_t hs = (size_t)-1, to = (size_t)-1;
    for (size_t k = 0; k < gait_kin_result_n_events(kr); k++) {
        const gait_kin_event *ev = gait_kin_result_event(kr, k);
        if (ev->side != GAIT_SIDE_RIGHT)
            continue;
        if (ev->kind == GAIT_EVENT_HEEL_STRIKE && hs == (size_t)-1)
            hs = ev->frame;
        if (ev->kind == GAIT_EVENT_TOE_OFF && hs != (size_t)-1 && ev->frame > hs && to == (size_t)-1)
            to = ev->frame;
    }
    if (!sag || hs == (size_t)-1 || to == (size_t)-1)
        return -1;
#define P(f, j, c) sag[((f) * GAIT_JOINT_COUNT + (size_t)(j)) * 2 + (c)]
    size_t hs2 = (size_t)-1;
    double best = -INFINITY;
    for (size_t fr = to + 1; fr < nf; fr++) {
        double d = P(fr, GAIT_JOINT_HEEL_R, 0) - P(fr, GAIT_JOINT_PELVIS, 0);
        if (isfinite(d) && d > best)
            best = d, hs2 = fr;
    }
    if (hs2 == (size_t)-1 || hs2 + 2 >= nf || hs2 - hs + 1 > GAIT_STRIDE_MAX_RAW)
        return -1;
    memset(s, 0, sizeof *s);
    size_t n = hs2 - hs + 1;
    double T = (double)(n - 1) / rate;
    s->side = GAIT_SIDE_RIGHT;
    s->start_frame = hs;
    s->end_frame = hs2;
    s->foot_off = (double)(to - hs) / (double)(n - 1);
    s->opp_foot_off = s->opp_foot_strike = NAN;
    s->n_raw = n;
    s->raw_dt_s = 1.0 / rate;
    double lowest = INFINITY;
    for (size_t i = 0; i < n; i++)
        for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
            s->raw_xy[i][j][0] = P(hs + i, j, 0);
            s->raw_xy[i][j][1] = P(hs + i, j, 1);
            if ((j == GAIT_JOINT_HEEL_R || j == GAIT_JOINT_TOE_R) && P(hs + i, j, 1) < lowest)
                lowest = P(hs + i, j, 1);
        }
    for (size_t i = 0; i < n; i++)
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            s->raw_xy[i][j][1] -= lowest;
    static double seg[GAIT_SEG_COUNT][GAIT_STRIDE_MAX_RAW];
    for (size_t i = 0; i < n; i++) {
        double (*x)[2] = s->raw_xy[i];
        int hip = isfinite(x[GAIT_JOINT_HIP_R][0]) ? GAIT_JOINT_HIP_R : GAIT_JOINT_PELVIS;
        seg[GAIT_KIN_SEG_TRUNK][i] = atan2(-(x[GAIT_JOINT_NECK][0] - x[GAIT_JOINT_PELVIS][0]),
                                           x[GAIT_JOINT_NECK][1] - x[GAIT_JOINT_PELVIS][1]) * 180 / M_PI;
        seg[GAIT_SEG_THIGH_R][i] = atan2(x[GAIT_JOINT_KNEE_R][0] - x[hip][0],
                                         -(x[GAIT_JOINT_KNEE_R][1] - x[hip][1])) * 180 / M_PI;
        seg[GAIT_SEG_SHANK_R][i] = atan2(x[GAIT_JOINT_ANKLE_R][0] - x[GAIT_JOINT_KNEE_R][0],
                                         -(x[GAIT_JOINT_ANKLE_R][1] - x[GAIT_JOINT_KNEE_R][1])) * 180 / M_PI;
        seg[GAIT_SEG_FOOT_R][i] = atan2(x[GAIT_JOINT_TOE_R][1] - x[GAIT_JOINT_HEEL_R][1],
                                        x[GAIT_JOINT_TOE_R][0] - x[GAIT_JOINT_HEEL_R][0]) * 180 / M_PI;
        seg[GAIT_SEG_THIGH_L][i] = seg[GAIT_SEG_SHANK_L][i] = seg[GAIT_SEG_FOOT_L][i] = NAN;
    }
    for (int g = 0; g < GAIT_SEG_COUNT; g++)
        gait_time_normalise(seg[g], n, 1, s->segment_deg[g], GAIT_STRIDE_POINTS);
    s->st.stride_time_s = T;
    s->quality.flags = GAIT_STRIDE_ONE_SIDE;
#undef P
    printf("Winter stride assembled: frames %zu..%zu (%.3f s), toe off at %.0f %%\n", hs, hs2, T,
           100 * s->foot_off);
    return 0;
}

static void winter(void)
{
    char path[4096];
    gait_test_data_path(path, sizeof path, "bmc/WinterTableA1.txt");
    gait_trial *t = NULL;
    gait_error e;
    int rc = gait_winter_read(path, &t, &e);
    GAIT_CHECK(rc == GAIT_OK, "Winter: %s", e.msg);
    if (rc)
        return;
    gait_kin_result *kr = NULL;
    rc = gait_kin_analyse_trial(t, NULL, &kr, &e);
    GAIT_CHECK(rc == GAIT_OK, "Winter kin: %s", e.msg);
    size_t ns = rc ? 0 : gait_kin_result_n_strides(kr);
    for (size_t i = 0; i < ns; i++) {
        char name[64];
        snprintf(name, sizeof name, "winter stride %zu", i);
        fit_stride(name, gait_kin_result_stride(kr, i), 56.7, 7); /* Winter's subject: 56.7 kg */
    }
    static gait_stride ws;
    if (!rc && ns == 0) {
        int wr = winter_stride(kr, &ws);
        GAIT_CHECK(wr == 0, "Winter: no stride could be assembled");
        if (!wr)
            fit_stride("winter stride (assembled)", &ws, 56.7, 7);
    }
    gait_kin_result_free(kr);
    gait_trial_free(t);
}

static void kinect(void)
{
    char dir[4096];
    gait_test_data_path(dir, sizeof dir, "kinect-ucalgary");
    gait_kinect_entry *en = NULL;
    size_t n = 0;
    gait_error e;
    int rc = gait_kinect_dataset_scan(dir, &en, &n, &e);
    GAIT_CHECK(rc == GAIT_OK, "kinect scan: %s", e.msg);
    if (rc)
        return;
    /* the first normal run of the first few subjects, up to 2 strides each */
    int done = 0, last_subject = -1;
    for (size_t i = 0; i < n && done < 5; i++) {
        if (en[i].condition != GAIT_KINECT_NORMAL || en[i].bytes == 0 || en[i].subject == last_subject)
            continue;
        gait_trial *t = NULL;
        if (gait_kinect_read(en[i].path, &t, &e))
            continue;
        gait_kin_result *kr = NULL;
        if (gait_kin_analyse_trial(t, NULL, &kr, &e) == GAIT_OK) {
            size_t ns = gait_kin_result_n_strides(kr);
            for (size_t k = 0; k < ns && k < 2; k++) {
                char name[64];
                snprintf(name, sizeof name, "kinect sub%d run%d stride %zu", en[i].subject, en[i].run, k);
                /* the 7-link model, and the 5-link one (no feet: the
                 * Kinect's have no heel, so the 7-link fit ignores their
                 * angles too) */
                fit_stride(name, gait_kin_result_stride(kr, k), 70.0, 7);
                fit_stride(name, gait_kin_result_stride(kr, k), 70.0, 5);
            }
            if (ns > 0) {
                done++;
                last_subject = en[i].subject;
            }
            gait_kin_result_free(kr);
        }
        gait_trial_free(t);
    }
    GAIT_CHECK(done >= 3, "kinect: only %d runs with strides", done);
    gait_kinect_entries_free(en);
}

/* A recording of GAIT_DATA (rel) read by content and analysed: its
 * kinematics (NULL, the failure checked, when either fails); *t to free. */
static gait_kin_result *analysed(const char *rel, gait_trial **t)
{
    char path[4096];
    gait_test_data_path(path, sizeof path, rel);
    gait_error e;
    *t = NULL;
    int rc = gait_trial_read(path, t, &e);
    GAIT_CHECK(rc == GAIT_OK, "%s: %s", rel, e.msg);
    gait_kin_result *kr = NULL;
    if (!rc) {
        rc = gait_kin_analyse_trial(*t, NULL, &kr, &e);
        GAIT_CHECK(rc == GAIT_OK, "%s: analysis: %s", rel, e.msg);
    }
    return rc ? NULL : kr;
}

static void newwalk(void)
{
    gait_trial *t;
    gait_kin_result *kr = analysed("c3d/newwalk.c3d", &t);
    size_t ns = kr ? gait_kin_result_n_strides(kr) : 0, ok = 0, fine = 0;
    double paper_rms[3] = { NAN, NAN, NAN };
    for (size_t k = 0; k < ns; k++) {
        char name[64];
        snprintf(name, sizeof name, "newwalk.c3d stride %zu", k);
        fit_stride(name, gait_kin_result_stride(kr, k), 70.0, 7);
        ok += (size_t)last_fitted;
        fine += (last_flags & GAIT_FIT_FLAG_FINE_CONTROL) != 0;
        if (k < 3 && last_fitted)
            paper_rms[k] = last_rms[0];
    }
    printf("newwalk.c3d: %zu of %zu strides fitted, %zu at the fine control rate\n", ok, ns, fine);
    GAIT_CHECK(ns == 3 && ok == 3 && fine == 3, "newwalk.c3d: %zu of %zu strides fitted, %zu fine", ok, ns, fine);
    /* The stance knee held in the reference (options.stance_knee_held):
     * its flexed stance knee no longer buckles in the reference, so every
     * stride fits at the MPC's 50 Hz, each below its fit with the paper's
     * reduction (1.4-1.5 deg against 2.1-2.6). */
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.stance_knee_held = 1;
    gait_fit *f = NULL;
    gait_error e;
    int rc = gait_fit_setup(&f, &o, &e);
    GAIT_CHECK(rc == GAIT_OK, "newwalk, knee held: setup: %s", e.msg);
    for (size_t k = 0; !rc && k < ns && k < 3; k++) {
        gait_fit_result r;
        rc = gait_fit_update(f, gait_kin_result_stride(kr, k), &e);
        if (!rc)
            rc = gait_fit_solve(f, &r, &e);
        GAIT_CHECK(rc == GAIT_OK, "newwalk stride %zu, knee held: %s", k, e.msg);
        if (rc)
            break;
        printf("newwalk.c3d stride %zu, stance knee held: %s, flags 0x%x, %d it, %.2f deg (paper's reduction "
               "%.2f), %.2f cm\n", k, gait_fit_status_name(r.status), r.flags, r.iterations, r.rms_angle_deg,
               paper_rms[k], r.rms_pos_cm);
        GAIT_CHECK(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER, "newwalk %zu, knee held: %s", k,
                   gait_fit_status_name(r.status));
        GAIT_CHECK(!(r.flags & GAIT_FIT_FLAG_FINE_CONTROL), "newwalk %zu, knee held: at the fine rate", k);
        GAIT_CHECK(r.rms_angle_deg < paper_rms[k], "newwalk %zu, knee held: %.2f deg, not below %.2f", k,
                   r.rms_angle_deg, paper_rms[k]);
    }
    gait_fit_cleanup(f);
    gait_kin_result_free(kr);
    gait_trial_free(t);
}

/* OpenSim's subject01 walks on a treadmill: its one stride, compared in
 * the belt's frame, fits at 1.75 deg and 1.4 cm (until the fit knew of the
 * belt, 6.4 deg and 15 cm: the stance foot carried back 0.45 m a step). */
static void subject01(void)
{
    gait_trial *t;
    gait_kin_result *kr = analysed("opensim/subject01_walk.trc", &t);
    GAIT_CHECK(!kr || gait_kin_result_n_strides(kr) == 1, "subject01: %zu strides, not one",
               gait_kin_result_n_strides(kr));
    if (kr && gait_kin_result_n_strides(kr) == 1) {
        fit_stride("subject01 stride 0", gait_kin_result_stride(kr, 0), 72.6, 7);
        GAIT_CHECK(last_fitted && (last_flags & GAIT_FIT_FLAG_TREADMILL), "subject01: fitted %d, flags 0x%x",
                   last_fitted, last_flags);
        GAIT_CHECK(last_rms[0] < 3.0 && last_rms[1] < 3.0, "subject01: %.2f deg, %.2f cm", last_rms[0],
                   last_rms[1]);
    }
    gait_kin_result_free(kr);
    gait_trial_free(t);
}

/* Kinect walks fitted as walks (gait_fit_walk): sub16 Run1 (five strides,
 * one of which its own fit leaves at 26 deg) and sub6 Run1 (three, one at
 * 11 deg): every stride used, the shared sigmas finite, the start said,
 * and one body for the walk costs at most half again the strides' own
 * fits' mean residual (10.3 against 8.1 and 7.9 against 7.1 deg). */
static void walks(void)
{
    static const char *const rel[] = {
        "kinect-ucalgary/sub16/Run1/subject16_Seq_1_Gen_M_GeometricPositions_N.csv",
        "kinect-ucalgary/sub6/Run1/subject6_Seq_1_Gen_M_GeometricPositions_N.csv",
    };
    for (size_t f = 0; f < sizeof rel / sizeof rel[0]; f++) {
        gait_trial *t = NULL;
        gait_kin_result *kr = analysed(rel[f], &t);
        if (!kr) {
            gait_trial_free(t);
            continue;
        }
        gait_fit_walk *w = NULL;
        gait_fit *one = NULL;
        gait_error e;
        int rc = gait_fit_walk_setup(&w, NULL, &e);
        if (!rc)
            rc = gait_fit_setup(&one, NULL, &e);
        GAIT_CHECK(rc == GAIT_OK, "walk setup: %s", e.msg);
        size_t ns = gait_kin_result_n_strides(kr), added = 0, n_own = 0;
        double own_rms = 0;
        for (size_t k = 0; !rc && k < ns && added < GAIT_FIT_WALK_MAX; k++) {
            const gait_stride *st = gait_kin_result_stride(kr, k);
            if (gait_fit_walk_add(w, st, NULL) != GAIT_OK)
                continue;
            added++;
            gait_fit_result r1;
            if (!gait_fit_update(one, st, NULL) && !gait_fit_solve(one, &r1, NULL) &&
                isfinite(r1.rms_angle_deg)) {
                own_rms += r1.rms_angle_deg;
                n_own++;
            }
        }
        own_rms = n_own ? own_rms / (double)n_own : NAN;
        static gait_fit_walk_result r;
        if (!rc && added) {
            double t0 = gait_test_cpu_s();
            rc = gait_fit_walk_solve(w, &r, &e);
            double ms = 1e3 * (gait_test_cpu_s() - t0);
            GAIT_CHECK(rc == GAIT_OK, "%s: walk solve: %s", rel[f], e.msg);
            static const char *const start[3] = { "combined", "a stride's own", "reduced" };
            printf("walk %s: %zu strides, %zu used, %s, start %s (%d), %.2f deg RMS (start %.2f; the strides' "
                   "own fits %.2f), cost %.1f (start %.1f), %.0f ms CPU; thigh %.3f+-%.3f shank %.3f+-%.3f "
                   "rho %.2f+-%.2f\n", rel[f], r.n_strides, r.n_used, gait_fit_status_name(r.status),
                   r.start <= GAIT_FIT_WALK_START_REDUCED ? start[r.start] : "?", r.start_stride,
                   r.rms_angle_deg, r.rms_angle_deg_init, own_rms, r.cost, r.cost_init, ms, r.theta[0],
                   r.sigma[0], r.theta[1], r.sigma[1], r.theta[3], r.sigma[3]);
            GAIT_CHECK(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER, "%s: walk %s", rel[f],
                       gait_fit_status_name(r.status));
            GAIT_CHECK(r.n_used == added, "%s: %zu of %zu strides used", rel[f], r.n_used, added);
            GAIT_CHECK(r.start != GAIT_FIT_WALK_START_REDUCED &&
                           (r.start != GAIT_FIT_WALK_START_STRIDE ||
                            (r.start_stride >= 0 && (size_t)r.start_stride < added)),
                       "%s: start %d (%d)", rel[f], (int)r.start, r.start_stride);
            GAIT_CHECK(r.rms_angle_deg <= 1.5 * own_rms, "%s: the walk at %.2f deg, its strides' own %.2f",
                       rel[f], r.rms_angle_deg, own_rms);
            for (int i = 0; i < GAIT_FIT_N_SHARED; i++)
                GAIT_CHECK(r.sigma[i] > 0 && isfinite(r.sigma[i]), "%s: shared sigma %d: %g", rel[f], i,
                           r.sigma[i]);
        }
        GAIT_CHECK(added >= 3, "%s: %zu strides for the walk", rel[f], added);
        gait_fit_cleanup(one);
        gait_fit_walk_cleanup(w);
        gait_kin_result_free(kr);
        gait_trial_free(t);
    }
}

int main(void)
{
    gait_test_require_data();
    winter();
    kinect();
    newwalk();
    subject01();
    walks();
    for (int v = 0; v < 2; v++) {
        printf("fit data, %d links%s: %zu strides fitted of %zu (%zu whose simulation failed at every planned "
               "step time), %.0f ms CPU per stride on average, angle RMS mean %.2f worst %.2f deg\n",
               v ? 5 : 7, v ? " (Kinect only)" : "", n_fits[v], n_tried[v], n_sim_failed[v],
               n_fits[v] ? sum_ms[v] / (double)n_fits[v] : 0.0, n_fits[v] ? sum_rms[v] / (double)n_fits[v] : 0.0,
               worst_rms[v]);
        GAIT_CHECK(4 * n_fits[v] >= 3 * n_tried[v], "%d links: only %zu of %zu strides fitted", v ? 5 : 7,
                   n_fits[v], n_tried[v]);
    }
    return gait_test_report();
}
