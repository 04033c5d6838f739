/* Brute-force matcher: distances and top-k against a slow double-precision
 * reference; ties, padding, k > n; no allocation per query; the OpenCV
 * BFMatcher peer agrees. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <cmocka.h>

#include "alloc_count.h"
#include "gait/cvstats.h"
#include "gait/match.h"
#include "testutil.h"

static float *random_rows(size_t n, size_t dim, size_t stride, unsigned long long *seed)
{
    float *g = gait_match_alloc(n * stride);
    assert_non_null(g);
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < dim; k++)
            g[i * stride + k] = (float)gait_test_rand(seed, -1.0, 1.0);
    return g;
}

/* reference: d2 in double, then a full selection by repeated minimum */
static double ref_d2(const float *a, const float *b, size_t dim)
{
    double s = 0.0;
    for (size_t k = 0; k < dim; k++) {
        double d = (double)a[k] - (double)b[k];
        s += d * d;
    }
    return s;
}

static void test_stride(void **state)
{
    (void)state;
    assert_int_equal(gait_match_stride(1), 16);
    assert_int_equal(gait_match_stride(16), 16);
    assert_int_equal(gait_match_stride(17), 32);
    assert_int_equal(gait_match_stride(64), 64);
    float *p = gait_match_alloc(5);
    assert_non_null(p);
    assert_int_equal((uintptr_t)p % GAIT_MATCH_ALIGN_BYTES, 0);
    for (int i = 0; i < 5; i++)
        assert_true(p[i] == 0.0f);
    gait_match_free(p);
}

static void test_dist_and_knn(void **state)
{
    (void)state;
    unsigned long long seed = 42;
    const size_t dims[] = { 3, 16, 37, 64 };
    for (size_t di = 0; di < 4; di++) {
        size_t dim = dims[di], stride = gait_match_stride(dim), n = 1500;
        float *g = random_rows(n, dim, stride, &seed);
        float *q = random_rows(1, dim, stride, &seed);
        float *d2 = gait_match_alloc(n);
        gait_match_dist2(g, n, stride, q, d2);
        double *ref = malloc(n * sizeof *ref);
        for (size_t i = 0; i < n; i++) {
            ref[i] = ref_d2(g + i * stride, q, dim);
            assert_true(fabs(d2[i] - ref[i]) <= 1e-5 * (1.0 + ref[i]));
        }
        const size_t ks[] = { 1, 5, 50 };
        for (size_t ki = 0; ki < 3; ki++) {
            size_t k = ks[ki];
            uint32_t idx[50];
            float best[50];
            size_t got = gait_match_knn(g, n, stride, q, k, idx, best);
            assert_int_equal(got, k);
            /* reference selection */
            unsigned char *taken = calloc(n, 1);
            for (size_t r = 0; r < k; r++) {
                size_t m = n;
                for (size_t i = 0; i < n; i++)
                    if (!taken[i] && (m == n || ref[i] < ref[m]))
                        m = i;
                taken[m] = 1;
                assert_int_equal(idx[r], m);
                assert_true(fabs(best[r] - ref[m]) <= 1e-5 * (1.0 + ref[m]));
                if (r)
                    assert_true(best[r] >= best[r - 1]);
            }
            free(taken);
        }
        free(ref);
        gait_match_free(g);
        gait_match_free(q);
        gait_match_free(d2);
    }
}

static void test_ties_and_small(void **state)
{
    (void)state;
    size_t stride = 16, n = 6;
    float *g = gait_match_alloc(n * stride);
    float *q = gait_match_alloc(stride);
    /* rows at distance 1, 0, 1, 2, 0, 1 from the query (origin) */
    const float x[] = { 1, 0, -1, 1.41421356f, 0, 1 };
    for (size_t i = 0; i < n; i++)
        g[i * stride + (i == 3 ? 1 : 0)] = x[i];
    g[3 * stride] = 1.41421356f; /* row 3: (1.414, 1.414...) -> 4 */
    uint32_t idx[10];
    float d2[10];
    size_t got = gait_match_knn(g, n, stride, q, 10, idx, d2);
    assert_int_equal(got, n);
    const uint32_t want[] = { 1, 4, 0, 2, 5, 3 }; /* ties broken by index */
    for (size_t i = 0; i < n; i++)
        assert_int_equal(idx[i], want[i]);
    assert_int_equal(gait_match_knn(g, 0, stride, q, 3, idx, d2), 0);
    /* top-k of a score array with a NaN: the NaN never enters */
    const float sc[] = { 3, NAN, 1, 2 };
    got = gait_match_topk(sc, 4, 4, idx, d2);
    assert_int_equal(got, 3);
    assert_int_equal(idx[0], 2);
    assert_int_equal(idx[1], 3);
    assert_int_equal(idx[2], 0);
    gait_match_free(g);
    gait_match_free(q);
}

static void test_no_alloc(void **state)
{
    (void)state;
    if (!alloc_count_available()) {
        print_message("allocation count unavailable (sanitizer): skipped\n");
        return;
    }
    unsigned long long seed = 7;
    size_t dim = 64, stride = 64, n = 10000;
    float *g = random_rows(n, dim, stride, &seed);
    float *q = random_rows(1, dim, stride, &seed);
    uint32_t idx[10];
    float d2[10];
    alloc_count_arm();
    for (int r = 0; r < 10; r++)
        gait_match_knn(g, n, stride, q, 10, idx, d2);
    long calls = alloc_count_disarm();
    assert_int_equal(calls, 0);
    gait_match_free(g);
    gait_match_free(q);
}

static void test_opencv_peer(void **state)
{
    (void)state;
    unsigned long long seed = 99;
    size_t dim = 24, stride = gait_match_stride(dim), n = 800, k = 5;
    float *g = random_rows(n, dim, stride, &seed);
    float *q = random_rows(1, dim, stride, &seed);
    const gait_cv_matcher_kind kinds[] = { GAIT_CV_BF_L2, GAIT_CV_FLANN };
    uint32_t idx[5];
    float d2[5];
    gait_match_knn(g, n, stride, q, k, idx, d2);
    for (int kk = 0; kk < 2; kk++) {
        gait_cv_matcher *m = NULL;
        gait_error err;
        assert_int_equal(gait_cv_matcher_setup(&m, kinds[kk], g, n, dim, stride, &err), 0);
        int cidx[5];
        float cd[5];
        size_t got = 0;
        assert_int_equal(gait_cv_matcher_knn(m, q, k, cidx, cd, &got, &err), 0);
        assert_int_equal(got, k);
        if (kinds[kk] == GAIT_CV_BF_L2) /* exact: same neighbours */
            for (size_t i = 0; i < k; i++) {
                assert_int_equal((uint32_t)cidx[i], idx[i]);
                assert_true(fabs((double)cd[i] * cd[i] - d2[i]) < 1e-4);
            }
        else /* approximate: the nearest one at least */
            assert_true((double)cd[0] * cd[0] >= d2[0] - 1e-4);
        gait_cv_matcher_cleanup(m);
    }
    gait_cv_matcher_cleanup(NULL);
    gait_match_free(g);
    gait_match_free(q);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stride),
        cmocka_unit_test(test_dist_and_knn),
        cmocka_unit_test(test_ties_and_small),
        cmocka_unit_test(test_no_alloc),
        cmocka_unit_test(test_opencv_peer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
