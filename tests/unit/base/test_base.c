/* Unit tests of core/src/base: error records and the small dense solvers,
 * checked against a slow reference (explicit products, residuals). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "base/la.h"
#include "gait/error.h"
#include "gait/trial.h"
#include "testutil.h"

static void test_error_set(void **state)
{
    (void)state;
    gait_error e;
    gait_error_clear(&e);
    int rc = gait_error_set(&e, GAIT_EFORMAT, "%s: frame %d", "x.c3d", 12);
    assert_int_equal(rc, GAIT_EFORMAT);
    assert_int_equal(e.code, GAIT_EFORMAT);
    assert_string_equal(e.msg, "x.c3d: frame 12");
    gait_error_prefix(&e, "reading %s: ", "trial");
    assert_string_equal(e.msg, "reading trial: x.c3d: frame 12");
    assert_int_equal(gait_error_set(NULL, GAIT_EIO, "ignored"), GAIT_EIO);
    assert_string_equal(gait_strerror(GAIT_ERANGE), "size beyond limits");
}

static void random_spd(unsigned long long *s, size_t n, double *A)
{
    double M[64];
    for (size_t i = 0; i < n * n; i++)
        M[i] = gait_test_rand(s, -1, 1);
    gait_la_gemm_nt(n, n, n, M, M, A);
    for (size_t i = 0; i < n; i++)
        A[i * n + i] += (double)n;
}

static void test_chol_lu(void **state)
{
    (void)state;
    unsigned long long s = 42;
    for (size_t n = 1; n <= 8; n++) {
        double A[64], L[64], b[8], x[8], r[8];
        random_spd(&s, n, A);
        memcpy(L, A, sizeof A);
        assert_int_equal(gait_la_chol(n, L), 0);
        for (size_t i = 0; i < n; i++)
            b[i] = x[i] = gait_test_rand(&s, -1, 1);
        gait_la_chol_solve(n, L, x);
        gait_la_gemv(n, n, A, x, r);
        assert_true(gait_la_max_rel_diff(n, r, b, 1.0) < 1e-12);

        int piv[8];
        memcpy(L, A, sizeof A);
        L[0] = -L[0]; /* non-symmetric, still regular */
        double A2[64];
        memcpy(A2, L, sizeof A2);
        assert_int_equal(gait_la_lu(n, L, piv), 0);
        memcpy(x, b, sizeof x);
        gait_la_lu_solve(n, L, piv, x);
        gait_la_gemv(n, n, A2, x, r);
        assert_true(gait_la_max_rel_diff(n, r, b, 1.0) < 1e-12);
    }
    double notpd[4] = { 1, 2, 2, 1 };
    assert_int_equal(gait_la_chol(2, notpd), -1);
}

static void test_trial(void **state)
{
    (void)state;
    gait_trial *t = NULL;
    gait_error e;
    assert_int_equal(gait_trial_create(&t, 10, 3, 0.0, &e), GAIT_EINVAL);
    assert_null(t);
    assert_int_equal(gait_trial_create(&t, GAIT_TRIAL_MAX_FRAMES, GAIT_TRIAL_MAX_POINTS, 100, &e), GAIT_ERANGE);
    assert_int_equal(gait_trial_create(&t, 10, 3, 100.0, &e), 0);
    assert_true(isnan(gait_trial_point(t, 9, 2)[0]));
    assert_null(gait_trial_point(t, 10, 0));
    assert_int_equal(gait_trial_set_label(t, 1, "  Bob:LASI  ", &e), 0);
    assert_string_equal(gait_trial_label(t, 1), "Bob:LASI");
    assert_int_equal(gait_trial_find(t, "lasi"), 1);
    assert_int_equal(gait_trial_find(t, "RASI"), GAIT_ENOTFOUND);
    gait_event ev = { GAIT_EVENT_HEEL_STRIKE, GAIT_SIDE_LEFT, 0.5, "Foot Strike" };
    assert_int_equal(gait_trial_add_event(t, &ev, &e), 0);
    ev.time_s = 0.1;
    assert_int_equal(gait_trial_add_event(t, &ev, &e), 0);
    gait_trial_sort_events(t);
    assert_true(gait_trial_event(t, 0)->time_s == 0.1);
    assert_int_equal(gait_trial_set_plates(t, 2, 40, 400.0, &e), 0);
    gait_trial_plate(t, 1)[39].force[2] = 700.0;
    gait_trial *c = NULL;
    assert_int_equal(gait_trial_clone(t, &c, &e), 0);
    assert_true(gait_trial_plate_const(c, 1)[39].force[2] == 700.0);
    assert_int_equal((int)gait_trial_n_events(c), 2);
    gait_trial_free(c);
    /* with points added: every frame's old points where they were, the new
     * ones unmeasured and P-labelled, the rest (plates, events) copied */
    gait_trial_xyz(t)[(7 * 3 + 2) * 3 + 1] = 0.25;
    gait_trial_xyz(t)[(9 * 3 + 0) * 3 + 2] = -1.5;
    assert_int_equal(gait_trial_clone_points(t, 2, &c, &e), 0);
    assert_int_equal((int)gait_trial_n_points(c), 5);
    assert_int_equal((int)gait_trial_n_frames(c), 10);
    assert_true(gait_trial_point(c, 7, 2)[1] == 0.25);
    assert_true(gait_trial_point(c, 9, 0)[2] == -1.5);
    assert_true(isnan(gait_trial_point(c, 9, 3)[0]) && isnan(gait_trial_point(c, 0, 4)[2]));
    assert_string_equal(gait_trial_label(c, 1), "Bob:LASI");
    assert_string_equal(gait_trial_label(c, 4), "P5");
    assert_true(gait_trial_plate_const(c, 1)[39].force[2] == 700.0);
    assert_int_equal((int)gait_trial_n_events(c), 2);
    gait_trial_free(c);
    assert_int_equal(gait_trial_clone_points(t, (size_t)GAIT_TRIAL_MAX_POINTS + 1, &c, &e), GAIT_ERANGE);
    gait_trial_free(t);
    gait_trial_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_set),
        cmocka_unit_test(test_chol_lu),
        cmocka_unit_test(test_trial),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
