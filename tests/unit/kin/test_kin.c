/* Unit tests of core/src/kin against independent references: the analytic
 * frequency response of the Butterworth design and scipy's published
 * coefficients, exact polynomial reproduction for gap filling, a synthetic
 * walker with events known by construction, in arbitrarily rotated lab
 * frames, and the batch pipeline as the reference of the streaming one. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "gait/io.h"
#include "gait/kin.h"
#include "gait/trial.h"
#include "kin/kin_internal.h"
#include "kin_synth.h"
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- filter ---------------------------------------------------------------- */

static void test_butter_coefficients(void **state)
{
    (void)state;
    /* scipy.signal.butter(2, 6 / 50): b = [0.02785977, 0.05571953,
     * 0.02785977], a = [1, -1.47548044, 0.58691951]. */
    double b[3], a[3];
    assert_int_equal(gait_butter2_design(6.0, 100.0, b, a, NULL), GAIT_OK);
    assert_true(fabs(b[0] - 0.02785977) < 1e-7);
    assert_true(fabs(b[1] - 0.05571953) < 1e-7);
    assert_true(fabs(b[2] - 0.02785977) < 1e-7);
    assert_true(fabs(a[1] + 1.47548044) < 1e-7);
    assert_true(fabs(a[2] - 0.58691951) < 1e-7);
    gait_error e;
    assert_int_equal(gait_butter2_design(60.0, 100.0, b, a, &e), GAIT_EINVAL);
    assert_non_null(strstr(e.msg, "60"));
    /* Winter's correction: about fc / 0.802 at low normalised frequency. */
    double fp = gait_filtfilt_design_cutoff(6.0, 1000.0);
    assert_true(fabs(fp - 6.0 / 0.802) < 0.01);
}

/* Amplitude of a sinusoid of frequency f after gait_filtfilt, measured by
 * projection on sin/cos over the middle of a long series. */
static double filtfilt_gain(double f, double fc, double rate)
{
    size_t n = 4000;
    double *x = malloc(n * sizeof *x);
    for (size_t i = 0; i < n; i++)
        x[i] = sin(2.0 * M_PI * f * (double)i / rate + 0.3);
    assert_int_equal(gait_filtfilt(x, n, 1, fc, rate, NULL, NULL), GAIT_OK);
    double sc = 0, ss = 0;
    size_t m = 0;
    for (size_t i = 1000; i < 3000; i++) {
        double ph = 2.0 * M_PI * f * (double)i / rate + 0.3;
        ss += x[i] * sin(ph);
        sc += x[i] * cos(ph);
        m++;
    }
    free(x);
    /* zero phase: all of it in the sin component */
    assert_true(fabs(sc / (double)m) < 2e-3);
    return 2.0 * ss / (double)m;
}

static void test_filtfilt_response(void **state)
{
    (void)state;
    const double rate = 100.0, fc = 6.0;
    /* Analytic response of the forward-backward pass: the squared
     * magnitude of the pre-warped 2nd-order Butterworth designed at fp,
     *   |H|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fp / fs))^4). */
    double fp = gait_filtfilt_design_cutoff(fc, rate);
    const double fs[] = {1.0, 3.0, 6.0, 9.0, 15.0};
    for (size_t k = 0; k < sizeof fs / sizeof *fs; k++) {
        double r = tan(M_PI * fs[k] / rate) / tan(M_PI * fp / rate);
        double want = 1.0 / (1.0 + r * r * r * r);
        double got = filtfilt_gain(fs[k], fc, rate);
        assert_true(fabs(got - want) < 2e-3);
    }
    /* -3 dB at the cut-off */
    assert_true(fabs(filtfilt_gain(fc, fc, rate) - sqrt(0.5)) < 2e-3);
}

/* The 42-lane filter of the pipeline (in place, multiversioned) against
 * gait_filtfilt on each lane alone: the same arithmetic, so bit for bit
 * equal, for windows shorter and longer than the reflected pads. */
static void test_filtfilt_lanes_equal_series(void **state)
{
    (void)state;
    const size_t ns[] = {2, 3, 7, 20, 35, 36, 120, 333};
    const double rates[] = {100.0, 30.0};
    for (size_t r = 0; r < 2; r++)
        for (size_t q = 0; q < sizeof ns / sizeof *ns; q++) {
            size_t n = ns[q];
            double *x = malloc(n * KIN_LANES * sizeof *x);
            double *ref = malloc(n * KIN_LANES * sizeof *ref);
            double *work = malloc((3 * n + 4) * KIN_LANES * sizeof *work);
            assert_non_null(x);
            assert_non_null(ref);
            assert_non_null(work);
            for (size_t i = 0; i < n * KIN_LANES; i++)
                x[i] = ref[i] = sin(0.37 * (double)i) + 0.01 * (double)(i % 17);
            kin_filter f;
            assert_int_equal(kin_filter_setup(&f, 6.0, rates[r]), GAIT_OK);
            kin_filtfilt_lanes(&f, x, n, work);
            for (size_t l = 0; l < KIN_LANES; l++)
                assert_int_equal(gait_filtfilt(ref + l, n, KIN_LANES, 6.0, rates[r], NULL, NULL),
                                 GAIT_OK);
            assert_memory_equal(x, ref, n * KIN_LANES * sizeof *x);
            free(x);
            free(ref);
            free(work);
        }
}

/* The time normalisation table of the stride curves against
 * gait_time_normalise: bit for bit equal. */
static void test_time_normalise_table(void **state)
{
    (void)state;
    const size_t ns[] = {1, 2, 3, 33, 101, 110, 257};
    double x[257 * 2], y[GAIT_STRIDE_POINTS], ref[GAIT_STRIDE_POINTS];
    for (size_t i = 0; i < 257 * 2; i++)
        x[i] = cos(0.1 * (double)i) * (double)(i % 5);
    for (size_t q = 0; q < sizeof ns / sizeof *ns; q++)
        for (size_t stride = 1; stride <= 2; stride++) {
            kin_tn_table t;
            kin_tn_setup(&t, ns[q], GAIT_STRIDE_POINTS);
            kin_tn_apply(&t, x, stride, y);
            gait_time_normalise(x, ns[q], stride, ref, GAIT_STRIDE_POINTS);
            assert_memory_equal(y, ref, sizeof y);
        }
}

static void test_filtfilt_step_constant(void **state)
{
    (void)state;
    size_t n = 200;
    double x[200], work[3 * 200 + 4];
    for (size_t i = 0; i < n; i++)
        x[i] = 1.5;
    assert_int_equal(gait_filtfilt(x, n, 1, 6.0, 100.0, work, NULL), GAIT_OK);
    for (size_t i = 0; i < n; i++)
        assert_true(fabs(x[i] - 1.5) < 1e-12);
    /* A step between samples 99 and 100: zero phase makes the response
     * antisymmetric about the step, y[100 + k] = 1 - y[99 - k], with a
     * small overshoot (the squared 2nd-order Butterworth: 3.5 %). */
    for (size_t i = 0; i < n; i++)
        x[i] = i < 100 ? 0.0 : 1.0;
    assert_int_equal(gait_filtfilt(x, n, 1, 6.0, 100.0, work, NULL), GAIT_OK);
    double mx = 0;
    for (size_t k = 0; k < 60; k++) {
        assert_true(fabs(x[100 + k] - (1.0 - x[99 - k])) < 1e-6);
        if (x[100 + k] > mx)
            mx = x[100 + k];
    }
    assert_true(mx > 1.02 && mx < 1.05);
    assert_true(fabs(x[0]) < 1e-6 && fabs(x[n - 1] - 1.0) < 1e-6);
    /* a straight line passes (odd reflection continues it) */
    for (size_t i = 0; i < n; i++)
        x[i] = 0.01 * (double)i - 0.3;
    assert_int_equal(gait_filtfilt(x, n, 1, 6.0, 100.0, work, NULL), GAIT_OK);
    for (size_t i = 0; i < n; i++)
        assert_true(fabs(x[i] - (0.01 * (double)i - 0.3)) < 1e-6);
    /* NaN is refused */
    x[7] = NAN;
    gait_error e;
    assert_int_equal(gait_filtfilt(x, n, 1, 6.0, 100.0, work, &e), GAIT_ENONFINITE);
    assert_non_null(strstr(e.msg, "sample 7"));
}

/* ---- gaps, resampling, normalisation ------------------------------------------ */

static double cubic(double t)
{
    return 0.3 - 0.2 * t + 0.05 * t * t - 0.001 * t * t * t;
}

static void test_fill_gaps(void **state)
{
    (void)state;
    double x[60];
    for (int i = 0; i < 60; i++)
        x[i] = cubic(i);
    /* gaps of 1, 10 (filled exactly: a cubic through 4 points is itself),
     * 11 (left), and at the ends (left) */
    x[5] = NAN;
    for (int i = 15; i < 25; i++)
        x[i] = NAN;
    for (int i = 30; i < 41; i++)
        x[i] = NAN;
    x[0] = NAN;
    x[59] = NAN;
    size_t nf = 0;
    gait_fill_gaps(x, 60, 1, 10, &nf);
    assert_int_equal(nf, 11);
    assert_true(fabs(x[5] - cubic(5)) < 1e-12);
    for (int i = 15; i < 25; i++)
        assert_true(fabs(x[i] - cubic(i)) < 1e-10);
    for (int i = 30; i < 41; i++)
        assert_true(isnan(x[i]));
    assert_true(isnan(x[0]) && isnan(x[59]));
    /* one valid sample on a side: the order drops, still exact for a line */
    double y[8] = {0.0, NAN, 2.0, NAN, NAN, 5.0, 6.0, 7.0};
    gait_fill_gaps(y, 8, 1, 10, &nf);
    assert_int_equal(nf, 3);
    assert_true(fabs(y[1] - 1.0) < 1e-12 && fabs(y[3] - 3.0) < 1e-12 && fabs(y[4] - 4.0) < 1e-12);
}

static void test_resample_normalise(void **state)
{
    (void)state;
    double x[200], y[120];
    for (int i = 0; i < 200; i++)
        x[i] = sin(2.0 * M_PI * 1.5 * i / 100.0);
    gait_resample(x, 200, 100.0, y, 120, 60.0);
    for (int i = 0; i < 119; i++)
        assert_true(fabs(y[i] - sin(2.0 * M_PI * 1.5 * i / 60.0)) < 1e-4);
    double z[11], w[101];
    for (int i = 0; i < 11; i++)
        z[i] = 2.0 * i;
    gait_time_normalise(z, 11, 1, w, 101);
    for (int i = 0; i < 101; i++)
        assert_true(fabs(w[i] - 0.2 * i) < 1e-12);
}

/* ---- sagittal frame --------------------------------------------------------- */

static gait_kin_joints *synth_joints(const kin_synth *p)
{
    gait_kin_joints *j;
    assert_int_equal(gait_kin_joints_create(&j, p->n_frames, p->rate_hz, NULL), GAIT_OK);
    kin_synth_fill(p, j);
    return j;
}

static void random_rotation(unsigned long long *seed, double R[9])
{
    double a[3];
    double n;
    do {
        for (int k = 0; k < 3; k++)
            a[k] = gait_test_rand(seed, -1, 1);
        n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    } while (n < 0.2);
    for (int k = 0; k < 3; k++)
        a[k] /= n;
    kin_synth_rotation(a, gait_test_rand(seed, -M_PI, M_PI), R);
}

static void test_sagittal_rotated(void **state)
{
    (void)state;
    unsigned long long seed = 99;
    for (int trial = 0; trial < 20; trial++) {
        kin_synth p;
        kin_synth_default(&p);
        random_rotation(&seed, p.R);
        p.origin[0] = gait_test_rand(&seed, -5, 5);
        p.origin[1] = gait_test_rand(&seed, -5, 5);
        p.origin[2] = gait_test_rand(&seed, -5, 5);
        p.noise_m = 0.002;
        gait_kin_joints *j = synth_joints(&p);
        gait_sagittal_frame F;
        assert_int_equal(gait_sagittal_frame_estimate(j, 0, j->n_frames, NULL, &F, NULL), GAIT_OK);
        /* truth: forward = R e_x, up = R e_y: within 1 deg (noise 2 mm) */
        double fwd[3] = {p.R[0], p.R[3], p.R[6]}, up[3] = {p.R[1], p.R[4], p.R[7]};
        double cf = F.forward[0] * fwd[0] + F.forward[1] * fwd[1] + F.forward[2] * fwd[2];
        double cu = F.up[0] * up[0] + F.up[1] * up[1] + F.up[2] * up[2];
        assert_true(cu > cos(1.0 * M_PI / 180.0));
        assert_true(cf > cos(1.0 * M_PI / 180.0));
        assert_true(F.up_inferred);
        gait_kin_joints_free(j);
    }
    /* Kinect-like: Y up, walking towards the camera along -Z */
    kin_synth p;
    kin_synth_default(&p);
    double R[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0}; /* x_sag -> -Z, y -> Y, z -> X */
    memcpy(p.R, R, sizeof R);
    p.origin[2] = 4.5;
    gait_kin_joints *j = synth_joints(&p);
    j->up_axis = 1;
    j->up_sign = 1;
    gait_sagittal_frame F;
    assert_int_equal(gait_sagittal_frame_estimate(j, 0, j->n_frames, NULL, &F, NULL), GAIT_OK);
    assert_true(fabs(F.forward[2] + 1.0) < 1e-6);
    assert_true(fabs(F.up[1] - 1.0) < 1e-12 && !F.up_inferred);
    double xy[2];
    gait_sagittal_project(&F, j->xyz + 3 * GAIT_JOINT_PELVIS, xy);
    assert_true(fabs(xy[1] - (0.88 + 0.02 * cos(4.0 * M_PI * (0.0 - p.phase_s) / p.stride_s) - 0.02)) < 1e-6);
    gait_kin_joints_free(j);
}

/* ---- events and strides ------------------------------------------------------ */

static int near_event(const gait_kin_result *r, gait_side side, gait_event_kind kind, double t,
                      double tol_s)
{
    for (size_t i = 0; i < gait_kin_result_n_events(r); i++) {
        const gait_kin_event *e = gait_kin_result_event(r, i);
        if (e->side == side && e->kind == kind && fabs(e->time_s - t) <= tol_s)
            return 1;
    }
    return 0;
}

static void check_events(const kin_synth *p, const gait_kin_result *r, double tol_frames)
{
    double tol = tol_frames / p->rate_hz;
    double dur = (double)p->n_frames / p->rate_hz;
    size_t found = 0, expected = 0;
    for (int s = 0; s < 2; s++)
        for (int k = 0; k < 2; k++) {
            gait_side side = s ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
            gait_event_kind kind = k ? GAIT_EVENT_TOE_OFF : GAIT_EVENT_HEEL_STRIKE;
            double t[64];
            size_t n = kin_synth_events(p, side, kind, t, 64);
            for (size_t i = 0; i < n; i++) {
                /* events within the neighbourhood of the ends cannot be seen */
                if (t[i] < 0.35 || t[i] > dur - 0.35)
                    continue;
                expected++;
                if (near_event(r, side, kind, t[i], tol))
                    found++;
                else
                    print_message("missing %s %s at %.3f s\n", s ? "right" : "left",
                                  k ? "TO" : "HS", t[i]);
            }
        }
    assert_true(expected > 8);
    assert_int_equal(found, expected);
}

static void test_events_synthetic(void **state)
{
    (void)state;
    unsigned long long seed = 7;
    for (int variant = 0; variant < 2; variant++)
        for (int trial = 0; trial < 6; trial++) {
            kin_synth p;
            kin_synth_default(&p);
            random_rotation(&seed, p.R);
            p.rate_hz = trial % 2 ? 30.0 : 100.0;
            p.n_frames = (size_t)(6.0 * p.rate_hz);
            p.noise_m = 0.003;
            p.seed = seed;
            gait_kin_joints *j = synth_joints(&p);
            gait_kin_options o;
            gait_kin_options_default(&o);
            o.events = variant ? GAIT_EVENTS_VELOCITY : GAIT_EVENTS_COORD;
            gait_kin_result *r;
            assert_int_equal(gait_kin_analyse_joints(j, &o, &r, NULL), GAIT_OK);
            /* the 6 Hz low-pass rounds the kinks: 2 frames at 100 Hz, 1 at 30 */
            check_events(&p, r, p.rate_hz > 50 ? 2.0 : 1.0);
            size_t ns = gait_kin_result_n_strides(r);
            assert_true(ns >= 6);
            for (size_t i = 0; i < ns; i++) {
                const gait_stride *s = gait_kin_result_stride(r, i);
                assert_true(fabs(s->st.stride_time_s - p.stride_s) < 2.5 / p.rate_hz);
                assert_true(fabs(s->foot_off - p.stance) < 0.03);
                assert_true(fabs(s->opp_foot_strike - 0.5) < 0.03);
                assert_true(fabs(s->opp_foot_off - (p.stance - 0.5)) < 0.03);
                /* an event one frame off moves the heel by its terminal
                 * swing speed (~2.1 x speed) over one frame */
                double fr = 1.0 / p.rate_hz;
                assert_true(fabs(s->st.stride_length_m - p.speed * p.stride_s) <
                            0.03 + 2.2 * p.speed * fr);
                assert_true(fabs(s->st.speed_m_s - p.speed) < 0.05);
                assert_true(fabs(s->st.double_support_pct - 20.0) < 4.0);
                assert_true(fabs(s->st.cadence_steps_min - 120.0 / p.stride_s) <
                            0.5 + 120.0 * 1.5 * fr / (p.stride_s * p.stride_s));
                /* step length: half the stride for this symmetric gait; the
                 * low-pass rounds the stop of the heel at the strike, which
                 * then lags by about 2 cm */
                assert_true(fabs(s->st.step_length_m - 0.5 * p.speed * p.stride_s) <
                            0.04 + 2.2 * p.speed * fr);
                /* synthetic feet are flat: foot angle near 0 in stance;
                 * knee flexion within its range */
                int left = s->side == GAIT_SIDE_LEFT;
                const double *foot = s->segment_deg[left ? GAIT_SEG_FOOT_L : GAIT_SEG_FOOT_R];
                const double *knee = s->joint_deg[left ? GAIT_ANGLE_KNEE_L : GAIT_ANGLE_KNEE_R];
                assert_true(fabs(foot[30] - atan2(-0.01, 0.22) * 180.0 / M_PI) < 2.0);
                for (int q = 0; q < GAIT_STRIDE_POINTS; q++)
                    assert_true(knee[q] > -5.0 && knee[q] < 90.0);
                assert_int_equal(s->n_raw, (size_t)lround(s->st.stride_time_s * p.rate_hz) + 1);
            }
            gait_spatiotemporal_summary S;
            assert_int_equal(gait_spatiotemporal_summarise(gait_kin_result_stride(r, 0), 1, &S, NULL),
                             GAIT_OK);
            gait_kin_result_free(r);
            gait_kin_joints_free(j);
        }
}

static void test_gaps_split(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 1000;
    gait_kin_joints *j = synth_joints(&p);
    /* a short gap (filled) and a long one (splits: no stride crosses it) */
    for (size_t f = 200; f < 206; f++)
        for (int k = 0; k < 3; k++)
            j->xyz[(f * GAIT_JOINT_COUNT + GAIT_JOINT_HEEL_L) * 3 + (size_t)k] = NAN;
    for (size_t f = 500; f < 540; f++)
        for (int k = 0; k < 3; k++)
            j->xyz[(f * GAIT_JOINT_COUNT + GAIT_JOINT_KNEE_R) * 3 + (size_t)k] = NAN;
    gait_kin_result *r;
    assert_int_equal(gait_kin_analyse_joints(j, NULL, &r, NULL), GAIT_OK);
    assert_int_equal(gait_kin_result_n_filled(r), 6);
    assert_int_equal(gait_kin_result_n_nan(r), 40);
    int filled_seen = 0;
    for (size_t i = 0; i < gait_kin_result_n_strides(r); i++) {
        const gait_stride *s = gait_kin_result_stride(r, i);
        assert_false(s->start_frame < 540 && s->end_frame >= 500);
        if (s->quality.flags & GAIT_STRIDE_FILLED) {
            filled_seen = 1;
            assert_true(s->quality.filled_fraction > 0.0);
        }
    }
    assert_true(filled_seen);
    gait_kin_result_free(r);
    gait_kin_joints_free(j);
}


static void test_resample_summary(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 800;
    gait_kin_joints *j = synth_joints(&p);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.resample_hz = 60.0;
    gait_kin_result *r;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r, NULL), GAIT_OK);
    assert_true(fabs(gait_kin_result_rate(r) - 60.0) < 1e-12);
    size_t n = gait_kin_result_n_strides(r);
    assert_true(n >= 8);
    gait_stride *all = malloc(n * sizeof *all);
    for (size_t i = 0; i < n; i++) {
        all[i] = *gait_kin_result_stride(r, i);
        assert_true(fabs(all[i].st.stride_time_s - p.stride_s) < 2.5 / 60.0);
    }
    /* symmetric gait: symmetry indices near 0, means as built */
    gait_spatiotemporal_summary S;
    assert_int_equal(gait_spatiotemporal_summarise(all, n, &S, NULL), GAIT_OK);
    assert_true(S.n_strides[0] >= 4 && S.n_strides[1] >= 4);
    assert_true(fabs(S.speed_m_s - p.speed) < 0.05);
    assert_true(fabs(S.symmetry_stride_time_pct) < 3.0);
    assert_true(fabs(S.symmetry_stance_pct) < 5.0);
    assert_true(fabs(S.side[0].stance_pct - 100.0 * p.stance) < 3.0);
    /* an asymmetric copy: right stance 10 points longer gives the Robinson
     * index 100 (L - R) / (0.5 (L + R)) */
    for (size_t i = 0; i < n; i++)
        if (all[i].side == GAIT_SIDE_RIGHT)
            all[i].st.stance_pct = S.side[0].stance_pct + 10.0;
    gait_spatiotemporal_summary S2;
    assert_int_equal(gait_spatiotemporal_summarise(all, n, &S2, NULL), GAIT_OK);
    double L = S.side[0].stance_pct, R = L + 10.0;
    assert_true(fabs(S2.symmetry_stance_pct - 100.0 * (L - R) / (0.5 * (L + R))) < 1e-9);
    free(all);
    gait_kin_result_free(r);
    gait_kin_joints_free(j);
}

/* The synthetic walker's joints as a trial of canonical joint labels, y up. */
static gait_trial *canonical_trial(const kin_synth *p, const gait_kin_joints *j)
{
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, p->n_frames, GAIT_JOINT_COUNT, p->rate_hz, NULL), GAIT_OK);
    for (int k = 0; k < GAIT_JOINT_COUNT; k++)
        gait_trial_set_label(t, (size_t)k, gait_kin_joint_name(k), NULL);
    memcpy(gait_trial_xyz(t), j->xyz, p->n_frames * GAIT_JOINT_COUNT * 3 * sizeof(double));
    gait_trial_set_up_axis(t, 1, 1);
    return t;
}

/* A trial with canonical labels and one force plate under one contact of
 * the left foot: the plate events fall on the strike and toe off of that
 * contact, assigned to the left foot. */
/* The synthetic walker (400 frames) as a canonical trial with one plate
 * of *ns samples at prate (forces to be filled), its left strikes and toe
 * offs (at least two of each) into hs, to. */
static gait_trial *plate_walker(kin_synth *p, gait_kin_joints **j, double prate, size_t *ns, double hs[8],
                                size_t *nh, double to[8], size_t *nt)
{
    kin_synth_default(p);
    p->n_frames = 400;
    *j = synth_joints(p);
    gait_trial *t = canonical_trial(p, *j);
    *nh = kin_synth_events(p, GAIT_SIDE_LEFT, GAIT_EVENT_HEEL_STRIKE, hs, 8);
    *nt = kin_synth_events(p, GAIT_SIDE_LEFT, GAIT_EVENT_TOE_OFF, to, 8);
    assert_true(*nh >= 2 && *nt >= 2);
    *ns = (size_t)(p->n_frames / p->rate_hz * prate);
    assert_int_equal(gait_trial_set_plates(t, 1, *ns, prate, NULL), GAIT_OK);
    return t;
}

static void test_force_events(void **state)
{
    (void)state;
    kin_synth p;
    gait_kin_joints *j;
    double hs[8], to[8];
    size_t nh, nt, ns;
    const double prate = 1000.0;
    gait_trial *t = plate_walker(&p, &j, prate, &ns, hs, &nh, to, &nt);
    assert_int_equal(gait_markerset_detect(t), GAIT_MARKERSET_CANONICAL);
    double t0 = hs[1], t1 = t0 + p.stance * p.stride_s;
    gait_force_sample *fs = gait_trial_plate(t, 0);
    size_t f0 = (size_t)lround(t0 * p.rate_hz);
    const double *heel = j->xyz + (f0 * GAIT_JOINT_COUNT + GAIT_JOINT_HEEL_L) * 3;
    for (size_t k = 0; k < ns; k++) {
        double tt = (double)k / prate;
        int on = tt >= t0 && tt < t1;
        fs[k].force[0] = fs[k].force[2] = 0.0;
        fs[k].force[1] = on ? 700.0 * sin(M_PI * (tt - t0) / (t1 - t0)) + 30.0 : 0.0;
        for (int d = 0; d < 3; d++)
            fs[k].cop[d] = on ? heel[d] + (d == 0 ? 0.1 : 0.0) : NAN;
        fs[k].free_moment = 0.0;
    }
    gait_kin_event ev[8];
    size_t n;
    assert_int_equal(gait_kin_force_events(t, j, 20.0, ev, 8, &n, NULL), GAIT_OK);
    assert_int_equal(n, 2);
    assert_int_equal(ev[0].kind, GAIT_EVENT_HEEL_STRIKE);
    assert_int_equal(ev[0].side, GAIT_SIDE_LEFT);
    assert_int_equal(ev[1].kind, GAIT_EVENT_TOE_OFF);
    assert_int_equal(ev[1].side, GAIT_SIDE_LEFT);
    assert_true(fabs(ev[0].time_s - t0) < 2e-3 && fabs(ev[1].time_s - t1) < 2e-3);
    /* the same through the batch pipeline (AUTO reports plate events) */
    gait_kin_result *r;
    assert_int_equal(gait_kin_analyse_trial(t, NULL, &r, NULL), GAIT_OK);
    size_t nf = 0;
    for (size_t i = 0; i < gait_kin_result_n_events(r); i++)
        nf += gait_kin_result_event(r, i)->source == GAIT_EVSRC_FORCE;
    assert_int_equal(nf, 2);
    assert_true(gait_kin_result_n_strides(r) >= 4);
    gait_kin_result_free(r);
    gait_trial_free(t);
    gait_kin_joints_free(j);
}

/* A plate already loaded at its first sample and one still loaded at its
 * last: the load there before the recording is no heel strike (its fall
 * still a toe off of the foot on it), the load there after it no toe off;
 * the force events then pair no stride from the trial's start. */
static void test_force_events_edges(void **state)
{
    (void)state;
    kin_synth p;
    gait_kin_joints *j;
    double hs[8], to[8];
    size_t nh, nt, ns;
    const double prate = 1000.0;
    gait_trial *t = plate_walker(&p, &j, prate, &ns, hs, &nh, to, &nt);
    (void)nt;
    double tA = to[0], tB = hs[nh - 1];
    assert_true(tA > 0.05 && tB > tA);
    gait_force_sample *fs = gait_trial_plate(t, 0);
    for (size_t k = 0; k < ns; k++) {
        double tt = (double)k / prate;
        int on = tt < tA || tt >= tB;
        size_t f = (size_t)lround(tt * p.rate_hz);
        if (f >= p.n_frames)
            f = p.n_frames - 1;
        const double *heel = j->xyz + (f * GAIT_JOINT_COUNT + GAIT_JOINT_HEEL_L) * 3;
        fs[k].force[0] = fs[k].force[2] = 0.0;
        fs[k].force[1] = on ? 600.0 : 0.0;
        for (int d = 0; d < 3; d++)
            fs[k].cop[d] = on ? heel[d] : NAN;
        fs[k].free_moment = 0.0;
    }
    gait_kin_event ev[8];
    size_t n;
    assert_int_equal(gait_kin_force_events(t, j, 20.0, ev, 8, &n, NULL), GAIT_OK);
    assert_int_equal(n, 2);
    assert_int_equal(ev[0].kind, GAIT_EVENT_TOE_OFF);
    assert_int_equal(ev[0].side, GAIT_SIDE_LEFT);
    assert_true(fabs(ev[0].time_s - tA) < 2e-3);
    assert_int_equal(ev[1].kind, GAIT_EVENT_HEEL_STRIKE);
    assert_int_equal(ev[1].side, GAIT_SIDE_LEFT);
    assert_true(fabs(ev[1].time_s - tB) < 2e-3);
    /* one strike: no stride by the plates */
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.events = GAIT_EVENTS_FORCE;
    gait_kin_result *r;
    assert_int_equal(gait_kin_analyse_trial(t, &o, &r, NULL), GAIT_OK);
    assert_int_equal(gait_kin_result_n_strides(r), 0);
    for (size_t i = 0; i < gait_kin_result_n_events(r); i++)
        assert_true(gait_kin_result_event(r, i)->time_s > 0.05);
    gait_kin_result_free(r);
    gait_trial_free(t);
    gait_kin_joints_free(j);
}

/* The file's own events (GAIT_EVENTS_FILE): the synthetic walker's foot
 * strikes and foot offs, 13 ms late (so that they are not what the
 * detection would find), stored in the trial with a general event and an
 * event of no side beside them. Every stride runs between consecutive
 * strikes of a side at their nearest frames, its foot off where the
 * file's is; the events reported are the file's; joints alone and a trial
 * without such events are refused. */
static void test_file_events(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 600;
    gait_kin_joints *j = synth_joints(&p);
    gait_trial *t = canonical_trial(&p, j);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.events = GAIT_EVENTS_FILE;
    gait_kin_result *r = NULL;
    gait_error e;
    assert_int_equal(gait_kin_analyse_trial(t, &o, &r, &e), GAIT_ENODATA);
    print_message("no events: %s\n", e.msg);
    assert_null(r);
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r, &e), GAIT_EINVAL);
    const double late = 0.013;
    double hs[2][32], to[2][32];
    size_t nh[2], nt[2];
    for (int sd = 0; sd < 2; sd++) {
        gait_side side = sd ? GAIT_SIDE_RIGHT : GAIT_SIDE_LEFT;
        nh[sd] = kin_synth_events(&p, side, GAIT_EVENT_HEEL_STRIKE, hs[sd], 32);
        nt[sd] = kin_synth_events(&p, side, GAIT_EVENT_TOE_OFF, to[sd], 32);
        for (size_t k = 0; k < nh[sd] + nt[sd]; k++) {
            gait_event ev = { k < nh[sd] ? GAIT_EVENT_HEEL_STRIKE : GAIT_EVENT_TOE_OFF, side,
                              (k < nh[sd] ? hs[sd][k] : to[sd][k - nh[sd]]) + late, "" };
            assert_int_equal(gait_trial_add_event(t, &ev, NULL), GAIT_OK);
        }
    }
    gait_event other = { GAIT_EVENT_OTHER, GAIT_SIDE_NONE, 1.0, "General" };
    gait_event noside = { GAIT_EVENT_HEEL_STRIKE, GAIT_SIDE_NONE, 2.0, "" };
    assert_int_equal(gait_trial_add_event(t, &other, NULL), GAIT_OK);
    assert_int_equal(gait_trial_add_event(t, &noside, NULL), GAIT_OK);
    gait_trial_sort_events(t);
    assert_int_equal(gait_kin_analyse_trial(t, &o, &r, &e), GAIT_OK);
    size_t n = gait_kin_result_n_strides(r), want = 0;
    for (int sd = 0; sd < 2; sd++)
        for (size_t k = 0; k + 1 < nh[sd]; k++)
            want += floor((hs[sd][k + 1] + late) * p.rate_hz + 0.5) < (double)p.n_frames;
    assert_int_equal(n, want);
    for (size_t i = 0; i < n; i++) {
        const gait_stride *st = gait_kin_result_stride(r, i);
        int sd = st->side == GAIT_SIDE_RIGHT;
        size_t k = 0;
        while (k < nh[sd] && (size_t)floor((hs[sd][k] + late) * p.rate_hz + 0.5) != st->start_frame)
            k++;
        assert_true(k + 1 < nh[sd]);
        assert_int_equal(st->end_frame, (size_t)floor((hs[sd][k + 1] + late) * p.rate_hz + 0.5));
        double off = NAN;
        for (size_t q = 0; q < nt[sd]; q++) {
            double f = floor((to[sd][q] + late) * p.rate_hz + 0.5);
            if (f > (double)st->start_frame && f < (double)st->end_frame)
                off = (f - (double)st->start_frame) / (double)(st->end_frame - st->start_frame);
        }
        assert_true(fabs(st->foot_off - off) < 1e-9);
    }
    for (size_t i = 0; i < gait_kin_result_n_events(r); i++)
        assert_int_equal(gait_kin_result_event(r, i)->source, GAIT_EVSRC_FILE);
    assert_int_equal(gait_kin_result_n_events(r), nh[0] + nt[0] + nh[1] + nt[1]);
    print_message("file events: %zu strides between the file's strikes\n", n);
    gait_kin_result_free(r);
    gait_trial_free(t);
    gait_kin_joints_free(j);
}

/* ---- markersets ----------------------------------------------------------------- */

static void test_markerset(void **state)
{
    (void)state;
    const char *pig[] = {"Bob:LASI", "Bob:RASI", "Bob:LPSI", "Bob:RPSI", "Bob:LKNE", "Bob:RKNE",
                         "Bob:LANK", "Bob:RANK", "Bob:LHEE", "Bob:RHEE", "Bob:LTOE", "Bob:RTOE"};
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, 3, 12, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 12; i++)
        gait_trial_set_label(t, i, pig[i], NULL);
    assert_int_equal(gait_markerset_detect(t), GAIT_MARKERSET_PIG);
    /* Harrington hip centre on a pelvis of width 0.25, depth 0.16, x fwd,
     * y left, z up (lab = pelvis frame): left hip at
     * (-0.24 PD - 9.9, 0.33 PW + 7.3, -0.30 PW - 10.9) mm from mid-ASIS. */
    double *x = gait_trial_xyz(t);
    const double P[4][3] = {{0.1, 0.125, 1.0}, {0.1, -0.125, 1.0}, {-0.06, 0.05, 1.0}, {-0.06, -0.05, 1.0}};
    for (size_t f = 0; f < 3; f++)
        for (size_t m = 0; m < 4; m++)
            memcpy(x + (f * 12 + m) * 3, P[m], sizeof P[m]);
    gait_kin_joints *j;
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    const double *hl = j->xyz + GAIT_JOINT_HIP_L * 3, *hr = j->xyz + GAIT_JOINT_HIP_R * 3;
    double PW = 250, PD = 160;
    assert_true(fabs(hl[0] - (0.1 + (-0.24 * PD - 9.9) / 1000)) < 1e-9);
    assert_true(fabs(hl[1] - (0.33 * PW + 7.3) / 1000) < 1e-9);
    assert_true(fabs(hl[2] - (1.0 + (-0.30 * PW - 10.9) / 1000)) < 1e-9);
    assert_true(fabs(hr[1] + (0.33 * PW + 7.3) / 1000) < 1e-9);
    assert_true(isnan(j->xyz[GAIT_JOINT_KNEE_L * 3]));
    /* no C7 or shoulders (lower body): no neck; the pelvis frame's up
     * axis, 0.5 m above the pelvis (the hip centres' midpoint) */
    assert_int_equal(j->present[GAIT_JOINT_NECK], 0);
    assert_true(isnan(j->xyz[GAIT_JOINT_NECK * 3]));
    assert_int_equal(j->present[GAIT_JOINT_PELVIS_UP], 1);
    const double *pc = j->xyz + GAIT_JOINT_PELVIS * 3, *nk = j->xyz + GAIT_JOINT_PELVIS_UP * 3;
    assert_true(fabs(nk[0] - pc[0]) < 1e-12 && fabs(nk[1] - pc[1]) < 1e-12 &&
                fabs(nk[2] - pc[2] - 0.5) < 1e-12);
    gait_kin_joints_free(j);
    /* tilted 10 deg anteriorly (ASIS down, PSIS up: a rotation about the
     * left axis y): the axis leans forward by as much */
    double a = 10.0 * M_PI / 180.0;
    for (size_t f = 0; f < 3; f++)
        for (size_t m = 0; m < 4; m++) {
            double *q = x + (f * 12 + m) * 3;
            double px = P[m][0], pz = P[m][2] - 1.0;
            q[0] = px * cos(a) + pz * sin(a);
            q[2] = 1.0 - px * sin(a) + pz * cos(a);
        }
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    pc = j->xyz + GAIT_JOINT_PELVIS * 3;
    nk = j->xyz + GAIT_JOINT_PELVIS_UP * 3;
    assert_true(fabs(atan2(nk[0] - pc[0], nk[2] - pc[2]) - a) < 1e-9);
    gait_kin_joints_free(j);
    gait_trial_free(t);

    const char *kin[] = {"FootL", "AnkleL", "KneeL", "HipL", "FootR", "AnkleR", "KneeR", "HipR",
                         "SpineBase", "Neck"};
    assert_int_equal(gait_trial_create(&t, 3, 10, 30.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 10; i++)
        gait_trial_set_label(t, i, kin[i], NULL);
    assert_int_equal(gait_markerset_detect(t), GAIT_MARKERSET_KINECT);
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    assert_int_equal(j->present[GAIT_JOINT_HEEL_L], 0);
    assert_int_equal(j->present[GAIT_JOINT_TOE_L], 1);
    assert_int_equal(j->present[GAIT_JOINT_NECK], 1); /* a measured neck */
    assert_int_equal(j->present[GAIT_JOINT_PELVIS_UP], 0);
    gait_kin_joints_free(j);
    gait_trial_free(t);

    assert_int_equal(gait_trial_create(&t, 3, 2, 30.0, NULL), GAIT_OK);
    gait_error e;
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, &e), GAIT_ENOTFOUND);
    assert_non_null(strstr(e.msg, "marker set"));
    gait_trial_free(t);
}

/* ---- live marker streams -------------------------------------------------- */

/* Stream and batch joints of t, frame by frame: the same numbers (the
 * same NaN), validity, centres and joints present; no allocation per
 * frame. */
static void marker_stream_vs_batch(const gait_trial *t, const gait_kin_options *o, const char *what)
{
    size_t np = gait_trial_n_points(t), nf = gait_trial_n_frames(t);
    const char **lab = calloc(np, sizeof *lab);
    assert_non_null(lab);
    for (size_t i = 0; i < np; i++)
        lab[i] = gait_trial_label(t, i);
    gait_kin_joints *J = NULL;
    gait_error e;
    assert_int_equal(gait_kin_joints_from_trial(t, o, &J, &e), GAIT_OK);
    gait_kin_markers *k = NULL;
    int rc = gait_kin_markers_setup(&k, lab, np, gait_trial_rate(t), o, &e);
    if (rc != GAIT_OK)
        fail_msg("%s: setup %d: %s", what, rc, e.msg);
    assert_int_equal(gait_kin_markers_set(k), J->markerset);
    assert_int_equal(gait_kin_markers_count(k), np);
    if (J->markerset == GAIT_MARKERSET_OPENSIM) {
        /* functional centres: fitted over the walk itself first, as the
         * batch fits them */
        gait_kin_frame sf;
        assert_int_equal(gait_kin_markers_solve(k, gait_trial_point(t, 0, 0), 0.0, &sf),
                         GAIT_ESTATE);
        rc = gait_kin_markers_calibrate(k, t, &e);
        if (rc != GAIT_OK)
            fail_msg("%s: calibrate %d: %s", what, rc, e.msg);
    }
    /* present: the batch's joints, and any whose markers are declared
     * but never measured (the joints themselves the same: NaN) */
    unsigned present = 0, sp = gait_kin_markers_present(k);
    for (int j = 0; j < GAIT_JOINT_COUNT; j++)
        present |= J->present[j] ? 1u << j : 0;
    assert_int_equal(sp & present, present);
    for (int j = 0; j < GAIT_JOINT_COUNT; j++)
        if ((sp & ~present) & (1u << j))
            for (size_t f = 0; f < nf; f++)
                assert_true(isnan(J->xyz[(f * GAIT_JOINT_COUNT + (size_t)j) * 3]));
    const gait_kin_centres *c = gait_kin_markers_centres(k);
    assert_int_equal(c->hip, J->centres.hip);
    for (int s = 0; s < 2; s++) {
        assert_int_equal(c->knee[s], J->centres.knee[s]);
        assert_int_equal(c->ankle[s], J->centres.ankle[s]);
    }
    if (alloc_count_available())
        alloc_count_arm();
    size_t n_valid = 0, mism = 0;
    for (size_t f = 0; f < nf; f++) {
        gait_kin_frame sf, bf;
        double time = 0.25 + (double)f / gait_trial_rate(t);
        assert_int_equal(gait_kin_markers_solve(k, gait_trial_point(t, f, 0), time, &sf), GAIT_OK);
        gait_kin_joints_frame(J, f, &bf);
        mism += sf.valid != bf.valid || sf.time_s != time;
        for (int j = 0; j < GAIT_JOINT_COUNT; j++)
            for (int a = 0; a < 3; a++) {
                double u = sf.xyz[j][a], v = bf.xyz[j][a];
                mism += !(u == v || (isnan(u) && isnan(v)));
                n_valid += isfinite(u);
            }
    }
    if (alloc_count_available())
        assert_int_equal(alloc_count_disarm(), 0);
    else
        printf("allocations per frame not counted (AddressSanitizer)\n");
    if (mism)
        fail_msg("%s: %zu values differ between stream and batch", what, mism);
    assert_true(n_valid > 0);
    printf("%s: %zu frames, %zu joint values, stream = batch\n", what, nf, n_valid);
    gait_kin_markers_cleanup(k);
    gait_kin_joints_free(J);
    free(lab);
}

/* A Plug-in Gait set with wands, trunk markers, a subject prefix and
 * markers nobody uses (as a Nexus stream has), moving and with gaps
 * (wands too); batch is the reference. Then the refusals. */
static void test_marker_stream(void **state)
{
    (void)state;
    const char *lab[] = {"Bob:LASI", "Bob:RASI", "Bob:LPSI", "Bob:RPSI", "Bob:LTHI", "Bob:LKNE",
                         "Bob:LTIB", "Bob:LANK", "Bob:LHEE", "Bob:LTOE", "Bob:RTHI", "Bob:RKNE",
                         "Bob:RTIB", "Bob:RANK", "Bob:RHEE", "Bob:RTOE", "Bob:C7",   "Bob:LSHO",
                         "Bob:RSHO", "Bob:LFIN", "*7"};
    const size_t np = sizeof lab / sizeof lab[0], nf = 60;
    const double base[21][3] = {
        {0.10, 0.125, 1.00}, {0.10, -0.125, 1.00}, {-0.06, 0.05, 1.02}, {-0.06, -0.05, 1.02},
        {0.08, 0.16, 0.75},  {0.05, 0.15, 0.52},   {0.06, 0.12, 0.30},  {0.02, 0.11, 0.09},
        {-0.03, 0.10, 0.05}, {0.17, 0.10, 0.04},   {0.08, -0.16, 0.75}, {0.05, -0.15, 0.52},
        {0.06, -0.12, 0.30}, {0.02, -0.11, 0.09},  {-0.03, -0.10, 0.05}, {0.17, -0.10, 0.04},
        {-0.05, 0.0, 1.45},  {0.0, 0.18, 1.40},    {0.0, -0.18, 1.40},  {0.2, 0.3, 0.9},
        {1.0, 1.0, 1.0}};
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, nf, np, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < np; i++)
        gait_trial_set_label(t, i, lab[i], NULL);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < nf; f++)
        for (size_t m = 0; m < np; m++)
            for (int a = 0; a < 3; a++) {
                double ph = 0.3 * (double)m + (double)a;
                double v = base[m][a] + 0.012 * (double)f * (a == 0) +
                           0.02 * sin(2.0 * M_PI * (double)f / 50.0 + ph);
                /* gaps: the left wand now and then, an ASIS, a toe */
                int gap = (m == 4 && f % 17 == 3) || (m == 0 && f >= 20 && f < 23) ||
                          (m == 15 && f % 9 == 0) || (m == 12 && f == 40);
                x[(f * np + m) * 3 + (size_t)a] = gap ? NAN : v;
            }
    gait_kin_options o;
    gait_kin_options_default(&o);
    marker_stream_vs_batch(t, &o, "Plug-in Gait, Harrington, markers as centres");
    o.knee_width_m[0] = 0.105;
    o.knee_width_m[1] = 0.102;
    o.ankle_width_m[0] = 0.071;
    o.ankle_width_m[1] = 0.069;
    o.marker_radius_m = 0.0075;
    o.thigh_rotation_deg[0] = 6.0;
    o.shank_rotation_deg[1] = -4.0;
    marker_stream_vs_batch(t, &o, "Plug-in Gait, Harrington, chord centres");
    o.leg_length_m[0] = 0.91;
    o.leg_length_m[1] = 0.905;
    const double node[3] = {0.01, 0.05, -0.004};
    memcpy(o.knee_node_m[1], node, sizeof node);
    marker_stream_vs_batch(t, &o, "Plug-in Gait, Davis, chord and static-node centres");
    o.hjc = GAIT_HJC_HARA;
    marker_stream_vs_batch(t, &o, "Plug-in Gait, Hara");

    /* refusals: *out untouched, the reason named */
    gait_kin_markers *k = NULL;
    gait_error e;
    o.leg_length_m[1] = NAN;
    assert_int_equal(gait_kin_markers_setup(&k, lab, np, 100.0, &o, &e), GAIT_EINVAL);
    assert_non_null(strstr(e.msg, "leg length"));
    assert_null(k);
    gait_kin_options_default(&o);
    o.hjc = GAIT_HJC_DAVIS;
    assert_int_equal(gait_kin_markers_setup(&k, lab, np, 100.0, &o, &e), GAIT_EINVAL);
    assert_null(k);
    /* the OpenSim set: its functional centres need a calibration trial;
     * one without the thigh, shank and foot clusters fits none */
    const char *osim[] = {"R.ASIS", "L.ASIS", "V.Sacral", "R.Heel", "L.Heel", "R.Toe.Tip",
                          "L.Toe.Tip", "R.Shank.Upper", "L.Shank.Upper"};
    assert_int_equal(gait_kin_markers_setup(&k, osim, 9, 100.0, NULL, &e), GAIT_OK);
    assert_int_equal(gait_kin_markers_set(k), GAIT_MARKERSET_OPENSIM);
    double x9[27] = {0};
    gait_kin_frame f9;
    assert_int_equal(gait_kin_markers_solve(k, x9, 0.0, &f9), GAIT_ESTATE);
    gait_trial *c9;
    assert_int_equal(gait_trial_create(&c9, 30, 9, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 9; i++)
        gait_trial_set_label(c9, i, osim[i], NULL);
    assert_int_equal(gait_kin_markers_calibrate(k, c9, &e), GAIT_ENODATA);
    assert_non_null(strstr(e.msg, "cluster"));
    assert_int_equal(gait_kin_markers_solve(k, x9, 0.0, &f9), GAIT_ESTATE);
    assert_int_equal(gait_kin_markers_calibrate(k, NULL, &e), GAIT_EINVAL);
    gait_trial_free(c9);
    gait_kin_markers_cleanup(k);
    k = NULL;
    /* a knee that the shank cluster swings about: SCoRE finds the point
     * (the independent source: the construction), stream = batch */
    static const double knee[3] = {0.02, 0.1, 0.5};
    gait_trial *ok = kin_synth_osim_knee(knee, 60);
    assert_non_null(ok);
    marker_stream_vs_batch(ok, NULL, "OpenSim clusters, functional knee");
    assert_int_equal(gait_kin_markers_setup(&k, kin_synth_osim_labels, KIN_SYNTH_OSIM_N, 100.0,
                                            NULL, &e), GAIT_OK);
    assert_int_equal(gait_kin_markers_calibrate(k, ok, &e), GAIT_OK);
    assert_int_equal(gait_kin_markers_centres(k)->knee[0], GAIT_CENTRE_FUNCTIONAL);
    assert_int_equal(gait_kin_markers_centres(k)->knee[1], GAIT_CENTRE_MARKER);
    assert_int_equal(gait_kin_markers_centres(k)->ankle[0], GAIT_CENTRE_MARKER);
    double worst = 0;
    for (size_t f = 0; f < 60; f++) {
        gait_kin_frame kf;
        assert_int_equal(gait_kin_markers_solve(k, gait_trial_point(ok, f, 0), 0.0, &kf), GAIT_OK);
        for (int a = 0; a < 3; a++)
            worst = fmax(worst, fabs(kf.xyz[GAIT_JOINT_KNEE_L][a] - knee[a]));
    }
    printf("functional knee of a stream: within %.2g m of the true centre\n", worst);
    assert_true(worst < 1e-5);
    /* clusters that do not turn against each other (a walker standing
     * still, carried along 1 cm a frame): refused, where the fit was the
     * regularisation's point; so is a knee that turns 5 deg */
    double *ox = gait_trial_xyz(ok);
    const size_t onp = KIN_SYNTH_OSIM_N;
    for (size_t f = 1; f < 60; f++)
        for (size_t m = 0; m < onp; m++)
            for (int a = 0; a < 3; a++)
                ox[(f * onp + m) * 3 + (size_t)a] = ox[m * 3 + (size_t)a] + (a ? 0.0 : 0.01 * (double)f);
    assert_int_equal(gait_kin_markers_calibrate(k, ok, &e), GAIT_ENODATA);
    assert_int_equal(gait_kin_markers_centres(k)->knee[0], GAIT_CENTRE_FUNCTIONAL); /* k unchanged */
    gait_trial_free(ok);
    ok = kin_synth_osim_knee(knee, 60);
    assert_non_null(ok);
    ox = gait_trial_xyz(ok);
    for (size_t f = 0; f < 60; f++) {
        /* the shank markers turned by 5 deg at most about y through the knee */
        double th = 5.0 * M_PI / 180.0 * sin(2.0 * M_PI * (double)f / 30.0);
        for (size_t m = 6; m < 9; m++) {
            double *q = ox + (f * onp + m) * 3;
            const double *r = gait_trial_point(ok, 0, m); /* frame 0's, turned */
            double dx = r[0] - knee[0], dz = r[2] - knee[2];
            q[0] = knee[0] + cos(th) * dx + sin(th) * dz;
            q[1] = r[1];
            q[2] = knee[2] - sin(th) * dx + cos(th) * dz;
        }
    }
    assert_int_equal(gait_kin_markers_calibrate(k, ok, &e), GAIT_ENODATA);
    gait_kin_markers_cleanup(k);
    k = NULL;
    gait_trial_free(ok);
    const char *junk[] = {"A", "B", "C"};
    assert_int_equal(gait_kin_markers_setup(&k, junk, 3, 100.0, NULL, &e), GAIT_ENOTFOUND);
    assert_non_null(strstr(e.msg, "marker set"));
    assert_int_equal(gait_kin_markers_setup(&k, junk, 0, 100.0, NULL, &e), GAIT_EINVAL);
    assert_int_equal(gait_kin_markers_setup(&k, lab, np, 0.0, NULL, &e), GAIT_EINVAL);
    assert_null(k);
    gait_kin_markers_cleanup(NULL);
    assert_int_equal(gait_kin_markers_solve(NULL, x, 0, NULL), GAIT_EINVAL);
    gait_trial_free(t);

    /* a Kinect body's joints are copied */
    const char *kin[] = {"FootL", "AnkleL", "KneeL", "HipL", "FootR", "AnkleR", "KneeR", "HipR",
                         "SpineBase", "Neck"};
    assert_int_equal(gait_trial_create(&t, 5, 10, 30.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 10; i++)
        gait_trial_set_label(t, i, kin[i], NULL);
    x = gait_trial_xyz(t);
    for (size_t i = 0; i < 5 * 10 * 3; i++)
        x[i] = i % 7 == 3 ? NAN : 0.01 * (double)i;
    marker_stream_vs_batch(t, NULL, "Kinect joints");
    gait_trial_free(t);

    /* real Plug-in Gait recordings (their PROCESSING measurements given
     * to both as options, since a stream has no trial to read them from) */
    const char *data = getenv("GAIT_DATA");
    if (!data || !*data) {
        printf("GAIT_DATA not set: marker streams of the C3D recordings not checked\n");
        return;
    }
    const char *files[] = {"c3d/gait-pig.c3d", "c3d/gait-pig-nz.c3d", "c3d/gait-raw.c3d"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", data, files[i]);
        if (gait_trial_read(path, &t, &e) != GAIT_OK)
            fail_msg("%s: %s", path, e.msg);
        gait_trial_measures tm;
        gait_trial_measures_get(t, &tm);
        gait_kin_options_default(&o);
        for (int s = 0; s < 2; s++) {
            o.leg_length_m[s] = tm.leg_length_m[s];
            o.knee_width_m[s] = tm.knee_width_m[s];
            o.ankle_width_m[s] = tm.ankle_width_m[s];
        }
        if (isfinite(tm.marker_diameter_m))
            o.marker_radius_m = 0.5 * tm.marker_diameter_m;
        marker_stream_vs_batch(t, &o, files[i]);
        /* no functional centres in Plug-in Gait */
        const char **lb = calloc(gait_trial_n_points(t), sizeof *lb);
        assert_non_null(lb);
        for (size_t m = 0; m < gait_trial_n_points(t); m++)
            lb[m] = gait_trial_label(t, m);
        assert_int_equal(gait_kin_markers_setup(&k, lb, gait_trial_n_points(t),
                                                gait_trial_rate(t), &o, &e), GAIT_OK);
        assert_int_equal(gait_kin_markers_calibrate(k, t, &e), GAIT_EINVAL);
        gait_kin_markers_cleanup(k);
        k = NULL;
        free(lb);
        gait_trial_free(t);
    }
    /* OpenSim's subject01 walk: knee and ankle by SCoRE over the clusters
     * (the walk has no knee or ankle markers), calibrated on the walk */
    char path[4096];
    snprintf(path, sizeof path, "%s/opensim/subject01_walk.trc", data);
    if (gait_trial_read(path, &t, &e) != GAIT_OK)
        fail_msg("%s: %s", path, e.msg);
    gait_kin_options_default(&o);
    marker_stream_vs_batch(t, &o, "OpenSim subject01, functional knee and ankle");
    gait_trial_free(t);
}

/* Plug-in Gait's chord function, by construction: a knee centre J, the
 * lateral marker M at d from it with the angle P-J-M right, a wand W in
 * the plane; kin_chord must give J back, and the pipeline too, from the
 * widths on the trial (PROCESSING) or in the options. */
static void v3(double *r, const double *a, double s, const double *b)
{
    for (int k = 0; k < 3; k++)
        r[k] = a[k] + s * b[k];
}

static void test_chord(void **state)
{
    (void)state;
    const double P[3] = {0.01, 0.09, 0.92}, J[3] = {0.05, 0.085, 0.51};
    double ax[3], e[3] = {0.25, 1.0, 0.0}, tmp[3];
    v3(ax, P, -1.0, J);
    double L = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int k = 0; k < 3; k++)
        ax[k] /= L;
    /* e: lateral and 14 deg forward (a rotated thigh), orthogonal to P - J */
    double dd = e[0] * ax[0] + e[1] * ax[1] + e[2] * ax[2];
    v3(e, e, -dd, ax);
    double ne = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    for (int k = 0; k < 3; k++)
        e[k] /= ne;
    const double d = 0.5 * 0.104 + 0.007;
    double M[3], W[3], out[3] = {7, 7, 7};
    v3(M, J, d, e);
    v3(tmp, M, 0.12, ax);
    v3(W, tmp, 0.05, e); /* a wand 5 cm out, 12 cm up the thigh */
    const double medial[3] = {0.0, -1.0, 0.0};
    assert_int_equal(kin_chord(P, M, W, d, medial, NULL, out), 0);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(out[k] - J[k]) < 1e-12);
    /* the other side of the P-M line is the lateral solution */
    const double lateral[3] = {0.0, 1.0, 0.0};
    assert_int_equal(kin_chord(P, M, W, d, lateral, NULL, out), 0);
    assert_true(fabs(out[1] - J[1]) > 0.05);
    /* no solution (d beyond |P - M|), a wand on the P-M line, NaN: -1,
     * the output untouched */
    double keep[3] = {1, 2, 3};
    assert_int_equal(kin_chord(P, M, W, 2.0, medial, NULL, keep), -1);
    double pm[3];
    v3(pm, P, -1.0, M);
    v3(tmp, M, 0.3, pm);
    assert_int_equal(kin_chord(P, M, tmp, d, medial, NULL, keep), -1);
    tmp[0] = NAN;
    assert_int_equal(kin_chord(P, M, tmp, d, medial, NULL, keep), -1);
    assert_true(keep[0] == 1 && keep[1] == 2 && keep[2] == 3);

    /* the pipeline: a Plug-in Gait set with wands, the pelvis of
     * test_markerset; the true knee centre 0.4 m below the left hip */
    const char *lab[] = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK",
                         "LTHI", "RTHI", "LTIB", "RTIB"};
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, 2, 12, 100.0, NULL), GAIT_OK);
    for (size_t i = 0; i < 12; i++)
        gait_trial_set_label(t, i, lab[i], NULL);
    const double pel[4][3] = {{0.1, 0.125, 1.0}, {0.1, -0.125, 1.0}, {-0.06, 0.05, 1.0}, {-0.06, -0.05, 1.0}};
    double PW = 250, PD = 160;
    const double hip[3] = {0.1 + (-0.24 * PD - 9.9) / 1000, (0.33 * PW + 7.3) / 1000,
                           1.0 + (-0.30 * PW - 10.9) / 1000};
    const double kjc[3] = {hip[0] + 0.05, hip[1] - 0.01, hip[2] - 0.40};
    double ax2[3], e2[3] = {0.25, 1.0, 0.0};
    v3(ax2, hip, -1.0, kjc);
    double L2 = sqrt(ax2[0] * ax2[0] + ax2[1] * ax2[1] + ax2[2] * ax2[2]);
    for (int k = 0; k < 3; k++)
        ax2[k] /= L2;
    dd = e2[0] * ax2[0] + e2[1] * ax2[1] + e2[2] * ax2[2];
    v3(e2, e2, -dd, ax2);
    ne = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
    for (int k = 0; k < 3; k++)
        e2[k] /= ne;
    const double kw = 0.104, mr = 0.007;
    double kne[3], thi[3];
    v3(kne, kjc, 0.5 * kw + mr, e2);
    v3(tmp, kne, 0.12, ax2);
    v3(thi, tmp, 0.05, e2);
    double *x = gait_trial_xyz(t);
    for (size_t f = 0; f < 2; f++) {
        for (size_t m = 0; m < 4; m++)
            memcpy(x + (f * 12 + m) * 3, pel[m], sizeof pel[m]);
        memcpy(x + (f * 12 + 4) * 3, kne, sizeof kne);
        memcpy(x + (f * 12 + 8) * 3, thi, sizeof thi);
        const double ank[3] = {kjc[0], kjc[1] + 0.04, kjc[2] - 0.40};
        memcpy(x + (f * 12 + 6) * 3, ank, sizeof ank);
    }
    gait_kin_joints *j;
    /* no width: the knee centre is the KNE marker */
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    const double *kl = j->xyz + GAIT_JOINT_KNEE_L * 3;
    for (int k = 0; k < 3; k++)
        assert_true(fabs(kl[k] - kne[k]) < 1e-12);
    gait_kin_joints_free(j);
    /* the width on the trial (as a C3D's PROCESSING:LKneeWidth gives it) */
    gait_trial_measures ms;
    gait_trial_measures_unknown(&ms);
    ms.knee_width_m[0] = kw;
    ms.marker_diameter_m = 2 * mr;
    gait_trial_set_measures(t, &ms);
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    kl = j->xyz + GAIT_JOINT_KNEE_L * 3;
    for (int k = 0; k < 3; k++)
        assert_true(fabs(kl[k] - kjc[k]) < 1e-12);
    /* the hip stays Harrington's (no measured leg lengths) */
    assert_true(fabs(j->xyz[GAIT_JOINT_HIP_L * 3 + 1] - hip[1]) < 1e-12);
    gait_kin_joints_free(j);
    /* the options win over the trial: a 2 cm wider knee moves the centre
     * 1 cm further from KNE */
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.knee_width_m[0] = kw + 0.02;
    assert_int_equal(gait_kin_joints_from_trial(t, &o, &j, NULL), GAIT_OK);
    kl = j->xyz + GAIT_JOINT_KNEE_L * 3;
    double dk = sqrt((kl[0] - kne[0]) * (kl[0] - kne[0]) + (kl[1] - kne[1]) * (kl[1] - kne[1]) +
                     (kl[2] - kne[2]) * (kl[2] - kne[2]));
    assert_true(fabs(dk - (0.5 * (kw + 0.02) + mr)) < 1e-12);
    gait_kin_joints_free(j);
    /* measured leg lengths: Plug-in Gait's Davis hip under GAIT_HJC_AUTO,
     * x = C cos(th) sin(be) - (xdis + mr) cos(be), as in hjc_local */
    ms.leg_length_m[0] = ms.leg_length_m[1] = 0.86;
    gait_trial_set_measures(t, &ms);
    assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
    double C = 0.115 * 0.86 - 0.0153, xdis = 0.1288 * 0.86 - 0.04856;
    double hx = 0.1 + C * cos(0.5) * sin(0.314) - (xdis + mr) * cos(0.314);
    double hy = 0.125 - C * sin(0.5);
    assert_true(fabs(j->xyz[GAIT_JOINT_HIP_L * 3] - hx) < 1e-12);
    assert_true(fabs(j->xyz[GAIT_JOINT_HIP_L * 3 + 1] - hy) < 1e-12);
    gait_kin_joints_free(j);
    /* Hara et al. 2016 (opt-in), per side from its own leg length, mm from
     * the mid-ASIS (0.1, 0, 1.0) of this level pelvis: x = 11 - 0.063 LL
     * less the marker radius and a 2 mm base plate, y = +-(8 + 0.086 LL),
     * z = -9 - 0.078 LL (the paper's equations, written out here) */
    ms.leg_length_m[1] = 0.90;
    gait_trial_set_measures(t, &ms);
    o.hjc = GAIT_HJC_HARA;
    o.knee_width_m[0] = NAN;
    assert_int_equal(gait_kin_joints_from_trial(t, &o, &j, NULL), GAIT_OK);
    assert_int_equal(j->centres.hip, GAIT_HJC_HARA);
    for (int s = 0; s < 2; s++) {
        const double LL = s ? 900.0 : 860.0, sg = s ? -1.0 : 1.0;
        const double want[3] = {0.1 + (11.0 - 0.063 * LL - 7.0 - 2.0) / 1000.0, sg * (8.0 + 0.086 * LL) / 1000.0,
                                1.0 + (-9.0 - 0.078 * LL) / 1000.0};
        const double *h = j->xyz + (s ? GAIT_JOINT_HIP_R : GAIT_JOINT_HIP_L) * 3;
        for (int k = 0; k < 3; k++)
            assert_true(fabs(h[k] - want[k]) < 1e-12);
        assert_true(j->centres.leg_measured[s] && fabs(j->centres.leg_length_m[s] - LL / 1000.0) < 1e-12);
    }
    gait_kin_joints_free(j);
    gait_trial_free(t);
}

/* Foot flat without heel points: the synthetic walker's foot only
 * translates, its ankle->toe line 0.07 m down over 0.17 m throughout
 * (kin_synth.c); levelled at mid-stance it lies at 0 deg, so every ankle
 * angle rises by atan2(0.07, 0.17) against the unlevelled run. */
static void test_foot_flat(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    gait_kin_joints *j = synth_joints(&p);
    double *heel = malloc(j->n_frames * 6 * sizeof *heel);
    assert_non_null(heel);
    for (size_t f = 0; f < j->n_frames; f++)
        for (int s = 0; s < 2; s++) {
            double *h = j->xyz + (f * GAIT_JOINT_COUNT + (s ? GAIT_JOINT_HEEL_R : GAIT_JOINT_HEEL_L)) * 3;
            memcpy(heel + (f * 2 + (size_t)s) * 3, h, 3 * sizeof *h);
            h[0] = h[1] = h[2] = NAN; /* no heel points */
        }
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1; /* y up, as built: no estimated tilt of the frame */
    o.up_sign = 1;
    gait_kin_result *r0, *r1;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r0, NULL), GAIT_OK);
    o.foot_flat = 1;
    o.foot_offset_deg[0] = o.foot_offset_deg[1] = 5.0; /* unused when levelled */
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r1, NULL), GAIT_OK);
    size_t n = gait_kin_result_n_strides(r0);
    assert_true(n >= 4);
    assert_int_equal(gait_kin_result_n_strides(r1), n);
    const double want = atan2(0.07, 0.17) * 180.0 / M_PI;
    double worst = 0.0;
    for (size_t i = 0; i < n; i++) {
        const gait_stride *a = gait_kin_result_stride(r0, i), *b = gait_kin_result_stride(r1, i);
        assert_true(!(a->quality.flags & GAIT_STRIDE_FOOT_FLAT));
        assert_true(b->quality.flags & GAIT_STRIDE_FOOT_FLAT);
        for (int g = GAIT_ANGLE_ANKLE_L; g < GAIT_ANGLE_COUNT; g += 3)
            for (int k = 0; k < GAIT_STRIDE_POINTS; k++)
                worst = fmax(worst, fabs(b->joint_deg[g][k] - a->joint_deg[g][k] - want));
        for (int k = 0; k < GAIT_STRIDE_POINTS; k++)
            assert_true(fabs(b->segment_deg[GAIT_SEG_FOOT_L][k]) < 1e-9);
    }
    printf("foot flat: ankle angles %.6f deg above the unlevelled (want %.6f), worst %.3g\n",
           want + worst, want, worst);
    assert_true(worst < 1e-9);
    gait_kin_result_free(r0);
    gait_kin_result_free(r1);
    /* with heel points the option changes nothing */
    for (size_t f = 0; f < j->n_frames; f++)
        for (int s = 0; s < 2; s++)
            memcpy(j->xyz + (f * GAIT_JOINT_COUNT + (s ? GAIT_JOINT_HEEL_R : GAIT_JOINT_HEEL_L)) * 3,
                   heel + (f * 2 + (size_t)s) * 3, 3 * sizeof *heel);
    free(heel);
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r1, NULL), GAIT_OK);
    assert_true(!(gait_kin_result_stride(r1, 0)->quality.flags & GAIT_STRIDE_FOOT_FLAT));
    gait_kin_result_free(r1);
    gait_kin_joints_free(j);
}

/* ---- streaming ------------------------------------------------------------------- */

static void compare_stream_batch(const kin_synth *p, gait_kin_joints *j, int check_alloc,
                                 int per_analysis)
{
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_kin_result *r;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r, NULL), GAIT_OK);
    gait_kin_stream *s;
    assert_int_equal(gait_kin_stream_create(&s, &o, p->rate_hz, 0.0, NULL), GAIT_OK);
    assert_int_equal(gait_kin_stream_set_strides_per_analysis(s, per_analysis, NULL), GAIT_OK);
    gait_stride *out = malloc(4 * sizeof *out);
    gait_stride *got = malloc(64 * sizeof *got);
    size_t ng = 0, n;
    gait_kin_frame fr;
    if (check_alloc && alloc_count_available())
        alloc_count_arm();
    for (size_t f = 0; f < j->n_frames; f++) {
        gait_kin_joints_frame(j, f, &fr);
        assert_int_equal(gait_kin_stream_push(s, &fr, out, 4, &n, NULL), GAIT_OK);
        for (size_t k = 0; k < n && ng < 64; k++)
            got[ng++] = out[k];
    }
    if (check_alloc && alloc_count_available()) {
        long na = alloc_count_disarm();
        assert_int_equal(na, 0);
    } else if (check_alloc) {
        print_message("allocation count unavailable (sanitizer): check skipped\n");
    }
    do {
        assert_int_equal(gait_kin_stream_flush(s, out, 4, &n, NULL), GAIT_OK);
        for (size_t k = 0; k < n && ng < 64; k++)
            got[ng++] = out[k];
    } while (n > 0);
    size_t nb = gait_kin_result_n_strides(r);
    assert_int_equal(ng, nb);
    double worst = 0;
    for (size_t i = 0; i < nb; i++) {
        const gait_stride *b = gait_kin_result_stride(r, i);
        const gait_stride *g = NULL;
        for (size_t k = 0; k < ng; k++)
            if (got[k].side == b->side && got[k].start_frame == b->start_frame)
                g = &got[k];
        assert_non_null(g);
        assert_int_equal(g->end_frame, b->end_frame);
        assert_true(fabs(g->foot_off - b->foot_off) < 1e-9 || (isnan(g->foot_off) && isnan(b->foot_off)));
        for (int a = 0; a < GAIT_ANGLE_COUNT; a++)
            for (int q = 0; q < GAIT_STRIDE_POINTS; q++) {
                double d = fabs(g->joint_deg[a][q] - b->joint_deg[a][q]);
                if (d > worst)
                    worst = d;
            }
    }
    print_message("stream vs batch: %zu strides, worst joint angle difference %.3g deg\n", nb, worst);
    assert_true(worst < 1e-2);
    assert_int_equal(gait_kin_stream_n_strides(s), ng);
    free(out);
    free(got);
    gait_kin_stream_free(s);
    gait_kin_result_free(r);
}

static void test_stream_matches_batch(void **state)
{
    (void)state;
    unsigned long long seed = 3;
    for (int trial = 0; trial < 4; trial++) {
        kin_synth p;
        kin_synth_default(&p);
        random_rotation(&seed, p.R);
        p.rate_hz = trial % 2 ? 30.0 : 100.0;
        p.n_frames = (size_t)(12.0 * p.rate_hz);
        /* trials 2, 3: two strides per analysis */
        p.noise_m = 0.003;
        p.seed = seed;
        gait_kin_joints *j = synth_joints(&p);
        compare_stream_batch(&p, j, trial == 0, 1 + trial / 2);
        gait_kin_joints_free(j);
    }
    /* a tracker jump (the whole body 1 m along x from frame 600 on, over
     * the 0.15 m a frame can move): the pair of strikes across it is no
     * stride in either, the strides on both sides of it are the same */
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 1400;
    p.noise_m = 0.003;
    gait_kin_joints *j = synth_joints(&p);
    for (size_t f = 600; f < j->n_frames; f++)
        for (int q = 0; q < GAIT_JOINT_COUNT; q++)
            j->xyz[(f * GAIT_JOINT_COUNT + (size_t)q) * 3] += 1.0;
    compare_stream_batch(&p, j, 0, 1);
    gait_kin_joints_free(j);
}

/* The pelvis axis beside a measured trunk (a full-body set with pelvis
 * markers): the synthetic walker's pelvis tilted 12 deg anteriorly (its
 * axis leaning forward), the neck where it was (0.03 m ahead of the
 * pelvis over 0.52 m: a 3.30 deg forward lean). Pelvic tilt +12 deg; hip
 * flexion against the pelvis, thigh - theta_pelvis, exceeds the one
 * against the trunk by 12 - atan(0.03 / 0.52) deg; the trunk unchanged;
 * the stream the batch's. */
static void test_pelvis_axis(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 700;
    gait_kin_joints *j = synth_joints(&p);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    gait_kin_result *r0, *r1;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r0, NULL), GAIT_OK);
    const double a = 12.0 * M_PI / 180.0;
    for (size_t f = 0; f < j->n_frames; f++) {
        const double *pc = j->xyz + (f * GAIT_JOINT_COUNT + GAIT_JOINT_PELVIS) * 3;
        double *pu = j->xyz + (f * GAIT_JOINT_COUNT + GAIT_JOINT_PELVIS_UP) * 3;
        pu[0] = pc[0] + 0.5 * sin(a);
        pu[1] = pc[1] + 0.5 * cos(a);
        pu[2] = pc[2];
    }
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r1, NULL), GAIT_OK);
    size_t n = gait_kin_result_n_strides(r0);
    assert_true(n >= 4);
    assert_int_equal(gait_kin_result_n_strides(r1), n);
    const double want = 12.0 - atan2(0.03, 0.52) * 180.0 / M_PI;
    double worst = 0.0, worst_tilt = 0.0, worst_trunk = 0.0;
    for (size_t i = 0; i < n; i++) {
        const gait_stride *s0 = gait_kin_result_stride(r0, i), *s1 = gait_kin_result_stride(r1, i);
        assert_true(!(s0->quality.flags & (GAIT_STRIDE_HIP_PELVIS | GAIT_STRIDE_PELVIS_TILT)));
        assert_true((s1->quality.flags & GAIT_STRIDE_HIP_PELVIS) &&
                    (s1->quality.flags & GAIT_STRIDE_PELVIS_TILT) &&
                    !(s1->quality.flags & GAIT_STRIDE_NO_TRUNK));
        for (int k = 0; k < GAIT_STRIDE_POINTS; k++) {
            for (int g = GAIT_ANGLE_HIP_L; g < GAIT_ANGLE_COUNT; g += 3)
                worst = fmax(worst, fabs(s1->joint_deg[g][k] - s0->joint_deg[g][k] - want));
            worst_tilt = fmax(worst_tilt, fabs(s1->pelvis_tilt_deg[k] - 12.0));
            worst_trunk = fmax(worst_trunk, fabs(s1->segment_deg[GAIT_KIN_SEG_TRUNK][k] -
                                                 s0->segment_deg[GAIT_KIN_SEG_TRUNK][k]));
        }
    }
    print_message("pelvis axis: hip %.6f deg above the trunk's (want %.6f), tilt within %.2g of "
                  "12 deg\n", want + worst, want, worst_tilt);
    assert_true(worst < 1e-9 && worst_tilt < 1e-9 && worst_trunk == 0.0);
    /* and the pelvis axis for the hip power */
    assert_non_null(gait_kin_result_pelvis_axis(r1));
    assert_null(gait_kin_result_pelvis_axis(r0));
    gait_kin_result_free(r0);
    gait_kin_result_free(r1);
    compare_stream_batch(&p, j, 1, 1);
    gait_kin_joints_free(j);
}

static void test_stream_errors(void **state)
{
    (void)state;
    gait_kin_stream *s = NULL;
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_error e;
    assert_int_equal(gait_kin_stream_create(&s, &o, 0.0, 0.0, &e), GAIT_EINVAL);
    assert_int_equal(gait_kin_stream_create(&s, &o, 100.0, 2.0, &e), GAIT_EINVAL);
    assert_non_null(strstr(e.msg, "buffer"));
    /* the lowest rate the low-pass allows, exclusive: the streams at it
     * and just above (a cut-off of 6 Hz by default, 4 Hz, none) */
    double cuts[3] = { o.cutoff_hz, 4.0, 0.0 };
    for (int c = 0; c < 3; c++) {
        gait_kin_options oc = o;
        oc.cutoff_hz = cuts[c];
        double lo = gait_kin_stream_min_rate_hz(&oc);
        assert_true(lo == (cuts[c] > 0 ? 2.0 * cuts[c] : 0.0));
        if (lo > 0) {
            assert_int_equal(gait_kin_stream_create(&s, &oc, lo, 0.0, &e), GAIT_EINVAL);
            assert_null(s);
            assert_int_equal(gait_kin_stream_create(&s, &oc, 0.5 * lo, 0.0, &e), GAIT_EINVAL);
        }
        assert_int_equal(gait_kin_stream_create(&s, &oc, nextafter(lo, INFINITY) + (lo ? 0 : 1),
                                                0.0, &e), GAIT_OK);
        gait_kin_stream_free(s);
        s = NULL;
    }
    assert_true(gait_kin_stream_min_rate_hz(NULL) == 12.0);
    o.events = GAIT_EVENTS_FORCE;
    assert_int_equal(gait_kin_stream_create(&s, &o, 100.0, 0.0, &e), GAIT_EUNSUPPORTED);
    assert_null(s);
    gait_kin_stream_free(NULL);
    gait_kin_result_free(NULL);
    gait_kin_joints_free(NULL);
    /* invalid joints are counted */
    gait_kin_options_default(&o);
    assert_int_equal(gait_kin_stream_create(&s, &o, 100.0, 0.0, NULL), GAIT_OK);
    gait_kin_frame f;
    memset(&f, 0, sizeof f);
    f.valid = 0x3u;
    size_t n;
    assert_int_equal(gait_kin_stream_push(s, &f, NULL, 0, &n, NULL), GAIT_OK);
    assert_int_equal(gait_kin_stream_n_invalid(s), GAIT_JOINT_COUNT - 2);
    assert_int_equal(gait_kin_stream_n_frames(s), 1);
    gait_kin_stream_reset(s);
    assert_int_equal(gait_kin_stream_n_frames(s), 0);
    /* a pause in the timestamps (2 s) restarts the analysis: no stride
     * spans it, strides come on both sides of it */
    kin_synth p;
    kin_synth_default(&p);
    p.n_frames = 1200;
    gait_kin_joints *j = synth_joints(&p);
    gait_stride *out = malloc(4 * sizeof *out);
    size_t before = 0, after = 0, across = 0;
    for (size_t i = 0; i < j->n_frames; i++) {
        gait_kin_joints_frame(j, i, &f);
        if (i >= 600)
            f.time_s += 2.0;
        assert_int_equal(gait_kin_stream_push(s, &f, out, 4, &n, NULL), GAIT_OK);
        for (size_t k = 0; k < n; k++) {
            before += out[k].end_frame < 600;
            after += out[k].start_frame >= 600;
            across += out[k].start_frame < 600 && out[k].end_frame >= 600;
        }
    }
    assert_int_equal(gait_kin_stream_flush(s, out, 4, &n, NULL), GAIT_OK);
    for (size_t k = 0; k < n; k++) {
        before += out[k].end_frame < 600;
        after += out[k].start_frame >= 600;
        across += out[k].start_frame < 600 && out[k].end_frame >= 600;
    }
    assert_true(before >= 6 && after >= 6);
    assert_int_equal(across, 0);
    free(out);
    gait_kin_joints_free(j);
    gait_kin_stream_free(s);
}

/* Streams sharing one scratch, their pushes interleaved (two walkers at 100
 * and 30 Hz): the strides of streams with their own buffers, bit for bit
 * (the reference is the own-buffer stream, itself checked against the
 * batch above); no allocation per push; the misuses are errors. */
static void test_stream_shared_scratch(void **state)
{
    (void)state;
    enum { NS = 2, MAXS = 64 };
    gait_kin_options o;
    gait_kin_options_default(&o);
    gait_kin_joints *j[NS];
    gait_kin_stream *own[NS], *sh[NS];
    gait_stride *got[2][NS];
    size_t ng[2][NS] = {{0}};
    unsigned long long seed = 11;
    size_t longest = 0;
    gait_kin_scratch *ws;
    assert_int_equal(gait_kin_scratch_create(&ws, 10, NULL), GAIT_OK);
    for (int k = 0; k < NS; k++) {
        kin_synth p;
        kin_synth_default(&p);
        random_rotation(&seed, p.R);
        p.rate_hz = k ? 30.0 : 100.0;
        p.n_frames = (size_t)(12.0 * p.rate_hz);
        p.noise_m = 0.003;
        p.seed = seed + (unsigned long long)k;
        j[k] = synth_joints(&p);
        if (j[k]->n_frames > longest)
            longest = j[k]->n_frames;
        assert_int_equal(gait_kin_stream_create(&own[k], &o, p.rate_hz, 0.0, NULL), GAIT_OK);
        assert_int_equal(gait_kin_stream_create_shared(&sh[k], &o, p.rate_hz, 0.0, NULL),
                         GAIT_OK);
        got[0][k] = malloc(MAXS * sizeof(gait_stride));
        got[1][k] = malloc(MAXS * sizeof(gait_stride));
    }
    gait_stride *out = malloc(4 * sizeof *out);
    gait_kin_frame fr;
    size_t n;
    gait_error e;
    /* too small, and no scratch at all: errors, nothing pushed */
    gait_kin_joints_frame(j[0], 0, &fr);
    assert_int_equal(gait_kin_stream_push_ws(sh[0], ws, &fr, out, 4, &n, &e), GAIT_ERANGE);
    assert_non_null(strstr(e.msg, "scratch"));
    assert_int_equal(gait_kin_stream_push(sh[0], &fr, out, 4, &n, &e), GAIT_EINVAL);
    assert_int_equal(gait_kin_stream_n_frames(sh[0]), 0);
    for (int k = 0; k < NS; k++)
        assert_int_equal(gait_kin_scratch_reserve(ws, gait_kin_stream_window_frames(sh[k]), NULL),
                         GAIT_OK);
    if (alloc_count_available())
        alloc_count_arm();
    for (size_t f = 0; f < longest; f++)
        for (int k = 0; k < NS; k++) {
            if (f >= j[k]->n_frames)
                continue;
            gait_kin_joints_frame(j[k], f, &fr);
            for (int v = 0; v < 2; v++) {
                gait_kin_stream *s = v ? sh[k] : own[k];
                assert_int_equal(gait_kin_stream_push_ws(s, v ? ws : NULL, &fr, out, 4, &n, NULL),
                                 GAIT_OK);
                for (size_t q = 0; q < n && ng[v][k] < MAXS; q++)
                    got[v][k][ng[v][k]++] = out[q];
            }
        }
    if (alloc_count_available())
        assert_int_equal(alloc_count_disarm(), 0);
    for (int k = 0; k < NS; k++) {
        for (int v = 0; v < 2; v++)
            do {
                assert_int_equal(gait_kin_stream_flush_ws(v ? sh[k] : own[k], v ? ws : NULL, out,
                                                          4, &n, NULL),
                                 GAIT_OK);
                for (size_t q = 0; q < n && ng[v][k] < MAXS; q++)
                    got[v][k][ng[v][k]++] = out[q];
            } while (n > 0);
        assert_true(ng[0][k] >= 10);
        assert_int_equal(ng[1][k], ng[0][k]);
        for (size_t i = 0; i < ng[0][k]; i++)
            assert_memory_equal(&got[1][k][i], &got[0][k][i], sizeof(gait_stride));
        gait_kin_stream_free(own[k]);
        gait_kin_stream_free(sh[k]);
        gait_kin_joints_free(j[k]);
        free(got[0][k]);
        free(got[1][k]);
    }
    free(out);
    gait_kin_scratch_free(ws);
    gait_kin_scratch_free(NULL);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The stride's segment length (median over its frames, by selection)
 * against a sorted-copy median, on random strides with NaN frames, ties
 * and every size from 0 to GAIT_STRIDE_MAX_RAW. */
static void test_segment_length_median(void **state)
{
    (void)state;
    static gait_stride s;
    static double ref[GAIT_STRIDE_MAX_RAW];
    unsigned seed = 7;
    for (size_t n = 0; n <= GAIT_STRIDE_MAX_RAW; n += (n < 12 ? 1 : 7)) {
        memset(&s, 0, sizeof s);
        s.n_raw = n;
        size_t m = 0;
        for (size_t i = 0; i < n; i++) {
            seed = seed * 1103515245u + 12345u;
            double r = (double)((seed >> 8) % 1000) / 1000.0;
            /* a few repeated values (ties), some missing frames */
            if (seed % 5 == 0)
                r = 0.25;
            s.raw_xy[i][GAIT_JOINT_HIP_L][0] = 0.0;
            s.raw_xy[i][GAIT_JOINT_HIP_L][1] = 1.0;
            s.raw_xy[i][GAIT_JOINT_KNEE_L][0] = 0.0;
            s.raw_xy[i][GAIT_JOINT_KNEE_L][1] = 1.0 - (0.3 + r);
            if (seed % 11 == 0)
                s.raw_xy[i][GAIT_JOINT_KNEE_L][1] = NAN;
            else
                ref[m++] = 0.3 + r;
        }
        double got = gait_stride_segment_length(&s, GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L);
        if (!m) {
            assert_true(isnan(got));
            continue;
        }
        qsort(ref, m, sizeof ref[0], cmp_double);
        double want = (m % 2) ? ref[m / 2] : 0.5 * (ref[m / 2 - 1] + ref[m / 2]);
        assert_true(fabs(got - want) <= 1e-12);
    }
}

/* Slow reference of a body dimension: every 3D distance of the frames in
 * which both joints are finite, sorted, the middle one(s); over at most
 * GAIT_BODY_DIMS_FRAMES frames first + floor(i n / m) of the range. */
static double ref_dim(const gait_kin_joints *j, size_t first, size_t n, int a, int b)
{
    double *v = malloc(n * sizeof *v);
    size_t m = 0, nm = n < GAIT_BODY_DIMS_FRAMES ? n : GAIT_BODY_DIMS_FRAMES;
    for (size_t i = 0; i < nm; i++) {
        size_t f = first + i * n / nm;
        const double *p = j->xyz + (f * GAIT_JOINT_COUNT + (size_t)a) * 3;
        const double *q = j->xyz + (f * GAIT_JOINT_COUNT + (size_t)b) * 3;
        double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]));
        if (isfinite(d))
            v[m++] = d;
    }
    qsort(v, m, sizeof v[0], cmp_double);
    double r = !m ? NAN : (m % 2) ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
    free(v);
    return r;
}

static void check_dims(const gait_body_dims *d, const gait_kin_joints *j, size_t first, size_t n)
{
    assert_int_equal(d->n_frames, n);
    const struct { double got; int a, b; } c[] = {
        { d->thigh_m[0], GAIT_JOINT_HIP_L, GAIT_JOINT_KNEE_L },
        { d->thigh_m[1], GAIT_JOINT_HIP_R, GAIT_JOINT_KNEE_R },
        { d->shank_m[0], GAIT_JOINT_KNEE_L, GAIT_JOINT_ANKLE_L },
        { d->shank_m[1], GAIT_JOINT_KNEE_R, GAIT_JOINT_ANKLE_R },
        { d->foot_m[0], GAIT_JOINT_ANKLE_L, GAIT_JOINT_TOE_L },
        { d->foot_m[1], GAIT_JOINT_ANKLE_R, GAIT_JOINT_TOE_R },
        { d->trunk_m, GAIT_JOINT_PELVIS, GAIT_JOINT_NECK },
        { d->hip_width_m, GAIT_JOINT_HIP_L, GAIT_JOINT_HIP_R },
        { d->shoulder_width_m, GAIT_JOINT_SHOULDER_L, GAIT_JOINT_SHOULDER_R },
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        double want = ref_dim(j, first, n, c[k].a, c[k].b);
        assert_true(isfinite(want));
        assert_true(fabs(c[k].got - want) <= 1e-12);
    }
}

/* Body dimensions of the strides (gait_body_dims): the batch over the
 * whole trial, the stream over its buffer when the stride came out, each
 * against the slow reference; a tracker that puts the left knee 0.4 m off
 * in one frame of 37 and loses the right shoulder in one of 23 moves the
 * medians little. */
/* A declared vertical the body contradicts (a Z-up lab's TRC, read Y-up
 * by the format's convention; a C3D whose axes were written upside down):
 * the joints take the lab axis nearest the ankles-to-pelvis direction; a
 * consistent declaration is kept, and a body tilted between lab axes
 * leaves the vertical to be inferred. */
static void test_up_contradicted(void **state)
{
    (void)state;
    const char *lab[] = {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK"};
    const double p[8][3] = {{0.1, 0.125, 1.0}, {0.1, -0.125, 1.0}, {-0.06, 0.05, 1.0},
                            {-0.06, -0.05, 1.0}, {0.05, 0.1, 0.5}, {0.05, -0.1, 0.5},
                            {0.0, 0.1, 0.08}, {0.0, -0.1, 0.08}};
    static const int decl[4][2] = {{1, 1}, {2, -1}, {2, 1}, {-1, 0}};
    static const int want[4][3] = {{2, 1, 1}, {2, 1, 1}, {2, 1, 0}, {-1, 0, 0}};
    for (int tilt = 0; tilt < 2; tilt++)
        for (int c = 0; c < 4; c++) {
            gait_trial *t;
            assert_int_equal(gait_trial_create(&t, 3, 8, 100.0, NULL), GAIT_OK);
            for (size_t i = 0; i < 8; i++) {
                gait_trial_set_label(t, i, lab[i], NULL);
                for (size_t f = 0; f < 3; f++) {
                    double *x = gait_trial_xyz(t) + (f * 8 + i) * 3;
                    memcpy(x, p[i], sizeof p[i]);
                    x[0] += 0.01 * (double)f;
                    if (tilt) { /* the lab turned 45 deg about x: no lab axis is vertical */
                        double y = x[1], z = x[2];
                        x[1] = (y - z) / sqrt(2.0);
                        x[2] = (y + z) / sqrt(2.0);
                    }
                }
            }
            gait_trial_set_up_axis(t, decl[c][0], decl[c][1]);
            gait_kin_joints *j;
            assert_int_equal(gait_kin_joints_from_trial(t, NULL, &j, NULL), GAIT_OK);
            if (!tilt) {
                assert_int_equal(j->up_axis, want[c][0]);
                assert_int_equal(j->up_sign, want[c][1]);
                assert_int_equal(j->up_contradicted, want[c][2]);
            } else if (c < 3) {
                /* the body 45 deg from +Z and from -Y: +Z declared is
                 * kept; +Y and -Z are contradicted, and no lab axis is
                 * near the body's vertical: inferred */
                assert_int_equal(j->up_contradicted, c < 2);
                assert_int_equal(j->up_axis, c < 2 ? -1 : 2);
            }
            gait_kin_joints_free(j);
            gait_trial_free(t);
        }
}

/* A capture system's StreamInfo (or the options) giving a wrong vertical:
 * the synthetic walker is y-up; told +Z (and -Y), batch and stream take
 * +Y, the strides are those of the right axis and carry
 * GAIT_STRIDE_UP_CONTRADICTED (gaitd says it once per stream). */
static void test_up_contradicted_stream(void **state)
{
    (void)state;
    kin_synth p;
    kin_synth_default(&p);
    gait_kin_joints *j = synth_joints(&p);
    gait_kin_options o;
    gait_kin_options_default(&o);
    o.up_axis = 1;
    o.up_sign = 1;
    gait_kin_result *r0;
    assert_int_equal(gait_kin_analyse_joints(j, &o, &r0, NULL), GAIT_OK);
    size_t n = gait_kin_result_n_strides(r0);
    assert_true(n >= 4);
    static const int wrong[2][2] = {{2, 1}, {1, -1}};
    for (int w = 0; w < 2; w++) {
        o.up_axis = wrong[w][0];
        o.up_sign = wrong[w][1];
        gait_kin_result *r1;
        assert_int_equal(gait_kin_analyse_joints(j, &o, &r1, NULL), GAIT_OK);
        assert_int_equal(gait_kin_result_n_strides(r1), n);
        for (size_t i = 0; i < n; i++) {
            const gait_stride *a = gait_kin_result_stride(r0, i), *b = gait_kin_result_stride(r1, i);
            assert_false(a->quality.flags & GAIT_STRIDE_UP_CONTRADICTED);
            assert_true(b->quality.flags & GAIT_STRIDE_UP_CONTRADICTED);
            assert_memory_equal(a->joint_deg, b->joint_deg, sizeof a->joint_deg);
        }
        gait_kin_result_free(r1);
        /* live: the first stride of the stream alike */
        gait_kin_stream *s;
        assert_int_equal(gait_kin_stream_create(&s, &o, p.rate_hz, 0.0, NULL), GAIT_OK);
        gait_stride out[4];
        size_t ng = 0, k;
        gait_kin_frame fr;
        for (size_t f = 0; f < j->n_frames && !ng; f++) {
            gait_kin_joints_frame(j, f, &fr);
            assert_int_equal(gait_kin_stream_push(s, &fr, out, 4, &k, NULL), GAIT_OK);
            ng += k;
        }
        assert_true(ng > 0 && (out[0].quality.flags & GAIT_STRIDE_UP_CONTRADICTED));
        gait_kin_stream_free(s);
    }
    gait_kin_result_free(r0);
    gait_kin_joints_free(j);
}

static void test_body_dims(void **state)
{
    (void)state;
    for (int trial = 0; trial < 2; trial++) {
        kin_synth p;
        kin_synth_default(&p);
        p.n_frames = trial ? 1400 : 500; /* the longer one wraps the stream's ring */
        p.noise_m = 0.004;
        gait_kin_joints *j = synth_joints(&p);
        gait_body_dims clean;
        assert_int_equal(gait_kin_joints_body_dims(j, 0, j->n_frames, &clean, NULL), GAIT_OK);
        for (size_t f = 0; f < j->n_frames; f++) {
            double *row = j->xyz + f * GAIT_JOINT_COUNT * 3;
            if (f % 37 == 5)
                row[3 * GAIT_JOINT_KNEE_L] += 0.4;
            if (f % 23 == 3)
                row[3 * GAIT_JOINT_SHOULDER_R + 1] = NAN;
        }
        gait_kin_options o;
        gait_kin_options_default(&o);
        gait_kin_result *r;
        assert_int_equal(gait_kin_analyse_joints(j, &o, &r, NULL), GAIT_OK);
        size_t nb = gait_kin_result_n_strides(r);
        assert_true(nb >= 3);
        for (size_t i = 0; i < nb; i++)
            check_dims(&gait_kin_result_stride(r, i)->dims, j, 0, j->n_frames);
        const gait_body_dims *bd = &gait_kin_result_stride(r, 0)->dims;
        assert_true(fabs(bd->thigh_m[0] - clean.thigh_m[0]) < 0.01);
        assert_true(fabs(bd->shoulder_width_m - clean.shoulder_width_m) < 0.005);
        gait_body_dims sd;
        gait_stride_body_dims(gait_kin_result_stride(r, 0), &sd);
        assert_true(sd.hip_width_m == bd->hip_width_m);
        gait_body_dims whole = *bd;
        const gait_body_dims *bd_whole = &whole;
        gait_kin_result_free(r);

        gait_kin_stream *s;
        assert_int_equal(gait_kin_stream_create(&s, &o, p.rate_hz, 0.0, NULL), GAIT_OK);
        size_t cap = gait_kin_stream_window_frames(s);
        assert_true(trial == 0 ? cap >= j->n_frames : cap < j->n_frames);
        gait_stride *out = malloc(4 * sizeof *out);
        gait_kin_frame fr;
        size_t n, ns = 0;
        for (size_t f = 0; f <= j->n_frames; f++) {
            int flush = f == j->n_frames;
            if (flush) {
                assert_int_equal(gait_kin_stream_flush(s, out, 4, &n, NULL), GAIT_OK);
            } else {
                gait_kin_joints_frame(j, f, &fr);
                assert_int_equal(gait_kin_stream_push(s, &fr, out, 4, &n, NULL), GAIT_OK);
            }
            size_t end = flush ? j->n_frames : f + 1, first = end > cap ? end - cap : 0;
            for (size_t k = 0; k < n; k++)
                check_dims(&out[k].dims, j, first, end - first);
            ns += n;
            /* what the next strides would carry: the same frames */
            if (flush || f % 97 == 50) {
                gait_body_dims now;
                size_t run = 0;
                assert_int_equal(gait_kin_stream_body_dims(s, &now, &run, NULL), GAIT_OK);
                assert_int_equal(run, end);
                check_dims(&now, j, first, end - first);
                size_t run2 = 0; /* the length alone */
                assert_int_equal(gait_kin_stream_body_dims(s, NULL, &run2, NULL), GAIT_OK);
                assert_int_equal(run2, end);
            }
        }
        assert_true(ns >= 3);
        /* at the end of a walk the buffer holds (its 6.5 s at most): the
         * batch's dimensions to the bit */
        if (trial == 0) {
            gait_body_dims now;
            assert_int_equal(gait_kin_stream_body_dims(s, &now, NULL, NULL), GAIT_OK);
            assert_true(memcmp(&now, bd_whole, sizeof now) == 0);
        }
        gait_kin_stream_reset(s);
        gait_body_dims none;
        size_t run0 = 1;
        assert_int_equal(gait_kin_stream_body_dims(s, &none, &run0, NULL), GAIT_OK);
        assert_true(run0 == 0 && none.n_frames == 0 && isnan(none.thigh_m[0]));
        assert_int_equal(gait_kin_stream_body_dims(NULL, &none, NULL, NULL), GAIT_EINVAL);
        assert_int_equal(gait_kin_stream_body_dims(s, NULL, NULL, NULL), GAIT_EINVAL);
        free(out);
        gait_kin_stream_free(s);
        gait_kin_joints_free(j);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_butter_coefficients),
        cmocka_unit_test(test_filtfilt_response),
        cmocka_unit_test(test_filtfilt_lanes_equal_series),
        cmocka_unit_test(test_time_normalise_table),
        cmocka_unit_test(test_filtfilt_step_constant),
        cmocka_unit_test(test_fill_gaps),
        cmocka_unit_test(test_resample_normalise),
        cmocka_unit_test(test_sagittal_rotated),
        cmocka_unit_test(test_events_synthetic),
        cmocka_unit_test(test_gaps_split),
        cmocka_unit_test(test_markerset),
        cmocka_unit_test(test_chord),
        cmocka_unit_test(test_marker_stream),
        cmocka_unit_test(test_foot_flat),
        cmocka_unit_test(test_pelvis_axis),
        cmocka_unit_test(test_resample_summary),
        cmocka_unit_test(test_force_events),
        cmocka_unit_test(test_force_events_edges),
        cmocka_unit_test(test_file_events),
        cmocka_unit_test(test_stream_matches_batch),
        cmocka_unit_test(test_stream_errors),
        cmocka_unit_test(test_stream_shared_scratch),
        cmocka_unit_test(test_segment_length_median),
        cmocka_unit_test(test_body_dims),
        cmocka_unit_test(test_up_contradicted),
        cmocka_unit_test(test_up_contradicted_stream),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
