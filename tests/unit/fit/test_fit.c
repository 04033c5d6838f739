/* Unit tests of gait/fit.h: parameter recovery on a stride simulated with
 * known parameters (the fitter's own forward model, small noise on the
 * compared samples), bad input, allocation count, features. */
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

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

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

static void test_recovery(void **state)
{
    (void)state;
    gait_error err;
    gait_fit *f = NULL;
    /* One ballistic arc per step (the paper's reference): with interior
     * keyframes the keyframe poses are read from the observed curves, and a
     * stride simulated with T_ref != T_obs passes them at other times, so
     * that no parameter vector reproduces it exactly. */
    gait_fit_options o;
    gait_fit_options_default(&o);
    o.mid_keyframe = 0;
    assert_int_equal(gait_fit_setup(&f, &o, &err), GAIT_OK);
    static gait_stride base, obs;
    fit_synth_stride(&base);
    assert_int_equal(gait_fit_update(f, &base, &err), GAIT_OK);
    double truth[GAIT_FIT_N_PARAMS];
    gait_fit_prior(f, truth);
    truth[GAIT_FIT_P_THIGH_MASS] = 0.15;
    truth[GAIT_FIT_P_SHANK_MASS] = -0.12;
    truth[GAIT_FIT_P_FOOT_MASS] = 0.05;
    truth[GAIT_FIT_P_TRACK_EFFORT] = 6.5;
    truth[GAIT_FIT_P_STEP_TIME_A] = 0.08;
    truth[GAIT_FIT_P_STEP_TIME_B] = -0.06;
    int rc = gait_fit_predict(f, truth, &obs, &err);
    if (rc)
        printf("predict: %s\n", err.msg);
    assert_int_equal(rc, GAIT_OK);
    unsigned long long seed = 7;
    add_noise(&obs, 0.3, 0.003, &seed);
    assert_int_equal(gait_fit_update(f, &obs, &err), GAIT_OK);
    gait_fit_result res;
    double t0 = now_ms();
    assert_int_equal(gait_fit_solve(f, &res, &err), GAIT_OK);
    double ms = now_ms() - t0;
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
    gait_fit_cleanup(f);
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
    assert_int_equal(gait_fit_update(f, &s, &err), GAIT_OK);
    gait_fit_result res;
    alloc_count_arm();
    int rc = gait_fit_solve(f, &res, &err);
    long n = alloc_count_disarm();
    assert_int_equal(rc, GAIT_OK);
    printf("alloc: %ld allocations over %zu simulated steps (%.1f per step)\n", n, res.n_sims,
           (double)n / (double)res.n_sims);
    assert_true((double)n / (double)res.n_sims < 40.0);
    gait_fit_cleanup(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cancel),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_alloc),
        cmocka_unit_test(test_recovery),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
