/* OpenCV shim against independent references: PCA vs power iteration on
 * the covariance, eigen vs a 2 x 2 closed form, LDA vs Fisher's two-class
 * closed form. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <cmocka.h>

#include "base/la.h"
#include "gait/cvstats.h"
#include "testutil.h"

static void test_eigen(void **state)
{
    (void)state;
    /* [[2, 1], [1, 2]]: eigenvalues 3, 1; eigenvectors (1, 1)/sqrt2, (1, -1)/sqrt2 */
    const double A[4] = { 2, 1, 1, 2 };
    double ev[2], V[4];
    assert_int_equal(gait_cv_eigen_sym(A, 2, ev, V, NULL), 0);
    assert_true(fabs(ev[0] - 3) < 1e-12 && fabs(ev[1] - 1) < 1e-12);
    assert_true(fabs(fabs(V[0]) - M_SQRT1_2) < 1e-12 && fabs(V[0] - V[1]) < 1e-12);
}

static void test_pca(void **state)
{
    (void)state;
    enum { N = 200, D = 5 };
    unsigned long long seed = 1;
    double X[N * D];
    for (int i = 0; i < N; i++) {
        double a = gait_test_rand(&seed, -3, 3), b = gait_test_rand(&seed, -1, 1);
        for (int j = 0; j < D; j++)
            X[i * D + j] = 10 + a * (j + 1) + b * (j % 2 ? 1 : -1) + 0.01 * gait_test_rand(&seed, -1, 1);
    }
    double mean[D], basis[D * D], ev[D];
    size_t k = 0;
    assert_int_equal(gait_cv_pca(X, N, D, D, 0.999, mean, basis, ev, &k, NULL), 0);
    assert_int_equal(k, 2); /* two generating directions */
    /* reference: covariance (1/N) and power iteration for the top one */
    double C[D * D] = { 0 }, m[D] = { 0 };
    for (int i = 0; i < N; i++)
        for (int j = 0; j < D; j++)
            m[j] += X[i * D + j] / N;
    for (int i = 0; i < N; i++)
        for (int j = 0; j < D; j++)
            for (int l = 0; l < D; l++)
                C[j * D + l] += (X[i * D + j] - m[j]) * (X[i * D + l] - m[l]) / N;
    double v[D] = { 1, 1, 1, 1, 1 }, w[D];
    for (int it = 0; it < 500; it++) {
        gait_la_gemv(D, D, C, v, w);
        double nn = gait_la_norm2(D, w);
        for (int j = 0; j < D; j++)
            v[j] = w[j] / nn;
    }
    gait_la_gemv(D, D, C, v, w);
    double lambda = gait_la_dot(D, v, w);
    assert_true(fabs(ev[0] - lambda) < 1e-8 * lambda);
    assert_true(fabs(fabs(gait_la_dot(D, v, basis)) - 1.0) < 1e-8);
    for (int j = 0; j < D; j++)
        assert_true(fabs(mean[j] - m[j]) < 1e-12);
    assert_int_equal(gait_cv_pca(X, 1, D, 1, 0.9, mean, basis, ev, &k, NULL), GAIT_EINVAL);
}

static void test_lda(void **state)
{
    (void)state;
    enum { N = 300, D = 3 };
    unsigned long long seed = 2;
    double X[N * D];
    int lab[N];
    for (int i = 0; i < N; i++) {
        lab[i] = i % 2;
        double a = gait_test_rand(&seed, -1, 1), b = gait_test_rand(&seed, -1, 1),
               c = gait_test_rand(&seed, -1, 1);
        X[i * D + 0] = a + 0.8 * lab[i];
        X[i * D + 1] = 2 * b + a + 0.3 * lab[i];
        X[i * D + 2] = c - 0.5 * lab[i];
    }
    double W[D], ev[1];
    assert_int_equal(gait_cv_lda(X, lab, N, D, 1, W, ev, NULL), 0);
    double mu[2][D] = { { 0 } }, Sw[D * D] = { 0 };
    for (int i = 0; i < N; i++)
        for (int j = 0; j < D; j++)
            mu[lab[i]][j] += X[i * D + j] / (N / 2);
    for (int i = 0; i < N; i++)
        for (int j = 0; j < D; j++)
            for (int l = 0; l < D; l++)
                Sw[j * D + l] += (X[i * D + j] - mu[lab[i]][j]) * (X[i * D + l] - mu[lab[i]][l]);
    double w[D];
    for (int j = 0; j < D; j++)
        w[j] = mu[1][j] - mu[0][j];
    assert_int_equal(gait_la_chol(D, Sw), 0);
    gait_la_chol_solve(D, Sw, w);
    double c = gait_la_dot(D, W, w) / (gait_la_norm2(D, W) * gait_la_norm2(D, w));
    assert_true(fabs(fabs(c) - 1.0) < 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eigen),
        cmocka_unit_test(test_pca),
        cmocka_unit_test(test_lda),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
