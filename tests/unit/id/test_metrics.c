/* Performance figures against hand-computed values and slow references. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <cmocka.h>

#include "gait/eval.h"
#include "testutil.h"

static void test_eer_hand(void **state)
{
    (void)state;
    /* genuine 1..4, impostor 3..6: at t = 3.5 FNMR = 1/4 (4 > 3.5),
     * FMR = 1/4 (3 <= 3.5): EER = 0.25 */
    const double gen[] = { 1, 2, 3, 4 }, imp[] = { 3.5 + 0.25, 5, 6, 3 };
    double eer, thr;
    assert_int_equal(gait_eval_eer(gen, 4, imp, 4, &eer, &thr, NULL), 0);
    assert_true(fabs(eer - 0.25) < 1e-12);
    /* separable: EER 0 */
    const double g2[] = { 0.1, 0.2 }, i2[] = { 1, 2, 3 };
    assert_int_equal(gait_eval_eer(g2, 2, i2, 3, &eer, &thr, NULL), 0);
    assert_true(eer < 1e-12);
    assert_true(thr >= 0.2 && thr < 1.0);
    /* reversed: EER 1 */
    assert_int_equal(gait_eval_eer(i2, 3, g2, 2, &eer, NULL, NULL), 0);
    assert_true(eer > 1.0 - 1e-12);
    assert_int_equal(gait_eval_eer(gen, 0, imp, 4, &eer, NULL, NULL), GAIT_ENODATA);
}

/* slow reference of the EER: min over thresholds of max(FMR, FNMR) and the
 * crossing lies between the min-max and the max-min */
static void test_eer_random(void **state)
{
    (void)state;
    unsigned long long seed = 5;
    for (int rep = 0; rep < 20; rep++) {
        double gen[200], imp[300];
        for (int i = 0; i < 200; i++)
            gen[i] = gait_test_rand(&seed, 0, 1) + gait_test_rand(&seed, 0, 1);
        for (int i = 0; i < 300; i++)
            imp[i] = 0.8 + gait_test_rand(&seed, 0, 1) + gait_test_rand(&seed, 0, 1);
        double eer;
        assert_int_equal(gait_eval_eer(gen, 200, imp, 300, &eer, NULL, NULL), 0);
        double best = 1.0;
        for (int k = 0; k < 500; k++) {
            double t = k < 200 ? gen[k] : imp[k - 200];
            double a = gait_eval_fmr(imp, 300, t), b = gait_eval_fnmr(gen, 200, t);
            double m = a > b ? a : b;
            if (m < best)
                best = m;
        }
        /* the interpolated crossing is within one step of the min-max */
        assert_true(eer <= best + 1e-12);
        assert_true(eer >= best - 1.0 / 200.0 - 1e-12);
    }
}

static void test_fnmr_at_fmr(void **state)
{
    (void)state;
    double imp[100], gen[10];
    for (int i = 0; i < 100; i++)
        imp[i] = 10.0 + i; /* 10 .. 109 */
    for (int i = 0; i < 10; i++)
        gen[i] = 5.0 + i; /* 5 .. 14 */
    double f, t;
    /* FMR <= 1 %: one impostor (10) may match: t just below 11 -> genuine
     * <= t: 5..10 (6 of 10) -> FNMR 0.4 */
    assert_int_equal(gait_eval_fnmr_at_fmr(gen, 10, imp, 100, 0.01, &f, &t, NULL), 0);
    assert_true(fabs(f - 0.4) < 1e-12);
    assert_true(t < 11.0 && t >= 10.0);
    assert_true(gait_eval_fmr(imp, 100, t) <= 0.01);
    /* 0 %: t below 10 -> 5..9 match -> FNMR 0.5 */
    assert_int_equal(gait_eval_fnmr_at_fmr(gen, 10, imp, 100, 0.0, &f, &t, NULL), 0);
    assert_true(fabs(f - 0.5) < 1e-12);
}

static void test_det_cmc_dir(void **state)
{
    (void)state;
    const double gen[] = { 1, 2 }, imp[] = { 2, 3 };
    double fmr[3], fnmr[3];
    assert_int_equal(gait_eval_det(gen, 2, imp, 2, 3, fmr, fnmr, NULL), 0);
    /* thresholds 1, 2, 3 */
    assert_true(fmr[0] == 0.0 && fnmr[0] == 0.5);
    assert_true(fmr[1] == 0.5 && fnmr[1] == 0.0);
    assert_true(fmr[2] == 1.0 && fnmr[2] == 0.0);
    const size_t rank[] = { 1, 1, 2, 0, 3 };
    double cmc[3];
    assert_int_equal(gait_eval_cmc(rank, 5, 3, cmc, NULL), 0);
    assert_true(fabs(cmc[0] - 0.4) < 1e-12 && fabs(cmc[1] - 0.6) < 1e-12 &&
                fabs(cmc[2] - 0.8) < 1e-12);
    /* DIR: unknown best 5, 6, 7, 8 (FPIR 0 -> t < 5); known correct at 1, 4, 6 */
    const int kc[] = { 1, 1, 1, 0 };
    const double kb[] = { 1, 4, 6, 2 }, ub[] = { 5, 6, 7, 8 };
    double dir, t;
    assert_int_equal(gait_eval_dir_at_fpir(kc, kb, 4, ub, 4, 0.01, &dir, &t, NULL), 0);
    assert_true(fabs(dir - 0.5) < 1e-12);
    assert_true(t < 5.0);
    assert_int_equal(gait_eval_dir_at_fpir(kc, kb, 4, ub, 4, 0.25, &dir, &t, NULL), 0);
    assert_true(fabs(dir - 0.5) < 1e-12); /* t just below 6: 6 does not pass */
    assert_int_equal(gait_eval_dir_at_fpir(kc, kb, 4, ub, 4, 0.5, &dir, &t, NULL), 0);
    assert_true(fabs(dir - 0.75) < 1e-12);
}

static void test_auc(void **state)
{
    (void)state;
    unsigned long long seed = 11;
    double p[150], q[170];
    for (int i = 0; i < 150; i++)
        p[i] = floor(gait_test_rand(&seed, 0, 20)) + 3; /* ties on purpose */
    for (int i = 0; i < 170; i++)
        q[i] = floor(gait_test_rand(&seed, 0, 20));
    double auc;
    assert_int_equal(gait_eval_auc(p, 150, q, 170, &auc, NULL), 0);
    double u = 0.0; /* O(n^2) reference */
    for (int i = 0; i < 150; i++)
        for (int j = 0; j < 170; j++)
            u += p[i] > q[j] ? 1.0 : (p[i] == q[j] ? 0.5 : 0.0);
    assert_true(fabs(auc - u / (150.0 * 170.0)) < 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eer_hand),
        cmocka_unit_test(test_eer_random),
        cmocka_unit_test(test_fnmr_at_fmr),
        cmocka_unit_test(test_det_cmc_dir),
        cmocka_unit_test(test_auc),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
