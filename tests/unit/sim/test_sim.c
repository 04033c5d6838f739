/* MPC-driven simulation on the body model: tracking of the ballistic
 * reference on the linearised and the nonlinear plant, torque limits,
 * the RK4-consistent discretisation against the exact exponential of an
 * oscillator and its blocked kernels against plain loops, a whole stride with the legs exchanged, no allocation in a
 * run. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "base/la.h" /* plain-loop products for the reference */
#include "gait/model.h"
#include "gait/sim.h"
#include "testutil.h"

/* A normal step (single support, about 0.4 s): start just after the
 * opposite toe-off (stance leg ahead, swing leg behind with the knee
 * flexed), end at the opposite heel strike (stance leg behind, swing leg
 * ahead). Angles in rad, gait/model.h conventions. */
static const double Z0_5[5] = { -0.05, 0.30, -0.25, 0.18, -0.85 };
static const double ZT_5[5] = { -0.05, -0.28, 0.38, -0.35, 0.22 };
static const double Z0_7[7] = { -0.05, 0.30, -0.25, 0.18, -0.85, 0.0, -0.6 };
static const double ZT_7[7] = { -0.05, -0.28, 0.38, -0.35, 0.22, 0.15, 0.2 };
static const double T_STEP = 0.40;

static gait_model *make_model(int variant)
{
    gait_sim_body b = { 70.0, 0.50, 0.42, 0.42, 0.25, { 0.05, 0.07 } };
    gait_model *m = NULL;
    assert_int_equal(gait_sim_model_create(&m, variant, &b, 0.5, 1, NULL), GAIT_OK);
    return m;
}

static void run_step(int variant, gait_sim_plant plant, int limits, const double *tmax,
                     gait_sim_stats *st, gait_sim **sim_out, gait_model **m_out,
                     gait_sim_reference **r_out)
{
    gait_model *m = make_model(variant);
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    o.plant = plant;
    o.limits = limits;
    if (tmax)
        memcpy(o.torque_max, tmax, sizeof o.torque_max);
    gait_sim *s = NULL;
    assert_int_equal(gait_sim_setup(&s, m, &o, NULL), GAIT_OK);
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    gait_error e;
    int rc = gait_sim_reference_ballistic(&r, m, GAIT_SIM_FEET_FOLLOW, variant == 5 ? Z0_5 : Z0_7,
                                          variant == 5 ? ZT_5 : ZT_7, T_STEP, &bs, &e);
    if (rc)
        fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, GAIT_OK);
    assert_int_equal(bs, GAIT_BALLISTIC_OK);
    assert_int_equal(gait_sim_run(s, r, T_STEP, variant == 5 ? Z0_5 : Z0_7, NULL, NULL, st, NULL), GAIT_OK);
    *sim_out = s;
    *m_out = m;
    *r_out = r;
}

static void test_reference_boundaries(void **state)
{
    (void)state;
    for (int v = 5; v <= 7; v += 2)
        for (int feet = 0; feet < 2; feet++) {
            gait_model *m = make_model(v);
            gait_sim_reference *r = NULL;
            gait_ballistic_status bs;
            const double *z0 = v == 5 ? Z0_5 : Z0_7, *zT = v == 5 ? ZT_5 : ZT_7;
            assert_int_equal(gait_sim_reference_ballistic(&r, m, (gait_sim_feet)feet, z0, zT, T_STEP, &bs, NULL), GAIT_OK);
            assert_int_equal(bs, GAIT_BALLISTIC_OK);
            double z[11], zd[11];
            gait_sim_reference_eval(r, 0, z, zd, NULL);
            for (int i = 0; i < v; i++)
                assert_true(fabs(z[i] - z0[i]) < 1e-9);
            gait_sim_reference_eval(r, T_STEP, z, NULL, NULL);
            for (int i = 0; i < v; i++)
                assert_true(fabs(z[i] - zT[i]) < 1e-9);
            /* velocity is the derivative of the path */
            double zp[11], zm[11];
            gait_sim_reference_eval(r, 0.2 + 1e-6, zp, NULL, NULL);
            gait_sim_reference_eval(r, 0.2 - 1e-6, zm, NULL, NULL);
            gait_sim_reference_eval(r, 0.2, z, zd, NULL);
            for (int i = 0; i < v; i++)
                assert_true(fabs((zp[i] - zm[i]) / 2e-6 - zd[i]) < 1e-6);
            gait_sim_reference_free(r);
            gait_sim_model_free(m);
        }
}

/* The stance knee held (GAIT_SIM_STANCE_KNEE_HELD): the keyframes passed,
 * the knee's flexion kappa = alpha1 - beta1 linear within each piece, and
 * the reduced coordinates z_r = [phi, alpha1, alpha2, beta2] (+ the feet
 * with MODAL) solving B_r z_r'' + g A_r z_r = 0 with B_r = T^T B(0) T and
 * g A_r = T^T (dG/dz)(0) T built here from the model's own mass matrix and a
 * central difference of its gravity terms (not the reference's code). */
static void test_reference_knee_held(void **state)
{
    (void)state;
    for (int v = 5; v <= 7; v += 2)
        for (int feet = 0; feet < 2; feet++) {
            gait_model *m = make_model(v);
            size_t nq = (size_t)v;
            const double *z0 = v == 5 ? Z0_5 : Z0_7, *zT = v == 5 ? ZT_5 : ZT_7;
            double zk[3 * 7], tk[3] = { 0, 0.15, T_STEP };
            memcpy(zk, z0, nq * sizeof *zk);
            for (size_t i = 0; i < nq; i++)
                zk[nq + i] = 0.4 * z0[i] + 0.6 * zT[i] + (i == 3 ? -0.1 : 0.0); /* knee flexed more */
            memcpy(zk + 2 * nq, zT, nq * sizeof *zk);
            gait_sim_feet how = (gait_sim_feet)(feet | GAIT_SIM_STANCE_KNEE_HELD);
            gait_sim_reference *r = NULL;
            gait_ballistic_status bs;
            assert_int_equal(gait_sim_reference_keyframes(&r, m, how, zk, tk, 3, &bs, NULL), GAIT_OK);
            assert_int_equal(bs, GAIT_BALLISTIC_OK);
            for (int k = 0; k < 3; k++) {
                double z[11];
                gait_sim_reference_eval(r, tk[k], z, NULL, NULL);
                for (size_t i = 0; i < nq; i++)
                    assert_true(fabs(z[i] - zk[k * (int)nq + (int)i]) < 1e-9);
            }
            /* independent B(0) and dG/dz(0) */
            gait_model_data *d = NULL;
            assert_int_equal(gait_model_data_create(m, &d, NULL), GAIT_OK);
            double zero[11] = { 0 }, B0[121], K0[121], gp[11], gm[11];
            assert_int_equal(gait_model_mass_matrix(m, d, zero, B0, NULL), GAIT_OK);
            for (size_t j = 0; j < nq; j++) {
                double zz[11] = { 0 };
                zz[j] = 1e-5;
                assert_int_equal(gait_model_gravity(m, d, zz, gp, NULL), GAIT_OK);
                zz[j] = -1e-5;
                assert_int_equal(gait_model_gravity(m, d, zz, gm, NULL), GAIT_OK);
                for (size_t i = 0; i < nq; i++)
                    K0[i * nq + j] = (gp[i] - gm[i]) / 2e-5;
            }
            gait_model_data_free(d);
            /* T: columns phi, alpha1, alpha2, beta2 (+ gamma1, gamma2 with MODAL) */
            size_t sel[7], nr = 0;
            for (size_t i = 0; i < nq; i++)
                if (i != 3 && !(v == 7 && feet == GAIT_SIM_FEET_FOLLOW && i >= 5))
                    sel[nr++] = i;
            double T[7 * 7] = { 0 };
            for (size_t a = 0; a < nr; a++)
                T[sel[a] * nr + a] = 1;
            T[3 * nr + 1] = 1; /* beta1 moves with alpha1 */
            if (v == 7 && feet == GAIT_SIM_FEET_FOLLOW)
                T[6 * nr + 3] = 1; /* the swing foot with its shank */
            for (int piece = 0; piece < 2; piece++)
                for (int q = 1; q < 4; q++) {
                    double t = tk[piece] + (tk[piece + 1] - tk[piece]) * q / 4.0;
                    double z[11], zd[11], zdd[11], za[11], zb[11];
                    gait_sim_reference_eval(r, t, z, zd, zdd);
                    /* kappa linear: its value the chord's, its acceleration 0 */
                    gait_sim_reference_eval(r, tk[piece] + 1e-12, za, NULL, NULL);
                    gait_sim_reference_eval(r, tk[piece + 1], zb, NULL, NULL);
                    double ka = za[1] - za[3], kb = zb[1] - zb[3], kq = z[1] - z[3];
                    assert_true(fabs(kq - (ka + (kb - ka) * q / 4.0)) < 1e-9);
                    assert_true(fabs(zdd[1] - zdd[3]) < 1e-9);
                    double res_max = 0, scale = 0;
                    for (size_t a = 0; a < nr; a++) {
                        double rb = 0, rk = 0;
                        for (size_t i = 0; i < nq; i++)
                            for (size_t j = 0; j < nq; j++) {
                                double w = T[i * nr + a];
                                if (w == 0)
                                    continue;
                                /* z_r'' and z_r: the selected angles themselves */
                                for (size_t b = 0; b < nr; b++) {
                                    double wb = T[j * nr + b];
                                    if (wb == 0)
                                        continue;
                                    rb += w * B0[i * nq + j] * wb * zdd[sel[b]];
                                    rk += w * K0[i * nq + j] * wb * z[sel[b]];
                                }
                            }
                        res_max = fmax(res_max, fabs(rb + rk));
                        scale = fmax(scale, fabs(rk));
                    }
                    assert_true(res_max < 1e-4 * scale);
                }
            gait_sim_reference_free(r);
            gait_sim_model_free(m);
        }
    /* neither FOLLOW nor MODAL: refused */
    gait_model *m = make_model(7);
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    gait_error e;
    assert_int_equal(gait_sim_reference_ballistic(&r, m, (gait_sim_feet)7, Z0_7, ZT_7, T_STEP, &bs, &e),
                     GAIT_EINVAL);
    assert_null(r);
    gait_sim_model_free(m);
}

/* Why the knee is held: a step begun on a stance knee flexed 40 deg (the
 * poses of newwalk.c3d's first step, gait sim compare --verbose). The
 * paper's reduction leaves the knee's fast buckling mode in the reference,
 * whose boundary-value solution runs out and back: the stance thigh's peak
 * rate is many times the held reference's, and the MPC within the joints'
 * torque limits tracks the held one better. */
static void test_knee_held_flexed_stance(void **state)
{
    (void)state;
    static const double z0[7] = { 0.07, 0.46, -0.11, -0.26, -0.80, 0.06, -0.83 };
    static const double zT[7] = { 0.08, -0.05, 0.55, -0.65, -0.07, -0.28, 0.04 };
    const double Ts = 0.317;
    gait_model *m = make_model(7);
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    gait_sim *s = NULL;
    assert_int_equal(gait_sim_setup(&s, m, &o, NULL), GAIT_OK);
    double peak[2], trk[2];
    for (int held = 0; held < 2; held++) {
        gait_sim_feet how = held ? (gait_sim_feet)(GAIT_SIM_FEET_FOLLOW | GAIT_SIM_STANCE_KNEE_HELD)
                                 : GAIT_SIM_FEET_FOLLOW;
        gait_sim_reference *r = NULL;
        gait_ballistic_status bs;
        assert_int_equal(gait_sim_reference_ballistic(&r, m, how, z0, zT, Ts, &bs, NULL), GAIT_OK);
        assert_int_equal(bs, GAIT_BALLISTIC_OK);
        peak[held] = 0;
        for (int k = 0; k <= 100; k++) {
            double zd[11];
            gait_sim_reference_eval(r, Ts * k / 100.0, NULL, zd, NULL);
            peak[held] = fmax(peak[held], fabs(zd[1]));
        }
        gait_sim_stats st;
        assert_int_equal(gait_sim_run(s, r, Ts, z0, NULL, NULL, &st, NULL), GAIT_OK);
        trk[held] = st.status == GAIT_SIM_DIVERGED ? INFINITY : st.tracking_rms_deg;
        gait_sim_reference_free(r);
    }
    printf("flexed stance knee: stance thigh peak rate %.0f deg/s (paper's reduction) vs %.0f (held); "
           "tracking %.2f vs %.2f deg\n", peak[0] * 57.29578, peak[1] * 57.29578, trk[0], trk[1]);
    assert_true(peak[0] > 3 * peak[1]);
    assert_true(trk[1] < trk[0]);
    gait_sim_cleanup(s);
    gait_sim_model_free(m);
}

static void test_discretise(void **state)
{
    (void)state;
    /* x'' = -w^2 x + u: exact ZOH map known in closed form */
    const double w = 7.0, h = 1e-3;
    const int msub = 10;
    double Ac[4] = { 0, 1, -w * w, 0 }, Bc[2] = { 0, 1 }, c[2] = { 0, 0.5 }, Ad[4], Bd[2], cd[2];
    gait_sim_discretise(2, 1, Ac, Bc, c, h, msub, Ad, Bd, cd);
    double T = h * msub, cw = cos(w * T), sw = sin(w * T);
    double Aex[4] = { cw, sw / w, -w * sw, cw };
    double Bex[2] = { (1 - cw) / (w * w), sw / w };
    for (int i = 0; i < 4; i++)
        assert_true(fabs(Ad[i] - Aex[i]) < 1e-10);
    for (int i = 0; i < 2; i++) {
        assert_true(fabs(Bd[i] - Bex[i]) < 1e-10);
        assert_true(fabs(cd[i] - 0.5 * Bex[i]) < 1e-10);
    }
}

/* Plain-loop reference of the RK4-consistent map: Y = T4(h M) on the whole
 * augmented M = [[Ac Bc c];[0 0 0]] (na x na), then Y^m by m - 1 products. */
static void discretise_reference(size_t n, size_t nu, const double *Ac, const double *Bc,
                                 const double *c, double h, int m, double *Phi)
{
    enum { MA = 40 };
    size_t na = n + nu + 1;
    static double M[MA * MA], Y[MA * MA], T[MA * MA], P[MA * MA];
    memset(M, 0, sizeof M);
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < n; j++)
            M[i * na + j] = h * Ac[i * n + j];
        for (size_t j = 0; j < nu; j++)
            M[i * na + n + j] = h * Bc[i * nu + j];
        M[i * na + n + nu] = h * c[i];
    }
    /* Y = I + X (I + X/2 (I + X/3 (I + X/4))) */
    for (size_t i = 0; i < na * na; i++)
        Y[i] = (i % (na + 1) == 0 ? 1.0 : 0.0) + M[i] / 4;
    for (int d = 3; d >= 1; d--) {
        gait_la_gemm(na, na, na, M, Y, T);
        for (size_t i = 0; i < na * na; i++)
            Y[i] = (i % (na + 1) == 0 ? 1.0 : 0.0) + T[i] / d;
    }
    memcpy(P, Y, sizeof P);
    for (int k = 1; k < m; k++) {
        gait_la_gemm(na, na, na, P, Y, T);
        memcpy(P, T, na * na * sizeof *T);
    }
    memcpy(Phi, P, na * na * sizeof *Phi);
}

/* gait_sim_discretise's blocked kernels (sparse rows of Ac as axpys, the
 * others four at a time, block products of the top rows only) against the
 * plain loops above, on the mechanical structure Ac = [[0 I];[A21 A22]] and
 * on a dense Ac, odd and even m, state counts that leave partial blocks. */
static void test_discretise_blocked(void **state)
{
    (void)state;
    static const size_t sizes[3][2] = { { 14, 7 }, { 10, 5 }, { 22, 9 } };
    unsigned long long seed = 3;
    for (int sz = 0; sz < 3; sz++)
        for (int dense = 0; dense < 2; dense++)
            for (int m = 7; m <= 10; m += 3) {
                size_t n = sizes[sz][0], nu = sizes[sz][1], nq = n / 2, na = n + nu + 1;
                double Ac[22 * 22], Bc[22 * 9], c[22], Ad[22 * 22], Bd[22 * 9], cd[22];
                static double Phi[40 * 40];
                for (size_t i = 0; i < n * n; i++) {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    double r = (double)(seed % 2001) / 1000.0 - 1.0;
                    size_t row = i / n, col = i % n;
                    /* joint stiffness to ~900 s^-2 (omega 30 rad/s), damping ~10 s^-1 */
                    Ac[i] = dense ? 30.0 * r
                            : row < nq ? (col == nq + row ? 1.0 : 0.0)
                                       : (col < nq ? 900.0 * r : 10.0 * r);
                }
                for (size_t i = 0; i < n * nu; i++) {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    Bc[i] = (dense || i / nu >= nq) ? (double)(seed % 2001) / 100.0 - 10.0 : 0.0;
                }
                for (size_t i = 0; i < n; i++)
                    c[i] = (dense || i >= nq) ? 0.1 * (double)i - 0.5 : 0.0;
                gait_sim_discretise(n, nu, Ac, Bc, c, 1e-3, m, Ad, Bd, cd);
                discretise_reference(n, nu, Ac, Bc, c, 1e-3, m, Phi);
                double dmax = 0, pmax = 0;
                for (size_t i = 0; i < n; i++) {
                    for (size_t j = 0; j < na; j++)
                        pmax = fmax(pmax, fabs(Phi[i * na + j]));
                    for (size_t j = 0; j < n; j++)
                        dmax = fmax(dmax, fabs(Ad[i * n + j] - Phi[i * na + j]));
                    for (size_t j = 0; j < nu; j++)
                        dmax = fmax(dmax, fabs(Bd[i * nu + j] - Phi[i * na + n + j]));
                    dmax = fmax(dmax, fabs(cd[i] - Phi[i * na + n + nu]));
                }
                if (!(dmax <= 1e-13 * pmax))
                    fprintf(stderr, "n %zu nu %zu dense %d m %d: max diff %.3g of %.3g\n", n, nu,
                            dense, m, dmax, pmax);
                assert_true(dmax <= 1e-13 * pmax);
            }
}

static void test_tracking(void **state)
{
    (void)state;
    for (int v = 5; v <= 7; v += 2) {
        gait_sim_stats st;
        gait_sim *s;
        gait_model *m;
        gait_sim_reference *r;
        run_step(v, GAIT_SIM_PLANT_LINEAR, 0, NULL, &st, &s, &m, &r);
        printf("%d links, linearised plant: tracking RMS %.4f deg (max %.4f), %zu samples\n", v,
               st.tracking_rms_deg, st.tracking_max_deg, st.n_samples);
        assert_int_equal(st.status, GAIT_SIM_OK);
        assert_true(st.tracking_rms_deg < 0.1);
        gait_sim_cleanup(s);
        gait_sim_reference_free(r);
        gait_sim_model_free(m);

        run_step(v, GAIT_SIM_PLANT_NONLINEAR, 0, NULL, &st, &s, &m, &r);
        printf("%d links, nonlinear plant: tracking RMS %.4f deg (max %.4f), max torques", v,
               st.tracking_rms_deg, st.tracking_max_deg);
        for (size_t i = 0; i < gait_sim_model_nu(m); i++)
            printf(" %.1f", st.max_abs_torque[i]);
        printf(" N m\n");
        assert_int_equal(st.status, GAIT_SIM_OK);
        assert_int_equal(st.n_mpc_not_solved, 0);
        assert_true(st.tracking_rms_deg < 1.0);
        /* the samples hold consistent points: thigh length from hip to knee */
        const gait_sim_sample *sp = gait_sim_sample_at(s, gait_sim_n_samples(s) / 2);
        double dx = sp->pts[GAIT_SIM_PT_KNEE2][0] - sp->pts[GAIT_SIM_PT_HIP][0];
        double dy = sp->pts[GAIT_SIM_PT_KNEE2][1] - sp->pts[GAIT_SIM_PT_HIP][1];
        assert_true(fabs(sqrt(dx * dx + dy * dy) - 0.42) < 1e-9);

        /* tight limits: 40 % of the unconstrained peaks */
        double tmax[GAIT_SIM_MAX_NU] = { 0 };
        for (size_t i = 0; i < gait_sim_model_nu(m); i++)
            tmax[i] = 0.4 * st.max_abs_torque[i] + 1.0;
        gait_sim_cleanup(s);
        gait_sim_reference_free(r);
        gait_sim_model_free(m);
        run_step(v, GAIT_SIM_PLANT_NONLINEAR, 1, tmax, &st, &s, &m, &r);
        printf("%d links, tight limits: %zu of %zu control steps with a limit active, max excess %.3g N m, "
               "tracking RMS %.3f deg, status %d\n", v, st.n_active_steps, st.n_samples,
               st.max_limit_excess, st.tracking_rms_deg, (int)st.status);
        for (size_t i = 0; i < gait_sim_model_nu(m); i++)
            assert_true(st.max_abs_torque[i] <= tmax[i] + 1e-9);
        assert_true(st.max_limit_excess <= 1e-9);
        assert_true(st.n_active_steps > 0);
        size_t flagged = 0;
        for (size_t k = 0; k + 1 < gait_sim_n_samples(s); k++) {
            const gait_sim_sample *q = gait_sim_sample_at(s, k);
            for (size_t i = 0; i < gait_sim_model_nu(m); i++)
                if (q->active[i]) {
                    flagged++;
                    assert_true(fabs(fabs(q->u[i]) - tmax[i]) < 1e-3 * tmax[i]);
                }
        }
        assert_true(flagged > 0);
        gait_sim_cleanup(s);
        gait_sim_reference_free(r);
        gait_sim_model_free(m);
    }
}

/* The simulator keeps the linearisation grid of the last run where the
 * reference's values are unchanged: a run after another reference must
 * give what a fresh simulator gives, and a repeated run what the first gave
 * (the slow reference: a new gait_sim for every run). */
static void copy_run(const gait_sim *s, size_t nq, size_t nu, double *out, size_t *n)
{
    *n = gait_sim_n_samples(s);
    for (size_t k = 0; k < *n; k++) {
        const gait_sim_sample *q = gait_sim_sample_at(s, k);
        memcpy(out + k * (nq + nu), q->z, nq * sizeof *out);
        memcpy(out + k * (nq + nu) + nq, q->u, nu * sizeof *out);
    }
}

static void test_grid_reuse(void **state)
{
    (void)state;
    gait_model *m = make_model(7);
    size_t nq = gait_sim_model_nq(m), nu = gait_sim_model_nu(m);
    static const double ZT_b[7] = { -0.04, -0.27, 0.37, -0.34, 0.21, 0.14, 0.19 };
    gait_sim_reference *ra = NULL, *rb = NULL;
    gait_ballistic_status bs;
    assert_int_equal(gait_sim_reference_ballistic(&ra, m, GAIT_SIM_FEET_FOLLOW, Z0_7, ZT_7, T_STEP, &bs, NULL), 0);
    assert_int_equal(gait_sim_reference_ballistic(&rb, m, GAIT_SIM_FEET_FOLLOW, Z0_7, ZT_b, T_STEP, &bs, NULL), 0);
    enum { CAP = 64 * 14 };
    static double fa[CAP], fb[CAP], x[CAP];
    size_t na, nb, n;
    const gait_sim_reference *refs[2] = { ra, rb };
    double *fresh[2] = { fa, fb };
    size_t *nf[2] = { &na, &nb };
    for (int i = 0; i < 2; i++) {
        gait_sim *s = NULL;
        gait_sim_stats st;
        assert_int_equal(gait_sim_setup(&s, m, NULL, NULL), 0);
        assert_int_equal(gait_sim_run(s, refs[i], T_STEP, Z0_7, NULL, NULL, &st, NULL), 0);
        copy_run(s, nq, nu, fresh[i], nf[i]);
        gait_sim_cleanup(s);
    }
    gait_sim *s = NULL;
    gait_sim_stats st;
    assert_int_equal(gait_sim_setup(&s, m, NULL, NULL), 0);
    const int order[4] = { 0, 0, 1, 0 }; /* fresh, repeated, changed, changed back */
    for (int i = 0; i < 4; i++) {
        assert_int_equal(gait_sim_run(s, refs[order[i]], T_STEP, Z0_7, NULL, NULL, &st, NULL), 0);
        copy_run(s, nq, nu, x, &n);
        assert_int_equal(n, *nf[order[i]]);
        for (size_t k = 0; k < n * (nq + nu); k++)
            assert_true(x[k] == fresh[order[i]][k]);
    }
    gait_sim_cleanup(s);
    gait_sim_reference_free(ra);
    gait_sim_reference_free(rb);
    gait_sim_model_free(m);
}

static double rate_energy(const gait_sim *s, size_t nu)
{
    double e = 0;
    for (size_t k = 1; k + 1 < gait_sim_n_samples(s); k++)
        for (size_t i = 0; i < nu; i++) {
            double d = gait_sim_sample_at(s, k)->u[i] - gait_sim_sample_at(s, k - 1)->u[i];
            e += d * d;
        }
    return e;
}

static void test_torque_rate(void **state)
{
    (void)state;
    gait_model *m = make_model(7);
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    assert_int_equal(gait_sim_reference_ballistic(&r, m, GAIT_SIM_FEET_FOLLOW, Z0_7, ZT_7, T_STEP, &bs, NULL), GAIT_OK);
    size_t nu = gait_sim_model_nu(m);
    double e[3], trk[3], maxrate[3] = { 0 };
    for (int c = 0; c < 3; c++) {
        gait_sim_options o;
        gait_sim_options_default(&o, m);
        if (c == 1)
            o.w_torque_rate = 1e-7;
        if (c == 2)
            for (size_t i = 0; i < nu; i++)
                o.rate_max[i] = 1500.0; /* N m/s */
        gait_sim *s = NULL;
        assert_int_equal(gait_sim_setup(&s, m, &o, NULL), GAIT_OK);
        gait_sim_stats st;
        if (c == 2 && alloc_count_available()) {
            alloc_count_arm();
            gait_sim_run(s, r, T_STEP, Z0_7, NULL, NULL, &st, NULL);
            assert_int_equal(alloc_count_disarm(), 0);
        } else {
            assert_int_equal(gait_sim_run(s, r, T_STEP, Z0_7, NULL, NULL, &st, NULL), GAIT_OK);
        }
        assert_int_equal(st.status, GAIT_SIM_OK);
        e[c] = rate_energy(s, nu);
        trk[c] = st.tracking_rms_deg;
        for (size_t k = 1; k + 1 < gait_sim_n_samples(s); k++)
            for (size_t i = 0; i < nu; i++)
                maxrate[c] = fmax(maxrate[c], fabs(gait_sim_sample_at(s, k)->u[i] - gait_sim_sample_at(s, k - 1)->u[i]) * 100);
        if (c == 2)
            assert_true(st.max_rate_excess < 1e-3);
        gait_sim_cleanup(s);
    }
    printf("torque rate: sum du^2 %.0f (plain) %.0f (rate cost) %.0f (rate limit 1500 N m/s); max rate %.0f %.0f %.0f N m/s; "
           "tracking %.3f %.3f %.3f deg\n", e[0], e[1], e[2], maxrate[0], maxrate[1], maxrate[2], trk[0], trk[1], trk[2]);
    assert_true(e[1] < e[0]);
    assert_true(maxrate[2] <= 1500.0 * (1 + 1e-6));
    assert_true(trk[1] < 1.0 && trk[2] < 2.0); /* a binding rate limit costs some tracking */
    gait_sim_reference_free(r);
    gait_sim_model_free(m);
}

static void test_stride_and_alloc(void **state)
{
    (void)state;
    gait_model *m = make_model(7);
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    gait_sim *s = NULL;
    assert_int_equal(gait_sim_setup(&s, m, &o, NULL), GAIT_OK);
    /* step 1: single support, then double support blending to the
     * relabelled start pose of step 2 (the same step, legs exchanged) */
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    assert_int_equal(gait_sim_reference_ballistic(&r, m, GAIT_SIM_FEET_FOLLOW, Z0_7, ZT_7, T_STEP, &bs, NULL), GAIT_OK);
    double znext[7], zdnext[7] = { 0 };
    memcpy(znext, Z0_7, sizeof znext);
    gait_sim_swap_legs(m, znext); /* next step's start in this step's labels */
    assert_int_equal(gait_sim_reference_set_blend(r, 0.12, znext, zdnext, NULL), GAIT_OK);
    double D = gait_sim_reference_duration(r);
    assert_true(fabs(D - 0.52) < 1e-12);
    gait_sim_stats st;
    if (alloc_count_available()) {
        alloc_count_arm();
        gait_sim_run(s, r, D, Z0_7, NULL, NULL, &st, NULL);
        long n = alloc_count_disarm();
        assert_int_equal(n, 0);
    } else {
        printf("allocation count skipped: allocator not interposable (sanitizer build)\n");
        gait_sim_run(s, r, D, Z0_7, NULL, NULL, &st, NULL);
    }
    printf("stride step 1 (SS + DS): tracking RMS %.3f deg\n", st.tracking_rms_deg);
    assert_int_equal(st.status, GAIT_SIM_OK);
    assert_true(st.tracking_rms_deg < 1.5);
    double z[7], zd[7];
    gait_sim_final_state(s, z, zd);
    gait_sim_swap_legs(m, z);
    gait_sim_swap_legs(m, zd);
    for (int i = 0; i < 7; i++) {
        printf("  relabelled end of step 1, angle %d: %.4f (start pose %.4f)\n", i, z[i], Z0_7[i]);
        /* the blend asks for fast motion in 0.12 s: a few degrees of lag */
        assert_true(fabs(z[i] - Z0_7[i]) < 0.1);
    }
    /* step 2 from the relabelled state */
    gait_sim_reference *r2 = NULL;
    assert_int_equal(gait_sim_reference_ballistic(&r2, m, GAIT_SIM_FEET_FOLLOW, z, ZT_7, T_STEP, &bs, NULL), GAIT_OK);
    assert_int_equal(gait_sim_run(s, r2, T_STEP, z, NULL, NULL, &st, NULL), GAIT_OK);
    printf("stride step 2: tracking RMS %.3f deg\n", st.tracking_rms_deg);
    assert_int_equal(st.status, GAIT_SIM_OK);
    assert_true(st.tracking_rms_deg < 1.0);
    gait_sim_reference_free(r);
    gait_sim_reference_free(r2);
    gait_sim_cleanup(s);
    gait_sim_model_free(m);
    gait_sim_cleanup(NULL);
    gait_sim_reference_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_boundaries),
        cmocka_unit_test(test_reference_knee_held),
        cmocka_unit_test(test_knee_held_flexed_stance),
        cmocka_unit_test(test_discretise),
        cmocka_unit_test(test_discretise_blocked),
        cmocka_unit_test(test_tracking),
        cmocka_unit_test(test_grid_reuse),
        cmocka_unit_test(test_torque_rate),
        cmocka_unit_test(test_stride_and_alloc),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
