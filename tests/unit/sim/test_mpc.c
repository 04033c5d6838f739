/* MPC QP solver against a slow dense reference (condensed QP solved by
 * projected gradient plus an exact active-set solve, KKT-certified), the
 * general-row form of the same bounds, statuses, and no allocation inside
 * gait_mpc_solve (counting allocator). */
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
#include "dense_qp.h"
#include "gait/mpc.h"
#include "testutil.h"

#define MX 16
#define MU 8
#define MN 12

typedef struct prob {
    size_t nx, nu, N;
    double A[MN][MX * MX], B[MN][MX * MU], b[MN][MX];
    double Q[MN + 1][MX * MX], S[MN][MU * MX], R[MN][MU * MU], q[MN + 1][MX], r[MN][MU];
    double lb[MN * MU], ub[MN * MU], x0[MX];
} prob;

static void spd(unsigned long long *s, size_t n, double *M, double diag)
{
    double G[MX * MX];
    for (size_t i = 0; i < n * n; i++)
        G[i] = gait_test_rand(s, -1, 1);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double v = 0;
            for (size_t l = 0; l < n; l++)
                v += G[i * n + l] * G[j * n + l];
            M[i * n + j] = v / (double)n + (i == j ? diag : 0);
        }
}

static void make(unsigned long long *s, prob *p, size_t nx, size_t nu, size_t N, double box)
{
    memset(p, 0, sizeof *p);
    p->nx = nx;
    p->nu = nu;
    p->N = N;
    for (size_t k = 0; k <= N; k++) {
        spd(s, nx, p->Q[k], 0.5);
        for (size_t i = 0; i < nx; i++)
            p->q[k][i] = gait_test_rand(s, -1, 1);
        if (k == N)
            break;
        for (size_t i = 0; i < nx * nx; i++)
            p->A[k][i] = (i % (nx + 1) == 0 ? 1.0 : 0) + gait_test_rand(s, -0.3, 0.3);
        for (size_t i = 0; i < nx * nu; i++)
            p->B[k][i] = gait_test_rand(s, -1, 1);
        for (size_t i = 0; i < nx; i++)
            p->b[k][i] = gait_test_rand(s, -0.1, 0.1);
        spd(s, nu, p->R[k], 0.5);
        /* small cross term keeps the stage block positive definite */
        for (size_t i = 0; i < nu * nx; i++)
            p->S[k][i] = gait_test_rand(s, -0.05, 0.05);
        for (size_t i = 0; i < nu; i++)
            p->r[k][i] = gait_test_rand(s, -1, 1);
        for (size_t i = 0; i < nu; i++) {
            p->lb[k * nu + i] = -box * gait_test_rand(s, 0.5, 1.0);
            p->ub[k * nu + i] = box * gait_test_rand(s, 0.5, 1.0);
        }
    }
    for (size_t i = 0; i < nx; i++)
        p->x0[i] = gait_test_rand(s, -2, 2);
}

static gait_mpc *load(const prob *p, int bounds, int as_general)
{
    gait_mpc *m = NULL;
    gait_mpc_settings set;
    gait_mpc_settings_default(&set);
    set.tol = 1e-13; /* degenerate bounds converge like sqrt(mu): go tight */
    assert_int_equal(gait_mpc_setup(&m, p->nx, p->nu, p->N, as_general ? p->nu : 0, &set, NULL), GAIT_OK);
    for (size_t k = 0; k <= p->N; k++) {
        assert_int_equal(gait_mpc_update_cost(m, k, p->Q[k], k < p->N ? p->S[k] : NULL,
                                              k < p->N ? p->R[k] : NULL, p->q[k],
                                              k < p->N ? p->r[k] : NULL), GAIT_OK);
        if (k == p->N)
            break;
        assert_int_equal(gait_mpc_update_dynamics(m, k, p->A[k], p->B[k], p->b[k]), GAIT_OK);
        if (bounds && !as_general)
            assert_int_equal(gait_mpc_update_bounds(m, k, p->lb + k * p->nu, p->ub + k * p->nu), GAIT_OK);
        if (bounds && as_general) {
            double D[MU * MX] = { 0 }, E[MU * MU] = { 0 };
            for (size_t i = 0; i < p->nu; i++)
                E[i * p->nu + i] = 1;
            assert_int_equal(gait_mpc_update_general(m, k, D, E, p->lb + k * p->nu, p->ub + k * p->nu), GAIT_OK);
        }
    }
    return m;
}

static void reference(const prob *p, int bounds, double *U, double *H, double *f)
{
    const double *A[MN], *B[MN], *b[MN], *Q[MN + 1], *S[MN], *R[MN], *q[MN + 1], *r[MN];
    for (size_t k = 0; k <= p->N; k++) {
        Q[k] = p->Q[k];
        q[k] = p->q[k];
        if (k == p->N)
            break;
        A[k] = p->A[k]; B[k] = p->B[k]; b[k] = p->b[k];
        S[k] = p->S[k]; R[k] = p->R[k]; r[k] = p->r[k];
    }
    dense_ocp o = { p->nx, p->nu, p->N, A, B, b, Q, S, R, q, r, NULL, NULL };
    assert_int_equal(dense_condense(&o, p->x0, H, f), 0);
    size_t n = p->N * p->nu;
    if (bounds) {
        double kkt = dense_solve_box(n, H, f, p->lb, p->ub, U);
        assert_true(kkt < 1e-9);
    } else {
        assert_int_equal(dense_solve_unconstrained(n, H, f, U), 0);
    }
}

static void test_vs_dense(void **state)
{
    (void)state;
    unsigned long long s = 2024;
    int n_with_active = 0, max_iter_seen = 0;
    for (int trial = 0; trial < 48; trial++) {
        prob *p = malloc(sizeof *p);
        size_t nx = 2 + (size_t)trial % 5, nu = 1 + (size_t)trial % 3, N = 3 + (size_t)trial % 8;
        if (trial >= 40) { /* sizes that take every path of the blocked kernels (panels of 4, padding) */
            nx = 9 + (size_t)trial % 8;
            nu = 4 + (size_t)trial % 5;
            N = 4 + (size_t)trial % 9;
        }
        int bounds = trial % 4 != 0;
        make(&s, p, nx, nu, N, bounds ? gait_test_rand(&s, 0.1, 1.5) : 1.0);
        size_t n = N * nu;
        double *H = malloc(n * n * sizeof *H), *f = malloc(n * sizeof *f), *U = malloc(n * sizeof *U);
        reference(p, bounds, U, H, f);
        for (int general = 0; general <= bounds; general++) {
            gait_mpc *m = load(p, bounds, general);
            gait_mpc_info info;
            assert_int_equal(gait_mpc_solve(m, p->x0, &info), GAIT_OK);
            assert_int_equal(info.status, GAIT_MPC_SOLVED);
            double Um[MN * MU], dmax = 0, umax = 1;
            for (size_t k = 0; k < N; k++)
                for (size_t i = 0; i < nu; i++) {
                    Um[k * nu + i] = gait_mpc_u(m, k)[i];
                    dmax = fmax(dmax, fabs(Um[k * nu + i] - U[k * nu + i]));
                    umax = fmax(umax, fabs(U[k * nu + i]));
                    if (bounds) {
                        assert_true(Um[k * nu + i] >= p->lb[k * nu + i] - 1e-7);
                        assert_true(Um[k * nu + i] <= p->ub[k * nu + i] + 1e-7);
                    }
                }
            max_iter_seen = info.iter > max_iter_seen ? info.iter : max_iter_seen;
            if (dmax > 1e-6 * umax)
                fprintf(stderr, "trial %d general %d: max |dU| %.3g iter %d mu %.3g kkt %.3g\n", trial, general, dmax, info.iter, info.mu, dense_kkt_residual(n, H, f, bounds ? p->lb : NULL, bounds ? p->ub : NULL, Um));
            assert_true(dmax < 1e-6 * umax);
            assert_true(dense_kkt_residual(n, H, f, bounds ? p->lb : NULL, bounds ? p->ub : NULL, Um) < 1e-6);
            /* active flags agree with the reference's active set */
            if (bounds && !general) {
                size_t act = 0;
                for (size_t k = 0; k < N; k++)
                    for (size_t i = 0; i < nu; i++) {
                        signed char a = gait_mpc_active(m, k)[i];
                        int at_lo = fabs(U[k * nu + i] - p->lb[k * nu + i]) < 1e-7;
                        int at_hi = fabs(U[k * nu + i] - p->ub[k * nu + i]) < 1e-7;
                        if (a == -1)
                            assert_true(at_lo);
                        if (a == 1)
                            assert_true(at_hi);
                        act += a != 0;
                    }
                assert_int_equal(act, info.n_active);
                n_with_active += act > 0;
            }
            /* states are the rollout of the inputs */
            for (size_t k = 0; k < N; k++)
                for (size_t i = 0; i < nx; i++) {
                    double v = p->b[k][i];
                    for (size_t j = 0; j < nx; j++)
                        v += p->A[k][i * nx + j] * gait_mpc_x(m, k)[j];
                    for (size_t j = 0; j < nu; j++)
                        v += p->B[k][i * nu + j] * gait_mpc_u(m, k)[j];
                    assert_true(fabs(v - gait_mpc_x(m, k + 1)[i]) < 1e-9 * (1 + fabs(v)));
                }
            gait_mpc_cleanup(m);
        }
        free(H);
        free(f);
        free(U);
        free(p);
    }
    printf("problems with active bounds: %d of 36 bounded, most IPM iterations %d\n", n_with_active, max_iter_seen);
    assert_true(n_with_active >= 15);
}

static void test_no_alloc_and_status(void **state)
{
    (void)state;
    unsigned long long s = 99;
    prob *p = malloc(sizeof *p);
    make(&s, p, 6, 3, 10, 0.3);
    gait_mpc *m = load(p, 1, 0);
    gait_mpc_info info;
    /* the cold solve: the interior point's iteration count on this problem */
    gait_mpc_solve(m, p->x0, &info);
    int it0 = info.iter;
    if (alloc_count_available()) {
        alloc_count_arm();
        for (int i = 0; i < 5; i++)
            gait_mpc_solve(m, p->x0, &info);
        long n = alloc_count_disarm();
        assert_int_equal(n, 0);
    } else {
        printf("allocation count skipped: allocator not interposable (sanitizer build)\n");
        gait_mpc_solve(m, p->x0, &info);
    }
    assert_int_equal(info.status, GAIT_MPC_SOLVED);
    /* bounds active: by the interior point, or by an active-set solve
     * (the warm guess from the solves before, or crossover) */
    assert_true((info.iter > 0 || info.active_set) && info.n_active > 0);
    /* warm start: the same problem again needs no more iterations (than
     * the last or the cold solve: when the last one was an active-set solve,
     * iter = 0, its guess shifted one stage need not fit the same problem) */
    int it1 = info.iter > it0 ? info.iter : it0;
    gait_mpc_solve(m, p->x0, &info);
    printf("iterations: cold %d, repeated %d\n", it0, info.iter);
    assert_int_equal(info.status, GAIT_MPC_SOLVED);
    assert_true(info.iter <= it1 + 2);
    /* lb > ub is a status, not an error */
    double lb[3] = { 1, 1, 1 }, ub[3] = { 0, 0, 0 };
    gait_mpc_update_bounds(m, 2, lb, ub);
    assert_int_equal(gait_mpc_solve(m, p->x0, &info), GAIT_OK);
    assert_int_equal(info.status, GAIT_MPC_INFEASIBLE);
    gait_mpc_update_bounds(m, 2, NULL, NULL);
    double x0[6] = { NAN, 0, 0, 0, 0, 0 };
    assert_int_equal(gait_mpc_solve(m, x0, &info), GAIT_OK);
    assert_int_equal(info.status, GAIT_MPC_NONFINITE);
    assert_int_equal(gait_mpc_solve(m, NULL, &info), GAIT_EINVAL);
    gait_mpc_cleanup(m);
    gait_mpc_cleanup(NULL);
    assert_int_equal(gait_mpc_setup(&m, 0, 1, 1, 0, NULL, NULL), GAIT_EINVAL);
    free(p);
}

/* The active-set shortcut along a closed loop on a time-invariant problem
 * (the previous solution shifted one stage is then close to the next
 * optimum): it must be taken, with at most one factorisation when the
 * shifted guess is right, and agree with the interior point alone (settings.active_set =
 * 0, tight tol) and with the dense reference: inputs, active flags,
 * objective. Also the cached factorisation: a second solve with unchanged
 * A, B, Q, S, R and no bounds reuses it (n_factor 0) and gives the same
 * solution as a fresh workspace. */
static void test_active_set_shortcut(void **state)
{
    (void)state;
    unsigned long long s = 7;
    int n_shortcut = 0, n_one_factor = 0, n_steps = 0, n_with_active = 0;
    for (int trial = 0; trial < 6; trial++) {
        prob *p = malloc(sizeof *p);
        size_t nx = 3 + (size_t)trial % 3, nu = 1 + (size_t)trial % 3, N = 8 + (size_t)trial % 4;
        make(&s, p, nx, nu, N, 0.4);
        for (size_t k = 1; k < N; k++) { /* time-invariant stages */
            memcpy(p->A[k], p->A[0], sizeof p->A[0]);
            memcpy(p->B[k], p->B[0], sizeof p->B[0]);
            memcpy(p->b[k], p->b[0], sizeof p->b[0]);
            memcpy(p->Q[k], p->Q[0], sizeof p->Q[0]);
            memcpy(p->S[k], p->S[0], sizeof p->S[0]);
            memcpy(p->R[k], p->R[0], sizeof p->R[0]);
            memcpy(p->q[k], p->q[0], sizeof p->q[0]);
            memcpy(p->r[k], p->r[0], sizeof p->r[0]);
            memcpy(p->lb + k * nu, p->lb, nu * sizeof *p->lb);
            memcpy(p->ub + k * nu, p->ub, nu * sizeof *p->ub);
        }
        gait_mpc *m = load(p, 1, 0), *ip = load(p, 1, 0);
        gait_mpc_settings set;
        gait_mpc_settings_default(&set);
        set.tol = 1e-13;
        set.active_set = 0;
        gait_mpc_cleanup(ip);
        assert_int_equal(gait_mpc_setup(&ip, nx, nu, N, 0, &set, NULL), GAIT_OK);
        for (size_t k = 0; k <= N; k++) {
            gait_mpc_update_cost(ip, k, p->Q[k], k < N ? p->S[k] : NULL, k < N ? p->R[k] : NULL,
                                 p->q[k], k < N ? p->r[k] : NULL);
            if (k < N) {
                gait_mpc_update_dynamics(ip, k, p->A[k], p->B[k], p->b[k]);
                gait_mpc_update_bounds(ip, k, p->lb + k * nu, p->ub + k * nu);
            }
        }
        size_t n = N * nu;
        double *H = malloc(n * n * sizeof *H), *f = malloc(n * sizeof *f), *U = malloc(n * sizeof *U);
        for (int step = 0; step < 12; step++) {
            gait_mpc_info ia, ib;
            assert_int_equal(gait_mpc_solve(m, p->x0, &ia), GAIT_OK);
            assert_int_equal(gait_mpc_solve(ip, p->x0, &ib), GAIT_OK);
            assert_int_equal(ia.status, GAIT_MPC_SOLVED);
            assert_int_equal(ib.status, GAIT_MPC_SOLVED);
            assert_int_equal(ib.active_set, 0);
            reference(p, 1, U, H, f);
            n_steps++;
            n_shortcut += ia.active_set;
            /* at most one: none when the stages, bounds and fixed inputs are
             * those of the last factorisation (kept, see factorize) */
            n_one_factor += ia.active_set && ia.n_factor <= 1;
            n_with_active += ia.n_active > 0;
            double dmax = 0, umax = 1;
            for (size_t k = 0; k < N; k++)
                for (size_t i = 0; i < nu; i++) {
                    double a = gait_mpc_u(m, k)[i], b = gait_mpc_u(ip, k)[i];
                    umax = fmax(umax, fabs(U[k * nu + i]));
                    dmax = fmax(dmax, fmax(fabs(a - b), fabs(a - U[k * nu + i])));
                    assert_true(a >= p->lb[k * nu + i] && a <= p->ub[k * nu + i]);
                    /* same active flags as the interior point's */
                    assert_int_equal(gait_mpc_active(m, k)[i], gait_mpc_active(ip, k)[i]);
                }
            if (dmax > 1e-6 * umax)
                fprintf(stderr, "trial %d step %d: max |dU| %.3g (active set %d)\n", trial, step, dmax,
                        ia.active_set);
            assert_true(dmax < 1e-6 * umax);
            assert_int_equal(ia.n_active, ib.n_active);
            assert_true(fabs(ia.objective - ib.objective) < 1e-8 * (1 + fabs(ib.objective)));
            /* closed loop: apply u_0 */
            double xn[MX];
            for (size_t i = 0; i < nx; i++) {
                double v = p->b[0][i];
                for (size_t j = 0; j < nx; j++)
                    v += p->A[0][i * nx + j] * p->x0[j];
                for (size_t j = 0; j < nu; j++)
                    v += p->B[0][i * nu + j] * gait_mpc_u(m, 0)[j];
                xn[i] = v;
            }
            memcpy(p->x0, xn, nx * sizeof *xn);
        }
        /* cached factorisation: unchanged matrices, bounds removed */
        for (size_t k = 0; k < N; k++)
            gait_mpc_update_bounds(m, k, NULL, NULL);
        gait_mpc_info i1, i2;
        gait_mpc_solve(m, p->x0, &i1);
        assert_int_equal(i1.n_factor, 1);
        for (size_t k = 0; k < N; k++)
            gait_mpc_update_dynamics(m, k, p->A[k], p->B[k], p->b[k]); /* same data */
        p->x0[0] += 0.5;
        gait_mpc_solve(m, p->x0, &i2);
        assert_int_equal(i2.status, GAIT_MPC_SOLVED);
        assert_int_equal(i2.n_factor, 0);
        gait_mpc *fresh = load(p, 0, 0);
        gait_mpc_info i3;
        gait_mpc_solve(fresh, p->x0, &i3);
        assert_int_equal(i3.n_factor, 1);
        for (size_t k = 0; k < N; k++)
            for (size_t i = 0; i < nu; i++)
                assert_true(gait_mpc_u(m, k)[i] == gait_mpc_u(fresh, k)[i]);
        /* a changed matrix invalidates it */
        p->A[1][0] += 0.01;
        gait_mpc_update_dynamics(m, 1, p->A[1], p->B[1], p->b[1]);
        gait_mpc_solve(m, p->x0, &i2);
        assert_int_equal(i2.n_factor, 1);
        gait_mpc_cleanup(fresh);
        gait_mpc_cleanup(m);
        gait_mpc_cleanup(ip);
        free(H);
        free(f);
        free(U);
        free(p);
    }
    printf("closed loop: %d steps, %d with active bounds, %d by active set (%d with at most one factorisation)\n",
           n_steps, n_with_active, n_shortcut, n_one_factor);
    assert_true(n_with_active >= n_steps / 2);
    assert_true(n_shortcut >= n_with_active / 2);
    assert_true(n_one_factor >= 10);
}

/* gait_mpc_shift_dynamics: after a solve, shifting the stages' dynamics
 * and giving the last stage new ones is the same problem as a fresh
 * workspace loaded with the shifted dynamics (same costs and bounds per
 * stage index): bitwise the same solution without bounds (the same plain
 * factorisation and solve), to the solver's tolerance with them (the
 * shifted workspace starts from its active-set guess). N = 1 included. */
static void test_shift_dynamics(void **state)
{
    (void)state;
    unsigned long long s = 11;
    for (int trial = 0; trial < 4; trial++) {
        size_t nx = 3 + (size_t)trial, nu = 1 + (size_t)trial % 3, N = trial == 3 ? 1 : 6 + (size_t)trial;
        prob *p = malloc(sizeof *p), *pa = malloc(sizeof *pa), *pb = malloc(sizeof *pb);
        make(&s, p, nx, nu, N + 1, 0.4);
        *pa = *p;
        pa->N = N;
        memcpy(pa->Q[N], p->Q[N + 1], sizeof p->Q[0]);
        memcpy(pa->q[N], p->q[N + 1], sizeof p->q[0]);
        *pb = *pa;
        for (size_t k = 0; k < N; k++) {
            memcpy(pb->A[k], p->A[k + 1], sizeof p->A[0]);
            memcpy(pb->B[k], p->B[k + 1], sizeof p->B[0]);
            memcpy(pb->b[k], p->b[k + 1], sizeof p->b[0]);
        }
        for (int bounds = 0; bounds < 2; bounds++) {
            gait_mpc *ma = load(pa, bounds, 0), *mb = load(pb, bounds, 0);
            gait_mpc_info ia, ib;
            assert_int_equal(gait_mpc_solve(ma, pa->x0, &ia), GAIT_OK);
            assert_int_equal(gait_mpc_shift_dynamics(ma), GAIT_OK);
            assert_int_equal(gait_mpc_update_dynamics(ma, N - 1, p->A[N], p->B[N], p->b[N]), GAIT_OK);
            assert_int_equal(gait_mpc_solve(ma, pa->x0, &ia), GAIT_OK);
            assert_int_equal(gait_mpc_solve(mb, pb->x0, &ib), GAIT_OK);
            assert_int_equal(ia.status, GAIT_MPC_SOLVED);
            assert_int_equal(ib.status, GAIT_MPC_SOLVED);
            assert_true(ia.n_factor >= 1); /* every stage's factor was void */
            for (size_t k = 0; k < N; k++)
                for (size_t i = 0; i < nu; i++) {
                    double a = gait_mpc_u(ma, k)[i], b = gait_mpc_u(mb, k)[i];
                    if (!bounds)
                        assert_true(a == b);
                    else
                        assert_true(fabs(a - b) < 1e-6 * (1 + fabs(b)));
                }
            gait_mpc_cleanup(ma);
            gait_mpc_cleanup(mb);
        }
        free(p);
        free(pa);
        free(pb);
    }
    assert_int_equal(gait_mpc_shift_dynamics(NULL), GAIT_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vs_dense),
        cmocka_unit_test(test_no_alloc_and_status),
        cmocka_unit_test(test_active_set_shortcut),
        cmocka_unit_test(test_shift_dynamics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
