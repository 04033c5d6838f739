/* Ballistic reference: boundary poses, the modal ODE x'' + Omega x = 0 by
 * finite differences, B z'' + g A z = 0 on the mapped path, an independent
 * RK4 integration of the linear ODE from the returned initial velocity, the
 * linear limit and resonance. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "gait/ballistic.h"
#include "testutil.h"

#define NMAX 8

static void random_problem(unsigned long long *s, size_t n, double *B, double *A)
{
    double M[NMAX * NMAX];
    for (size_t i = 0; i < n * n; i++)
        M[i] = gait_test_rand(s, -1, 1);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double v = 0;
            for (size_t l = 0; l < n; l++)
                v += M[i * n + l] * M[j * n + l];
            B[i * n + j] = v + (i == j ? 0.5 * (double)n : 0);
        }
    /* indefinite symmetric A: both oscillatory and sinh modes */
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j <= i; j++) {
            double v = gait_test_rand(s, -0.3, 0.3);
            if (i == j)
                v += (i % 2 ? 1.0 : -1.0) * gait_test_rand(s, 0.5, 2.0);
            A[i * n + j] = A[j * n + i] = v;
        }
}

static void matvec(size_t n, const double *M, const double *x, double *y)
{
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        for (size_t j = 0; j < n; j++)
            s += M[i * n + j] * x[j];
        y[i] = s;
    }
}

static void test_boundary_and_ode(void **state)
{
    (void)state;
    unsigned long long s = 7;
    const double g = 9.81;
    for (int trial = 0; trial < 20; trial++) {
        size_t n = 2 + (size_t)trial % 6;
        double B[NMAX * NMAX], A[NMAX * NMAX], z0[NMAX], zT[NMAX], z[NMAX];
        random_problem(&s, n, B, A);
        for (size_t i = 0; i < n; i++) {
            z0[i] = gait_test_rand(&s, -0.5, 0.5);
            zT[i] = gait_test_rand(&s, -0.5, 0.5);
        }
        double T = gait_test_rand(&s, 0.3, 0.6);
        gait_ballistic *b = NULL;
        assert_int_equal(gait_ballistic_setup(&b, n, B, A, g, NULL), GAIT_OK);
        /* R^T B R = I and R^T (gA) R = Omega */
        const double *R = gait_ballistic_modes(b), *lam = gait_ballistic_lambda(b);
        for (size_t i = 0; i < n; i++)
            for (size_t j = 0; j < n; j++) {
                double sb = 0, sa = 0;
                for (size_t k = 0; k < n; k++)
                    for (size_t l = 0; l < n; l++) {
                        sb += R[k * n + i] * B[k * n + l] * R[l * n + j];
                        sa += R[k * n + i] * g * A[k * n + l] * R[l * n + j];
                    }
                assert_true(fabs(sb - (i == j)) < 1e-10);
                assert_true(fabs(sa - (i == j ? lam[i] : 0)) < 1e-9 * (1 + fabs(lam[i])));
            }
        gait_ballistic_status st;
        int mode;
        assert_int_equal(gait_ballistic_solve(b, z0, zT, T, &st, &mode, NULL), GAIT_OK);
        if (st == GAIT_BALLISTIC_RESONANT) { /* astronomically unlikely */
            gait_ballistic_cleanup(b);
            continue;
        }
        assert_int_equal(st, GAIT_BALLISTIC_OK);
        gait_ballistic_eval(b, 0, z, NULL, NULL);
        for (size_t i = 0; i < n; i++)
            assert_true(fabs(z[i] - z0[i]) < 1e-9);
        gait_ballistic_eval(b, T, z, NULL, NULL);
        for (size_t i = 0; i < n; i++)
            assert_true(fabs(z[i] - zT[i]) < 1e-9);
        /* x'' + Omega x = 0 by a 4th-order central difference of x(t) */
        const double h = 1e-3;
        for (double t = 2 * h; t <= T - 2 * h; t += T / 7) {
            double xm2[NMAX], xm1[NMAX], x0[NMAX], xp1[NMAX], xp2[NMAX], xdd[NMAX];
            gait_ballistic_eval_modal(b, t - 2 * h, xm2, NULL, NULL);
            gait_ballistic_eval_modal(b, t - h, xm1, NULL, NULL);
            gait_ballistic_eval_modal(b, t, x0, NULL, xdd);
            gait_ballistic_eval_modal(b, t + h, xp1, NULL, NULL);
            gait_ballistic_eval_modal(b, t + 2 * h, xp2, NULL, NULL);
            for (size_t i = 0; i < n; i++) {
                double fd = (-xp2[i] + 16 * xp1[i] - 30 * x0[i] + 16 * xm1[i] - xm2[i]) / (12 * h * h);
                double scale = 1 + fabs(lam[i] * x0[i]);
                assert_true(fabs(fd + lam[i] * x0[i]) < 1e-6 * scale);
                assert_true(fabs(xdd[i] - fd) < 1e-6 * scale);
            }
            /* z = R x satisfies B z'' + g A z = 0 (z'' by the same stencil) */
            double zm2[NMAX], zm1[NMAX], zc[NMAX], zp1[NMAX], zp2[NMAX], zdd[NMAX], r1[NMAX], r2[NMAX];
            gait_ballistic_eval(b, t - 2 * h, zm2, NULL, NULL);
            gait_ballistic_eval(b, t - h, zm1, NULL, NULL);
            gait_ballistic_eval(b, t, zc, NULL, NULL);
            gait_ballistic_eval(b, t + h, zp1, NULL, NULL);
            gait_ballistic_eval(b, t + 2 * h, zp2, NULL, NULL);
            for (size_t i = 0; i < n; i++)
                zdd[i] = (-zp2[i] + 16 * zp1[i] - 30 * zc[i] + 16 * zm1[i] - zm2[i]) / (12 * h * h);
            matvec(n, B, zdd, r1);
            matvec(n, A, zc, r2);
            for (size_t i = 0; i < n; i++)
                assert_true(fabs(r1[i] + g * r2[i]) < 1e-6 * (1 + fabs(g * r2[i])));
        }
        /* independent: integrate z'' = -B^-1 g A z by RK4 from z(0), z'(0) */
        double zd[NMAX], y[2 * NMAX], k[4][2 * NMAX], yt[2 * NMAX];
        gait_ballistic_eval(b, 0, z, zd, NULL);
        memcpy(y, z, n * sizeof *y);
        memcpy(y + n, zd, n * sizeof *y);
        /* Binv A via solving B X = A column by column (Gauss-Jordan) */
        double BA[NMAX * NMAX], Bc[NMAX * NMAX];
        memcpy(Bc, B, n * n * sizeof *Bc);
        for (size_t i = 0; i < n * n; i++)
            BA[i] = g * A[i];
        for (size_t c = 0; c < n; c++) {
            double p = Bc[c * n + c];
            for (size_t j = 0; j < n; j++) {
                Bc[c * n + j] /= p;
                BA[c * n + j] /= p;
            }
            for (size_t r = 0; r < n; r++) {
                if (r == c)
                    continue;
                double f = Bc[r * n + c];
                for (size_t j = 0; j < n; j++) {
                    Bc[r * n + j] -= f * Bc[c * n + j];
                    BA[r * n + j] -= f * BA[c * n + j];
                }
            }
        }
        size_t steps = 4000;
        double dt = T / (double)steps;
        for (size_t it = 0; it < steps; it++) {
            for (int st4 = 0; st4 < 4; st4++) {
                double c = st4 == 0 ? 0 : st4 == 3 ? 1 : 0.5;
                for (size_t i = 0; i < 2 * n; i++)
                    yt[i] = y[i] + (st4 ? c * dt * k[st4 - 1][i] : 0);
                for (size_t i = 0; i < n; i++) {
                    k[st4][i] = yt[n + i];
                    double s2 = 0;
                    for (size_t j = 0; j < n; j++)
                        s2 += BA[i * n + j] * yt[j];
                    k[st4][n + i] = -s2;
                }
            }
            for (size_t i = 0; i < 2 * n; i++)
                y[i] += dt / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
        }
        for (size_t i = 0; i < n; i++)
            assert_true(fabs(y[i] - zT[i]) < 1e-7);
        gait_ballistic_cleanup(b);
    }
}

static void test_linear_limit_and_resonance(void **state)
{
    (void)state;
    const double T = 0.5;
    double B[9] = { 1, 0, 0, 0, 2, 0, 0, 0, 1 };
    /* lambda = 0, tiny positive, tiny negative */
    double A[9] = { 0, 0, 0, 0, 2e-14, 0, 0, 0, -1e-13 };
    gait_ballistic *b = NULL;
    assert_int_equal(gait_ballistic_setup(&b, 3, B, A, 9.81, NULL), GAIT_OK);
    double z0[3] = { 0.1, -0.2, 0.3 }, zT[3] = { -0.3, 0.25, 0.0 }, z[3], zd[3], zdd[3];
    gait_ballistic_status st;
    assert_int_equal(gait_ballistic_solve(b, z0, zT, T, &st, NULL, NULL), GAIT_OK);
    assert_int_equal(st, GAIT_BALLISTIC_OK);
    for (double t = 0; t <= T; t += T / 10) {
        gait_ballistic_eval(b, t, z, zd, zdd);
        for (int i = 0; i < 3; i++) {
            assert_true(isfinite(z[i]));
            assert_true(fabs(z[i] - (z0[i] + (zT[i] - z0[i]) * t / T)) < 1e-12);
            assert_true(fabs(zd[i] - (zT[i] - z0[i]) / T) < 1e-11);
            assert_true(fabs(zdd[i]) < 1e-11);
        }
    }
    gait_ballistic_cleanup(b);

    /* lambda = (pi / T)^2: sin(w T) = 0, no unique solution */
    double A1[4] = { (M_PI / T) * (M_PI / T) / 9.81, 0, 0, 1.0 }, B1[4] = { 1, 0, 0, 1 };
    assert_int_equal(gait_ballistic_setup(&b, 2, B1, A1, 9.81, NULL), GAIT_OK);
    int mode = -7;
    assert_int_equal(gait_ballistic_solve(b, z0, zT, T, &st, &mode, NULL), GAIT_OK);
    assert_int_equal(st, GAIT_BALLISTIC_RESONANT);
    assert_int_equal(gait_ballistic_status_of(b), GAIT_BALLISTIC_UNSOLVED);
    assert_int_equal(gait_ballistic_eval(b, 0.1, z, NULL, NULL), GAIT_ESTATE);
    assert_true(mode == 0 || mode == 1);
    /* a different T is fine */
    assert_int_equal(gait_ballistic_solve(b, z0, zT, 0.8 * T, &st, &mode, NULL), GAIT_OK);
    assert_int_equal(st, GAIT_BALLISTIC_OK);
    gait_ballistic_cleanup(b);
}

static void test_errors(void **state)
{
    (void)state;
    double B[4] = { 1, 0, 0, -1 }, A[4] = { 1, 0, 0, 1 };
    gait_ballistic *b = NULL;
    gait_error e;
    assert_int_equal(gait_ballistic_setup(&b, 2, B, A, 9.81, &e), GAIT_ESINGULAR);
    assert_null(b);
    B[3] = 1;
    assert_int_equal(gait_ballistic_setup(&b, 0, B, A, 9.81, &e), GAIT_EINVAL);
    assert_int_equal(gait_ballistic_setup(&b, 2, B, A, 9.81, &e), GAIT_OK);
    double z[2] = { 0, 0 };
    gait_ballistic_status st;
    assert_int_equal(gait_ballistic_solve(b, z, z, 0.0, &st, NULL, &e), GAIT_EINVAL);
    z[0] = NAN;
    assert_int_equal(gait_ballistic_solve(b, z, z, 0.5, &st, NULL, &e), GAIT_ENONFINITE);
    gait_ballistic_cleanup(b);
    gait_ballistic_cleanup(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_boundary_and_ode),
        cmocka_unit_test(test_linear_limit_and_resonance),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
