/* Unit tests of gait/fit.h: parameter recovery on a stride simulated with
 * known parameters (the fitter's own forward model, small noise on the
 * compared samples), on 7 and 5 links and with a prosthesis, bad input,
 * allocation count, features. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "fit_synth.h"
#include "gait/fit.h"
#include "gait/kin.h"
#include "testutil.h"

/* Gaussian by Box-Muller on the deterministic uniform */
static double gauss(unsigned long long *seed)
{
    double u1 = gait_test_rand(seed, 1e-12, 1.0), u2 = gait_test_rand(seed, 0.0, 1.0);
    return sqrt(-2 * log(u1)) * cos(2 * M_PI * u2);
}

/* noise on the samples strictly inside the single-support phases */
static void add_noise(gait_stride *s, double sd_deg, double sd_m, unsigned long long *seed)
{
    double ph[2][2] = { { s->opp_foot_off, s->opp_foot_strike }, { s->foot_off, 1.0 } };
    for (size_t j = 0; j < GAIT_STRIDE_POINTS; j++) {
        double phi = (double)j / (GAIT_STRIDE_POINTS - 1);
        int in = (phi > ph[0][0] + 1e-9 && phi < ph[0][1] - 1e-9) || (phi > ph[1][0] + 1e-9 && phi < ph[1][1] - 1e-9);
        if (!in)
            continue;
        for (int g = 0; g < GAIT_SEG_COUNT; g++)
            s->segment_deg[g][j] += sd_deg * gauss(seed);
    }
    double T = s->st.stride_time_s;
    for (size_t i = 0; i < s->n_raw; i++) {
        double phi = (double)i * s->raw_dt_s / T;
        int in = (phi > ph[0][0] + 0.01 && phi < ph[0][1]) || (phi > ph[1][0] + 0.01 && phi < ph[1][1]);
        if (!in)
            continue;
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            for (int c = 0; c < 2; c++)
                s->raw_xy[i][j][c] += sd_m * gauss(seed);
    }
}

/* A stride simulated on the body `truth_body` at theta `truth` (one
 * ballistic arc per step, as test_recovery), with noise, fitted on the body
 * `fit_body` (NULL: the default, 7 links without a prosthesis); *ms
 * (may be NULL) the fit's CPU time. */
/* options.stance_knee_held of fit_body_case's fits (and their truth) */
static int case_knee_held;

static void fit_body_case(const gait_fit_body *truth_body, const gait_fit_body *fit_body,
                          const double *truth, unsigned long long seed, gait_fit_result *res, double *ms)
{
    gait_error err;
    gait_fit *f = NULL;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = 0;
    o.stance_knee_held = case_knee_held;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    static gait_stride base, obs;
    fit_synth_stride(&base);
    assert_int_equal(gait_fit_set_body(f, truth_body, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &base, &err), GAIT_OK);
    assert_int_equal(gait_fit_predict(f, truth, &obs, &err), GAIT_OK);
    add_noise(&obs, 0.3, 0.003, &seed);
    assert_int_equal(gait_fit_set_body(f, fit_body, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, res, &err), GAIT_ESTATE); /* the body unloads */
    assert_int_equal(gait_fit_update(f, &obs, &err), GAIT_OK);
    double t0 = gait_test_thread_cpu_s();
    assert_int_equal(gait_fit_solve(f, res, &err), GAIT_OK);
    if (ms)
        *ms = 1e3 * (gait_test_thread_cpu_s() - t0);
    gait_fit_cleanup(f);
}

static void test_recovery(void **state)
{
    (void)state;
    /* One ballistic arc per step (the paper's reference): with interior
     * keyframes the keyframe poses are read from the observed curves, and a
     * stride simulated with T_ref != T_obs passes them at other times, so
     * that no parameter vector reproduces it exactly. */
    double truth[GAIT_FIT_N_PARAMS] = { 0 }; /* the poses at their prior, 0 */
    truth[GAIT_FIT_P_THIGH_MASS] = 0.15;
    truth[GAIT_FIT_P_SHANK_MASS] = -0.12;
    truth[GAIT_FIT_P_FOOT_MASS] = 0.05;
    truth[GAIT_FIT_P_TRACK_EFFORT] = 6.5;
    truth[GAIT_FIT_P_STEP_TIME_A] = 0.08;
    truth[GAIT_FIT_P_STEP_TIME_B] = -0.06;
    gait_fit_result res;
    double ms;
    fit_body_case(NULL, NULL, truth, 7, &res, &ms);
    printf("recovery: status %s, %d iterations, %zu simulated steps (%zu failed), %.0f ms CPU\n",
           gait_fit_status_name(res.status), res.iterations, res.n_sims, res.n_sim_failed, ms);
    printf("  residual: %.3f deg RMS angles, %.3f cm RMS paths (initial %.2f deg, %.2f cm), s2 %.3f, %zu rows\n",
           res.rms_angle_deg, res.rms_pos_cm, res.rms_angle_deg_init, res.rms_pos_cm_init, res.s2, res.n_rows);
    int check[6] = { GAIT_FIT_P_THIGH_MASS, GAIT_FIT_P_SHANK_MASS, GAIT_FIT_P_FOOT_MASS,
                     GAIT_FIT_P_TRACK_EFFORT, GAIT_FIT_P_STEP_TIME_A, GAIT_FIT_P_STEP_TIME_B };
    for (int c = 0; c < 6; c++) {
        int i = check[c];
        double e = res.theta[i] - truth[i];
        printf("  %-20s true %8.4f fit %8.4f error %8.4f sigma %8.4f (%.1f sigma)\n", gait_fit_param_name((size_t)i),
               truth[i], res.theta[i], e, res.sigma[i], fabs(e) / res.sigma[i]);
    }
    for (int i = GAIT_FIT_P_POSE_A; i < GAIT_FIT_N_PARAMS; i++)
        printf("  %-20s fit %7.3f deg sigma %6.3f deg\n", gait_fit_param_name((size_t)i),
               res.theta[i] * 180 / M_PI, res.sigma[i] * 180 / M_PI);
    printf("  masses (kg): trunk %.2f thigh %.2f shank %.2f foot %.2f; step times %.3f %.3f s (observed %.3f %.3f)\n",
           res.seg_mass_kg[0], res.seg_mass_kg[1], res.seg_mass_kg[2], res.seg_mass_kg[3], res.step_time_s[0],
           res.step_time_s[1], res.step_time_obs_s[0], res.step_time_obs_s[1]);
    assert_true(res.status == GAIT_FIT_CONVERGED || res.status == GAIT_FIT_MAX_ITER);
    assert_true(res.rms_angle_deg < 1.0);
    for (int c = 0; c < 6; c++) {
        int i = check[c];
        assert_true(isfinite(res.sigma[i]) && res.sigma[i] > 0);
        /* masses and rho within 3 sigma */
        if (c < 4)
            assert_true(fabs(res.theta[i] - truth[i]) < 3 * res.sigma[i] + 1e-3);
    }
    /* The step times: their sigmas (0.1-0.4 %) are optimistic, since the
     * residual at the truth is not white noise only: the 101-point curves of
     * the stride record interpolated between simulated samples leave about
     * 0.4 deg RMS of smooth, correlated representation error. Within 2 %. */
    assert_true(fabs(res.theta[GAIT_FIT_P_STEP_TIME_A] - truth[GAIT_FIT_P_STEP_TIME_A]) < 0.02);
    assert_true(fabs(res.theta[GAIT_FIT_P_STEP_TIME_B] - truth[GAIT_FIT_P_STEP_TIME_B]) < 0.02);
    float feat[GAIT_FIT_N_FEATURES];
    assert_int_equal(gait_fit_features(&res, feat, GAIT_FIT_N_FEATURES), GAIT_FIT_N_FEATURES);
    for (size_t i = 0; i < GAIT_FIT_N_FEATURES; i++) {
        assert_non_null(gait_fit_feature_name(i));
        assert_true(isfinite(feat[i]));
        printf("  feature %-20s %8.4f\n", gait_fit_feature_name(i), (double)feat[i]);
    }
    assert_null(gait_fit_feature_name(GAIT_FIT_N_FEATURES));
}

/* cancels at its n-th poll (the polls counted in *arg) */
static int cancel_at;
static int cancel_cb(void *arg)
{
    int *polls = arg;
    return ++*polls >= cancel_at;
}

/* The cancel callback: polled before the first Jacobian and once per
 * iteration; a cancelled fit returns the best iterate so far (never worse
 * than the start), no sigmas, and fewer simulated steps than a full fit. */
static void test_cancel(void **state)
{
    (void)state;
    gait_error err;
    static gait_stride st;
    fit_synth_stride(&st);
    size_t full_sims = 0;
    for (int at = 0; at <= 3; at++) {
        int polls = 0;
        gait_fit_options o;
        gait_fit_options_default(&o);
        if (at) {
            cancel_at = at;
            o.cancelled = cancel_cb;
            o.cancel_arg = &polls;
        }
        gait_fit *f = NULL;
        assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
        assert_int_equal(gait_fit_update(f, &st, &err), GAIT_OK);
        gait_fit_result res;
        assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_OK);
        if (!at) {
            full_sims = res.n_sims;
            assert_true(res.status != GAIT_FIT_CANCELLED);
        } else {
            assert_int_equal(res.status, GAIT_FIT_CANCELLED);
            assert_int_equal(polls, at);
            assert_int_equal(res.iterations, at < 2 ? 0 : at - 2);
            assert_true(res.cost <= res.cost_init);
            assert_true(isnan(res.sigma[GAIT_FIT_P_THIGH_MASS]));
            assert_true(res.n_sims < full_sims);
        }
        gait_fit_cleanup(f);
    }
    assert_string_equal(gait_fit_status_name(GAIT_FIT_CANCELLED), "cancelled");
}

static void test_bad_input(void **state)
{
    (void)state;
    gait_error err;
    gait_fit *f = NULL;
    gait_fit_result res;
    assert_int_equal(gait_fit_setup(NULL, NULL, &err), GAIT_EINVAL);
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.control_hz = -1;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_EINVAL);
    assert_null(f);
    assert_int_equal(gait_fit_setup(&f, NULL, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_ESTATE);
    assert_int_equal(gait_fit_update(f, NULL, &err), GAIT_EINVAL);
    static gait_stride s;
    fit_synth_stride(&s);
    s.segment_deg[GAIT_SEG_SHANK_R][40] = NAN;
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENONFINITE);
    printf("NaN: %s\n", err.msg);
    assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_ESTATE); /* nothing loaded */
    fit_synth_stride(&s);
    s.st.stride_time_s = NAN;
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENONFINITE);
    fit_synth_stride(&s);
    s.st.stride_time_s = 0.3;
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENODATA);
    printf("short: %s\n", err.msg);
    fit_synth_stride(&s);
    s.opp_foot_off = 0.45;
    s.opp_foot_strike = 0.48; /* a single support of 33 ms */
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENODATA);
    printf("short phase: %s\n", err.msg);
    fit_synth_stride(&s);
    s.n_raw = 2;
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENODATA);
    /* a failed update unloads the previous stride */
    fit_synth_stride(&s);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    s.segment_deg[GAIT_SEG_THIGH_R][0] = INFINITY;
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_ENONFINITE);
    assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_ESTATE);
    double theta[GAIT_FIT_N_PARAMS];
    gait_fit_prior(f, theta);
    assert_int_equal(gait_fit_predict(f, theta, &s, &err), GAIT_ESTATE);
    assert_int_equal(gait_fit_features(NULL, NULL, 0), GAIT_EINVAL);
    gait_fit_cleanup(f);
    gait_fit_cleanup(NULL);
}

/* _solve allocates per simulated step only (model, MPC workspace and
 * reference of gait/sim.h; gait_sim_run itself allocates nothing): a bound
 * per simulated step that does not grow with the step's length. */
static void test_alloc(void **state)
{
    (void)state;
    if (!alloc_count_available()) {
        printf("alloc count unavailable (sanitizer owns malloc): skipped\n");
        return;
    }
    gait_error err;
    gait_fit *f = NULL;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.max_iter = 2;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    static gait_stride s;
    fit_synth_stride(&s);
    /* symmetric legs, then a prosthesis (a model per step) */
    gait_fit_body b;
    gait_fit_body_default(&b);
    for (int pass = 0; pass < 2; pass++) {
        if (pass) {
            b.prosthetic_side = GAIT_SIDE_LEFT;
            b.prosthetic_mask = 1u << GAIT_FIT_LINK_SHANK;
            b.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.3, 0.012 };
        }
        assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_OK);
        assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
        gait_fit_result res;
        alloc_count_arm();
        int rc = gait_fit_solve(f, &res, &err);
        long n = alloc_count_disarm();
        assert_int_equal(rc, GAIT_OK);
        printf("alloc%s: %ld allocations over %zu simulated steps (%.1f per step)\n", pass ? " (prosthesis)" : "",
               n, res.n_sims, (double)n / (double)res.n_sims);
        assert_true((double)n / (double)res.n_sims < 40.0);
    }
    gait_fit_cleanup(f);
    /* a walk of two strides: the same bound over its own fits' steps and
     * the joint ones */
    gait_fit_walk *w = NULL;
    assert_int_equal(gait_fit_walk_setup(&w, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_add(w, &s, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_add(w, &s, &err), GAIT_OK);
    static gait_fit_walk_result wr;
    alloc_count_arm();
    int rc = gait_fit_walk_solve(w, &wr, &err);
    long n = alloc_count_disarm();
    assert_int_equal(rc, GAIT_OK);
    size_t sims = wr.n_sims + wr.stride[0].n_sims + wr.stride[1].n_sims;
    printf("alloc (walk of two): %ld allocations over %zu simulated steps (%.1f per step)\n", n, sims,
           (double)n / (double)sims);
    assert_true((double)n / (double)sims < 40.0);
    gait_fit_walk_cleanup(w);
}

static void print_fit(const char *what, const gait_fit_result *r, const double *truth)
{
    printf("%s: %s, %d iterations, %.3f deg %.3f cm RMS, cost %.1f, flags 0x%x\n", what,
           gait_fit_status_name(r->status), r->iterations, r->rms_angle_deg, r->rms_pos_cm, r->cost, r->flags);
    for (int i = 0; i <= GAIT_FIT_P_TRACK_EFFORT; i++)
        printf("  %-20s true %8.4f fit %8.4f sigma %8.4f\n", gait_fit_param_name((size_t)i), truth[i], r->theta[i],
               r->sigma[i]);
    printf("  masses (kg): trunk %.2f thigh %.2f shank %.2f foot %.2f\n", r->seg_mass_kg[0], r->seg_mass_kg[1],
           r->seg_mass_kg[2], r->seg_mass_kg[3]);
}

/* An amputee's walk (the second paper: per-side segment parameters): a
 * right below-knee prosthesis, shank 1.2 kg and foot 0.6 kg against the
 * table's 3.3 and 1.0 kg for 70 kg. Fitted as a symmetric body, the fit
 * cannot explain the light leg: its masses go to the bounds and the cost is
 * several times higher. Fitted with the prosthesis declared, the
 * biological masses come back within 0.08 in log (8 %), not within 3 sigma:
 * even without noise the fitter's own prediction is not reproduced exactly
 * (cost 42 at the truth: the end poses read from the 101-point curves, the
 * MPC's tracking error), more so than with symmetric legs (13). */
/* The amputee of test_prosthesis and test_knee_held: a right below-knee
 * prosthesis and the true parameters of the walk simulated with it. */
static void prosthesis_case(gait_fit_body *amp, double *truth)
{
    gait_fit_body_default(amp);
    amp->prosthetic_side = GAIT_SIDE_RIGHT;
    amp->prosthetic_mask = (1u << GAIT_FIT_LINK_SHANK) | (1u << GAIT_FIT_LINK_FOOT);
    amp->prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.30, 0.012 };
    amp->prosthetic[GAIT_FIT_LINK_FOOT] = (gait_fit_prosthetic_segment){ 0.6, 0.40, 0.002 };
    memset(truth, 0, GAIT_FIT_N_PARAMS * sizeof *truth);
    truth[GAIT_FIT_P_THIGH_MASS] = 0.12;
    truth[GAIT_FIT_P_SHANK_MASS] = -0.10;
    truth[GAIT_FIT_P_FOOT_MASS] = 0.05;
    truth[GAIT_FIT_P_TRACK_EFFORT] = 6.5;
    /* with one arc per step a light swing foot makes some planned step
     * times diverge (-0.04 for step B does; the default's keyframes do not) */
    truth[GAIT_FIT_P_STEP_TIME_A] = 0.05;
    truth[GAIT_FIT_P_STEP_TIME_B] = 0.04;
}

static void test_prosthesis(void **state)
{
    (void)state;
    gait_fit_body amp, sym;
    double truth[GAIT_FIT_N_PARAMS];
    prosthesis_case(&amp, truth);
    gait_fit_body_default(&sym);
    gait_fit_result with, without;
    fit_body_case(&amp, &amp, truth, 11, &with, NULL);
    fit_body_case(&amp, &sym, truth, 11, &without, NULL);
    print_fit("prosthesis declared", &with, truth);
    print_fit("prosthesis not declared", &without, truth);
    assert_true(with.flags & GAIT_FIT_FLAG_PROSTHESIS);
    assert_false(without.flags & GAIT_FIT_FLAG_PROSTHESIS);
    assert_true(with.status == GAIT_FIT_CONVERGED || with.status == GAIT_FIT_MAX_ITER);
    assert_true(with.rms_angle_deg < 1.0);
    for (int i = GAIT_FIT_P_THIGH_MASS; i <= GAIT_FIT_P_FOOT_MASS; i++) {
        assert_true(fabs(with.theta[i] - truth[i]) < 0.08);
        assert_true(fabs(without.theta[i] - truth[i]) > 3 * fabs(with.theta[i] - truth[i]));
    }
    assert_true(fabs(with.theta[GAIT_FIT_P_TRACK_EFFORT] - truth[GAIT_FIT_P_TRACK_EFFORT]) <
                3 * with.sigma[GAIT_FIT_P_TRACK_EFFORT]);
    assert_true(without.cost > 4 * with.cost);
    /* the trunk takes the rest: 70 kg less both legs, the right one prosthetic below the knee */
    double legs = 2 * with.seg_mass_kg[1] + with.seg_mass_kg[2] + with.seg_mass_kg[3] + 1.2 + 0.6;
    assert_true(fabs(with.seg_mass_kg[0] + legs - 70.0) < 1e-9);
}

/* The stance knee held in the reference (options.stance_knee_held): not 0
 * or 1 is refused; the prosthesis case of test_prosthesis, simulated and
 * fitted with it, converges to its noise, and its mass scales are printed
 * beside the truth: they come back worse than with the paper's reduction
 * (fit.h says why; the reason it is not the default). */
static void test_knee_held(void **state)
{
    (void)state;
    gait_fit_options o;
    gait_fit_options_default(&o);
    assert_int_equal(o.stance_knee_held, 0);
    o.stance_knee_held = 2;
    gait_fit *f = NULL;
    gait_error err;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_EINVAL);
    assert_null(f);
    printf("stance_knee_held 2: %s\n", err.msg);
    gait_fit_body amp;
    double truth[GAIT_FIT_N_PARAMS];
    prosthesis_case(&amp, truth);
    gait_fit_result r;
    case_knee_held = 1;
    fit_body_case(&amp, &amp, truth, 11, &r, NULL);
    case_knee_held = 0;
    print_fit("prosthesis declared, stance knee held", &r, truth);
    assert_true(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER);
    assert_true(r.rms_angle_deg < 1.0);
    assert_false(r.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    for (int i = GAIT_FIT_P_THIGH_MASS; i <= GAIT_FIT_P_TRACK_EFFORT; i++)
        assert_true(isfinite(r.theta[i]) && r.sigma[i] > 0);
}

/* The 5-link model (the first paper's, no feet): the foot mass is not a
 * parameter (its sigma NaN, its feature NaN), the foot angles are not
 * compared, and the other masses come back within 3 sigma (with a
 * prosthesis within 0.08 in log, as test_prosthesis). */
static void test_five_link(void **state)
{
    (void)state;
    gait_fit_body five;
    gait_fit_body_default(&five);
    five.variant = 5;
    double truth[GAIT_FIT_N_PARAMS] = { 0 };
    truth[GAIT_FIT_P_THIGH_MASS] = 0.15;
    truth[GAIT_FIT_P_SHANK_MASS] = -0.12;
    truth[GAIT_FIT_P_TRACK_EFFORT] = 6.5;
    truth[GAIT_FIT_P_STEP_TIME_A] = 0.06;
    truth[GAIT_FIT_P_STEP_TIME_B] = -0.05;
    gait_fit_result r;
    fit_body_case(&five, &five, truth, 11, &r, NULL);
    print_fit("5 links", &r, truth);
    assert_true(r.flags & GAIT_FIT_FLAG_5_LINK);
    assert_true(r.status == GAIT_FIT_CONVERGED || r.status == GAIT_FIT_MAX_ITER);
    assert_true(r.rms_angle_deg < 1.0);
    assert_false(r.fitted[GAIT_FIT_P_FOOT_MASS]);
    assert_true(isnan(r.sigma[GAIT_FIT_P_FOOT_MASS]));
    assert_true(isnan(r.seg_mass_kg[3]));
    assert_true(isnan(r.rms_by_angle_deg[5]) && isnan(r.rms_by_angle_deg[6]));
    for (int i = GAIT_FIT_P_THIGH_MASS; i <= GAIT_FIT_P_TRACK_EFFORT; i++)
        if (i != GAIT_FIT_P_FOOT_MASS)
            assert_true(fabs(r.theta[i] - truth[i]) < 3 * r.sigma[i] + 1e-3);
    float feat[GAIT_FIT_N_FEATURES];
    assert_int_equal(gait_fit_features(&r, feat, GAIT_FIT_N_FEATURES), GAIT_FIT_N_FEATURES);
    assert_true(isnan(feat[2]) && isfinite(feat[0]) && isfinite(feat[1]) && isfinite(feat[3]));
    /* a 5-link prosthesis: shank and foot lumped, the foot's mass at the ankle */
    five.prosthetic_side = GAIT_SIDE_LEFT;
    five.prosthetic_mask = (1u << GAIT_FIT_LINK_SHANK) | (1u << GAIT_FIT_LINK_FOOT);
    five.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.30, 0.012 };
    five.prosthetic[GAIT_FIT_LINK_FOOT] = (gait_fit_prosthetic_segment){ 0.6, 0.40, 0.002 };
    fit_body_case(&five, &five, truth, 11, &r, NULL);
    print_fit("5 links, prosthesis", &r, truth);
    assert_true(r.flags & GAIT_FIT_FLAG_PROSTHESIS);
    assert_true(r.rms_angle_deg < 1.0);
    assert_true(fabs(r.theta[GAIT_FIT_P_THIGH_MASS] - truth[GAIT_FIT_P_THIGH_MASS]) < 0.08);
    assert_true(fabs(r.theta[GAIT_FIT_P_SHANK_MASS] - truth[GAIT_FIT_P_SHANK_MASS]) < 0.08);
    assert_true(fabs(r.seg_mass_kg[0] + 2 * r.seg_mass_kg[1] + r.seg_mass_kg[2] + 1.8 - 70.0) < 1e-9);
}

/* A body the fit cannot use is refused, naming the field, and the body in
 * force stays (the next fit is the default body's). */
static void test_bad_body(void **state)
{
    (void)state;
    gait_error err;
    gait_fit *f = NULL;
    assert_int_equal(gait_fit_setup(&f, NULL, &err), GAIT_OK);
    gait_fit_body b;
    gait_fit_body_default(&b);
    b.variant = 9;
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    printf("variant: %s\n", err.msg);
    gait_fit_body_default(&b);
    b.mass_kg = 5;
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    gait_fit_body_default(&b);
    b.prosthetic_mask = 1u << GAIT_FIT_LINK_SHANK;
    b.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.3, 0.01 };
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL); /* no side */
    printf("no side: %s\n", err.msg);
    b.prosthetic_side = GAIT_SIDE_LEFT;
    b.prosthetic[GAIT_FIT_LINK_SHANK].mass_kg = NAN;
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    printf("NaN mass: %s\n", err.msg);
    b.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 1.5, 0.01 };
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    b.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.3, -1 };
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    b.prosthetic[GAIT_FIT_LINK_SHANK] = (gait_fit_prosthetic_segment){ 1.2, 0.3, 0.01 };
    b.prosthetic_mask = 0x8;
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    gait_fit_body_default(&b);
    b.variant = 5;
    b.prosthetic_side = GAIT_SIDE_LEFT;
    b.prosthetic_mask = 1u << GAIT_FIT_LINK_FOOT;
    b.prosthetic[GAIT_FIT_LINK_FOOT] = (gait_fit_prosthetic_segment){ 0.6, 0.4, 0.002 };
    assert_int_equal(gait_fit_set_body(f, &b, &err), GAIT_EINVAL);
    printf("5-link foot: %s\n", err.msg);
    assert_int_equal(gait_fit_set_body(NULL, &b, &err), GAIT_EINVAL);
    /* still the default body: a 7-link fit without a prosthesis */
    static gait_stride s;
    fit_synth_stride(&s);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result res;
    assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_OK);
    assert_false(res.flags & (GAIT_FIT_FLAG_PROSTHESIS | GAIT_FIT_FLAG_5_LINK));
    assert_int_equal(gait_fit_set_body(f, NULL, &err), GAIT_OK);
    gait_fit_cleanup(f);
}

/* The fine control rate: a stride whose steps diverge at every planned
 * step time at control_hz (here an MPC at 10 Hz on the synthetic stride:
 * each torque held 0.1 s) is simulated at fine_control x control_hz and
 * compared at the samples of control_hz. Its simulation is then the one of
 * a fit set up at the fine rate itself (the same curves to rounding: an
 * independent path through the sample indexing), and with fine_control 1
 * the stride fails as it did. */
static void test_fine_control(void **state)
{
    (void)state;
    gait_error err;
    gait_fit_options o;
    gait_fit_options_default(&o);
    assert_int_equal(o.fine_control, 5);
    gait_fit *f = NULL;
    o.fine_control = 0;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_EINVAL);
    o.fine_control = 11;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_EINVAL);
    assert_null(f);
    static gait_stride s, pa, pb;
    fit_synth_stride(&s);
    o.control_hz = 10;
    o.fine_control = 1;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result coarse, fine, plain;
    assert_int_equal(gait_fit_solve(f, &coarse, &err), GAIT_OK);
    gait_fit_cleanup(f);
    printf("10 Hz: %s, %zu of %zu simulated steps failed, control %g Hz\n", gait_fit_status_name(coarse.status),
           coarse.n_sim_failed, coarse.n_sims, coarse.control_hz);
    assert_int_equal(coarse.status, GAIT_FIT_SIM_FAILED);
    assert_false(coarse.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    o.fine_control = 5;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &fine, &err), GAIT_OK);
    printf("10 Hz, fine 5: %s, %d iterations, control %g Hz, %.2f deg, %.2f cm\n", gait_fit_status_name(fine.status),
           fine.iterations, fine.control_hz, fine.rms_angle_deg, fine.rms_pos_cm);
    assert_true(fine.status == GAIT_FIT_CONVERGED || fine.status == GAIT_FIT_MAX_ITER);
    assert_true(fine.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    assert_true(fine.control_hz == 50.0);
    assert_true(fine.rms_angle_deg < 5.0);
    assert_int_equal(gait_fit_predict(f, fine.theta, &pa, &err), GAIT_OK);
    gait_fit_cleanup(f);
    /* the same parameters simulated by a fit at 50 Hz */
    o.control_hz = 50;
    o.fine_control = 1;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    assert_int_equal(gait_fit_predict(f, fine.theta, &pb, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &plain, &err), GAIT_OK);
    gait_fit_cleanup(f);
    assert_false(plain.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    assert_true(plain.control_hz == 50.0);
    /* compared where the 10 Hz fit simulates: up to the last whole 0.1 s
     * of each single support */
    double T = s.st.stride_time_s, ph[2][2] = { { s.opp_foot_off, s.opp_foot_strike }, { s.foot_off, 1.0 } };
    double worst = 0;
    size_t n = 0;
    for (int k = 0; k < 2; k++) {
        double D = (ph[k][1] - ph[k][0]) * T, tmax = floor(D * 10 + 1e-9) / 10;
        for (size_t j = 0; j < GAIT_STRIDE_POINTS; j++) {
            double t = ((double)j / (GAIT_STRIDE_POINTS - 1) - ph[k][0]) * T;
            if (t < 0 || t > tmax || t >= D - 1e-9)
                continue;
            for (int q = 0; q < GAIT_SEG_COUNT; q++) {
                double d = fabs(pa.segment_deg[q][j] - pb.segment_deg[q][j]);
                if (isfinite(d) && d > worst)
                    worst = d;
                n += isfinite(d);
            }
        }
    }
    printf("predicted curves at 10 Hz x 5 and at 50 Hz: %zu values, max difference %.3g deg\n", n, worst);
    assert_true(n > 100);
    assert_true(worst < 1e-9);

    /* a factor the plant's steps do not divide is lowered: 10 Hz x 7 with
     * the plant at 500 Hz runs at 50 Hz (10 plant steps a period), not 70 */
    o.control_hz = 10;
    o.fine_control = 7;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result r7;
    assert_int_equal(gait_fit_solve(f, &r7, &err), GAIT_OK);
    printf("10 Hz, fine 7: %s at %g Hz\n", gait_fit_status_name(r7.status), r7.control_hz);
    assert_true(r7.control_hz == 50.0 && (r7.flags & GAIT_FIT_FLAG_FINE_CONTROL));

    /* the cancel poll before the fine scan: the prior, no residuals, the
     * coarse scan's simulations only */
    cancel_at = 1;
    int polls = 0;
    o.fine_control = 5;
    o.cancelled = cancel_cb;
    o.cancel_arg = &polls;
    gait_fit_cleanup(f);
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result rc;
    assert_int_equal(gait_fit_solve(f, &rc, &err), GAIT_OK);
    printf("cancelled before the fine scan: %s, %zu simulated steps, poll %d\n", gait_fit_status_name(rc.status),
           rc.n_sims, polls);
    assert_int_equal(rc.status, GAIT_FIT_CANCELLED);
    assert_int_equal(polls, 1);
    assert_int_equal(rc.n_sims, coarse.n_sims);
    assert_true(isnan(rc.rms_angle_deg) && rc.control_hz == 10.0);
    assert_false(rc.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    gait_fit_cleanup(f);

    /* a stride no rate simulates (a prosthetic thigh of 60 kg leaves the
     * trunk less than a quarter of the body): failed, the flag unset, the
     * stride's own rate */
    o.cancelled = NULL;
    o.control_hz = 50;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    gait_fit_body heavy;
    gait_fit_body_default(&heavy);
    heavy.mass_kg = 70;
    heavy.prosthetic_side = GAIT_SIDE_RIGHT;
    heavy.prosthetic_mask = 1u << GAIT_FIT_LINK_THIGH;
    heavy.prosthetic[GAIT_FIT_LINK_THIGH] = (gait_fit_prosthetic_segment){ 60.0, 0.4, 0.5 };
    assert_int_equal(gait_fit_set_body(f, &heavy, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result rf;
    assert_int_equal(gait_fit_solve(f, &rf, &err), GAIT_OK);
    printf("no rate simulates it: %s, %zu of %zu failed, control %g Hz, flags 0x%x\n", gait_fit_status_name(rf.status),
           rf.n_sim_failed, rf.n_sims, rf.control_hz, rf.flags);
    assert_int_equal(rf.status, GAIT_FIT_SIM_FAILED);
    assert_true(rf.n_sims == rf.n_sim_failed && rf.n_sims > coarse.n_sims);
    assert_false(rf.flags & GAIT_FIT_FLAG_FINE_CONTROL);
    assert_true(rf.control_hz == 50.0);
    gait_fit_cleanup(f);
}

/* A treadmill stride: the same walk with the whole body carried backwards
 * at the belt's speed fits as the walk over ground (its paths compared in
 * the belt's frame: the same parameters and residuals to rounding); its
 * prediction is the ground walk's carried back; with the belt's speed
 * unknown the paths are dropped. */
static void test_treadmill(void **state)
{
    (void)state;
    gait_error err;
    static gait_stride ground, belt, pg, pb;
    fit_synth_stride(&ground);
    belt = ground;
    const double v = 1.1;
    for (size_t i = 0; i < belt.n_raw; i++)
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            belt.raw_xy[i][j][0] -= v * (double)i * belt.raw_dt_s;
    belt.quality.flags |= GAIT_STRIDE_TREADMILL;
    belt.st.belt_speed_m_s = v;
    gait_fit *f = NULL;
    assert_int_equal(gait_fit_setup(&f, NULL, &err), GAIT_OK);
    gait_fit_result rg, rb, rn;
    assert_int_equal(gait_fit_update(f, &ground, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &rg, &err), GAIT_OK);
    assert_int_equal(gait_fit_predict(f, rg.theta, &pg, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &belt, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &rb, &err), GAIT_OK);
    assert_int_equal(gait_fit_predict(f, rg.theta, &pb, &err), GAIT_OK);
    printf("ground: %.4f deg, %.4f cm, %zu rows; treadmill: %.4f deg, %.4f cm, %zu rows, flags 0x%x\n",
           rg.rms_angle_deg, rg.rms_pos_cm, rg.n_rows, rb.rms_angle_deg, rb.rms_pos_cm, rb.n_rows, rb.flags);
    assert_false(rg.flags & GAIT_FIT_FLAG_TREADMILL);
    assert_true(rb.flags & GAIT_FIT_FLAG_TREADMILL);
    assert_int_equal(rb.n_rows, rg.n_rows);
    assert_true(fabs(rb.rms_pos_cm - rg.rms_pos_cm) < 1e-6);
    assert_true(fabs(rb.rms_angle_deg - rg.rms_angle_deg) < 1e-6);
    for (size_t i = 0; i < GAIT_FIT_N_PARAMS; i++)
        assert_true(fabs(rb.theta[i] - rg.theta[i]) < 1e-6);
    /* predicted paths: the ground walk's, carried back by the belt (the
     * samples the fit writes differ from the stride's own) */
    double worst = 0;
    size_t moved = 0;
    for (size_t i = 0; i < belt.n_raw; i++)
        for (int j = 0; j < GAIT_JOINT_COUNT; j++) {
            double t = (double)i * belt.raw_dt_s;
            double d = fabs(pb.raw_xy[i][j][0] - (pg.raw_xy[i][j][0] - v * t));
            double dy = fabs(pb.raw_xy[i][j][1] - pg.raw_xy[i][j][1]);
            if (!isfinite(d))
                continue;
            moved += pg.raw_xy[i][j][0] != ground.raw_xy[i][j][0];
            if (d + dy > worst)
                worst = d + dy;
        }
    printf("predicted paths: %zu simulated, max difference %.3g m\n", moved, worst);
    assert_true(moved > 100);
    assert_true(worst < 1e-9);
    /* as the kinematics leave a treadmill whose belt they could not
     * measure: the speed NaN, the flag unset */
    belt.st.belt_speed_m_s = NAN;
    belt.quality.flags &= ~(unsigned)GAIT_STRIDE_TREADMILL;
    assert_int_equal(gait_fit_update(f, &belt, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &rn, &err), GAIT_OK);
    printf("belt speed unknown: %zu rows (angles only), %s, %.4f deg\n", rn.n_rows,
           gait_fit_status_name(rn.status), rn.rms_angle_deg);
    assert_true(rn.flags & GAIT_FIT_FLAG_TREADMILL);
    assert_true(rn.n_rows < rg.n_rows);
    assert_true(isnan(rn.rms_pos_cm));
    /* its predicted paths are not placed: both coordinates NaN where the
     * ground walk's were simulated */
    assert_int_equal(gait_fit_predict(f, rn.theta, &pb, &err), GAIT_OK);
    size_t unplaced = 0, placed = 0;
    for (size_t i = 0; i < belt.n_raw; i++)
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            if (pg.raw_xy[i][j][0] != ground.raw_xy[i][j][0]) {
                unplaced += isnan(pb.raw_xy[i][j][0]) && isnan(pb.raw_xy[i][j][1]);
                placed++;
            }
    assert_true(placed > 100 && unplaced == placed);
    /* a belt speed beyond any treadmill (a measurement gone wrong): unknown */
    belt.st.belt_speed_m_s = 50.0;
    belt.quality.flags |= GAIT_STRIDE_TREADMILL;
    assert_int_equal(gait_fit_update(f, &belt, &err), GAIT_OK);
    assert_int_equal(gait_fit_solve(f, &rn, &err), GAIT_OK);
    assert_true(isnan(rn.rms_pos_cm) && rn.n_rows < rg.n_rows);
    gait_fit_cleanup(f);
}

/* Strides simulated on one body (the shared truth) with their own step
 * times and noise, as fit_body_case's, into obs[0..n). */
static void walk_strides(const double *shared, const double (*times)[2], size_t n, gait_stride *obs)
{
    gait_error err;
    gait_fit *f = NULL;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = 0;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    static gait_stride base;
    fit_synth_stride(&base);
    assert_int_equal(gait_fit_update(f, &base, &err), GAIT_OK);
    unsigned long long seed = 21;
    for (size_t k = 0; k < n; k++) {
        double th[GAIT_FIT_N_PARAMS] = { 0 };
        memcpy(th, shared, GAIT_FIT_N_SHARED * sizeof *th);
        th[GAIT_FIT_P_STEP_TIME_A] = times[k][0];
        th[GAIT_FIT_P_STEP_TIME_B] = times[k][1];
        assert_int_equal(gait_fit_predict(f, th, &obs[k], &err), GAIT_OK);
        add_noise(&obs[k], 0.3, 0.003, &seed);
    }
    gait_fit_cleanup(f);
}

/* A walk of one stride is that stride's fit: the joint problem is the
 * same (its shared priors once), started at the stride's solution. */
static void test_walk_one(void **state)
{
    (void)state;
    static const double shared[GAIT_FIT_N_SHARED] = { 0.15, -0.12, 0.05, 6.5 };
    static const double times[1][2] = { { 0.08, -0.06 } };
    static gait_stride obs[1];
    walk_strides(shared, times, 1, obs);
    gait_error err;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = 0;
    gait_fit *f = NULL;
    gait_fit_walk *w = NULL;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_setup(&w, &o, &err), GAIT_OK);
    assert_int_equal(gait_fit_update(f, &obs[0], &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_add(w, &obs[0], &err), GAIT_OK);
    gait_fit_result one;
    static gait_fit_walk_result wr;
    assert_int_equal(gait_fit_solve(f, &one, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_solve(w, &wr, &err), GAIT_OK);
    printf("walk of one: %s, %d joint iterations, cost %.4f (stride's own fit %.4f), %zu joint simulated steps\n",
           gait_fit_status_name(wr.status), wr.iterations, wr.cost, one.cost, wr.n_sims);
    assert_int_equal(wr.n_strides, 1);
    assert_int_equal(wr.n_used, 1);
    assert_true(wr.status == GAIT_FIT_CONVERGED);
    assert_true(wr.cost <= one.cost * (1 + 1e-9));
    assert_true(fabs(wr.cost - one.cost) < 1e-3 * one.cost);
    for (size_t i = 0; i < GAIT_FIT_N_PARAMS; i++) {
        if (!one.fitted[i])
            continue;
        double d = wr.stride[0].theta[i] - one.theta[i];
        printf("  %-20s own %9.5f walk %9.5f sigma own %8.5f walk %8.5f\n", gait_fit_param_name(i),
               one.theta[i], wr.stride[0].theta[i], one.sigma[i], wr.stride[0].sigma[i]);
        /* the stride's own fit stops at a relative decrease of 1e-3: the
         * walk's iteration goes on a little (up to 0.14 sigma here) */
        assert_true(fabs(d) < 0.2 * one.sigma[i]);
        assert_true(fabs(wr.stride[0].sigma[i] / one.sigma[i] - 1) < 0.02);
        if (i < GAIT_FIT_N_SHARED) {
            assert_true(wr.theta[i] == wr.stride[0].theta[i]);
            assert_true(wr.sigma[i] == wr.stride[0].sigma[i]);
            /* the start: the stride's own estimate and sigma */
            assert_true(fabs(wr.theta_separate[i] - one.theta[i]) < 1e-12);
            assert_true(fabs(wr.sigma_separate[i] / one.sigma[i] - 1) < 1e-9);
        }
    }
    gait_fit_cleanup(f);
    gait_fit_walk_cleanup(w);
}

/* Four strides of one body, each its own step times: the shared
 * parameters come back within the forward model's bias, with sigmas below
 * every stride's own; the step times of each stride within 2 % (as
 * test_recovery); the joint cost below its start's. */
static void test_walk_recovery(void **state)
{
    (void)state;
    static const double shared[GAIT_FIT_N_SHARED] = { 0.15, -0.12, 0.05, 6.5 };
    static const double times[4][2] = { { 0.08, -0.06 }, { 0.03, 0.05 }, { -0.05, 0.02 }, { 0.06, 0.0 } };
    static gait_stride obs[4];
    walk_strides(shared, times, 4, obs);
    gait_error err;
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = 0;
    gait_fit_walk *w = NULL;
    assert_int_equal(gait_fit_walk_setup(&w, &o, &err), GAIT_OK);
    for (int k = 0; k < 4; k++)
        assert_int_equal(gait_fit_walk_add(w, &obs[k], &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_n(w), 4);
    static gait_fit_walk_result wr;
    double t0 = gait_test_thread_cpu_s();
    assert_int_equal(gait_fit_walk_solve(w, &wr, &err), GAIT_OK);
    double ms = 1e3 * (gait_test_thread_cpu_s() - t0);
    printf("walk of four: %s, %d joint iterations, %zu params, %zu rows, %.3f deg %.3f cm RMS "
           "(start %.3f deg), cost %.1f (start %.1f), %zu joint simulated steps, %.0f ms CPU in all\n",
           gait_fit_status_name(wr.status), wr.iterations, wr.n_params, wr.n_rows, wr.rms_angle_deg,
           wr.rms_pos_cm, wr.rms_angle_deg_init, wr.cost, wr.cost_init, wr.n_sims, ms);
    assert_int_equal(wr.n_used, 4);
    assert_true(wr.status == GAIT_FIT_CONVERGED || wr.status == GAIT_FIT_MAX_ITER);
    assert_true(wr.rms_angle_deg < 1.0);
    assert_true(wr.cost <= wr.cost_init);
    for (size_t i = 0; i < GAIT_FIT_N_SHARED; i++) {
        double smin = INFINITY;
        for (int k = 0; k < 4; k++)
            smin = fmin(smin, wr.stride[k].sigma[i]);
        printf("  %-20s true %8.4f walk %8.4f sigma %7.4f; separate %8.4f sigma %7.4f\n",
               gait_fit_param_name(i), shared[i], wr.theta[i], wr.sigma[i], wr.theta_separate[i],
               wr.sigma_separate[i]);
        assert_true(isfinite(wr.sigma[i]) && wr.sigma[i] > 0);
        /* Not within 3 sigma: with four strides the sigmas (0.006-0.008 on
         * the log masses, the residuals' serial correlation included) fall below the bias of the forward model on its
         * own prediction (the 101-point curves interpolated between
         * simulated samples, the MPC's tracking: test_recovery), which the
         * strides share: each stride's own fit puts the foot 0.02 high too.
         * Within 0.05 in log (5 %) and 0.15 decades. */
        assert_true(fabs(wr.theta[i] - shared[i]) < (i == GAIT_FIT_P_TRACK_EFFORT ? 0.15 : 0.05));
        for (int k = 0; k < 4; k++)
            assert_true(wr.stride[k].theta[i] == wr.theta[i]);
    }
    /* each stride's own fit, for the sigmas to compare */
    gait_fit *f = NULL;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    for (int k = 0; k < 4; k++) {
        gait_fit_result one;
        assert_int_equal(gait_fit_update(f, &obs[k], &err), GAIT_OK);
        assert_int_equal(gait_fit_solve(f, &one, &err), GAIT_OK);
        printf("  stride %d own fit: cost %.1f, masses %7.4f %7.4f %7.4f rho %6.3f (sigma %6.4f %6.4f %6.4f %6.3f)\n",
               k, one.cost, one.theta[0], one.theta[1], one.theta[2], one.theta[3], one.sigma[0], one.sigma[1],
               one.sigma[2], one.sigma[3]);
        for (size_t i = 0; i < GAIT_FIT_N_SHARED; i++)
            assert_true(wr.sigma[i] < one.sigma[i]);
        for (int s = 0; s < 2; s++) {
            size_t ip = GAIT_FIT_P_STEP_TIME_A + (size_t)s;
            printf("  stride %d %-16s true %7.4f walk %7.4f own %7.4f\n", k, gait_fit_param_name(ip),
                   times[k][s], wr.stride[k].theta[ip], one.theta[ip]);
            assert_true(fabs(wr.stride[k].theta[ip] - times[k][s]) < 0.02);
        }
    }
    gait_fit_cleanup(f);
    gait_fit_walk_cleanup(w);
}

/* Bad use: NULLs, a full walk, a stride that does not load (nothing
 * added), a solve before an add, a bad body (the walk unchanged). */
static void test_walk_bad(void **state)
{
    (void)state;
    gait_error err;
    gait_fit_walk *w = NULL;
    gait_fit_walk_result wr;
    assert_int_equal(gait_fit_walk_setup(NULL, NULL, &err), GAIT_EINVAL);
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.control_hz = 5; /* out of range */
    assert_int_equal(gait_fit_walk_setup(&w, &o, &err), GAIT_EINVAL);
    assert_null(w);
    assert_int_equal(gait_fit_walk_setup(&w, NULL, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_solve(w, &wr, &err), GAIT_ESTATE);
    assert_int_equal(gait_fit_walk_add(w, NULL, &err), GAIT_EINVAL);
    static gait_stride s, bad;
    fit_synth_stride(&s);
    bad = s;
    bad.segment_deg[GAIT_SEG_THIGH_R][40] = NAN;
    assert_int_equal(gait_fit_walk_add(w, &bad, &err), GAIT_ENONFINITE);
    assert_int_equal(gait_fit_walk_n(w), 0);
    for (int k = 0; k < GAIT_FIT_WALK_MAX; k++)
        assert_int_equal(gait_fit_walk_add(w, &s, &err), GAIT_OK);
    assert_int_equal(gait_fit_walk_add(w, &s, &err), GAIT_ERANGE);
    assert_non_null(strstr(err.msg, "8 strides"));
    gait_fit_body b;
    gait_fit_body_default(&b);
    b.variant = 6;
    assert_int_equal(gait_fit_walk_set_body(w, &b, &err), GAIT_EINVAL);
    assert_int_equal(gait_fit_walk_n(w), GAIT_FIT_WALK_MAX);
    gait_fit_walk_reset(w);
    assert_int_equal(gait_fit_walk_n(w), 0);
    assert_int_equal(gait_fit_walk_set_body(NULL, &b, &err), GAIT_EINVAL);
    assert_int_equal(gait_fit_walk_n(NULL), 0);
    gait_fit_walk_reset(NULL);
    gait_fit_walk_cleanup(w);
    gait_fit_walk_cleanup(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cancel),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_alloc),
        cmocka_unit_test(test_recovery),
        cmocka_unit_test(test_prosthesis),
        cmocka_unit_test(test_knee_held),
        cmocka_unit_test(test_five_link),
        cmocka_unit_test(test_bad_body),
        cmocka_unit_test(test_fine_control),
        cmocka_unit_test(test_treadmill),
        cmocka_unit_test(test_walk_one),
        cmocka_unit_test(test_walk_recovery),
        cmocka_unit_test(test_walk_bad),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
