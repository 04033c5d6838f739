/* Inverse dynamics on a step produced by the simulator (gait/sim.h): the
 * MPC tracks a ballistic single-support reference on the nonlinear 7-link
 * pinned model and records, per control step, the state (z, z') and the
 * torques u it applied. With z'' from the model's forward dynamics under
 * those torques, the bottom-up Newton-Euler with the whole-body ground
 * load must give u back (hips, knees, ankles of both legs) to 1e-6 N m. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "exact.h"
#include "gait/invdyn.h"
#include "gait/model.h"
#include "gait/sim.h"
#include "testutil.h"

/* a normal step (as in the simulator's own tests), gait/model.h angles */
static const double Z0_7[7] = { -0.05, 0.30, -0.25, 0.18, -0.85, 0.0, -0.6 };
static const double ZT_7[7] = { -0.05, -0.28, 0.38, -0.35, 0.22, 0.15, 0.2 };

static void test_sim_step(void **state)
{
    (void)state;
    gait_error err;
    gait_sim_body b = { 70.0, 0.50, 0.42, 0.42, 0.25, { 0.05, 0.07 } };
    gait_model *m = NULL;
    assert_int_equal(gait_sim_model_create(&m, 7, &b, 0.5, 1, &err), GAIT_OK);
    gait_model_data *d = NULL;
    assert_int_equal(gait_model_data_create(m, &d, &err), 0);
    gait_sim_options o;
    gait_sim_options_default(&o, m);
    gait_sim *s = NULL;
    assert_int_equal(gait_sim_setup(&s, m, &o, &err), GAIT_OK);
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    assert_int_equal(gait_sim_reference_ballistic(&r, m, GAIT_SIM_FEET_FOLLOW, Z0_7, ZT_7, 0.40,
                                                  &bs, &err), GAIT_OK);
    gait_sim_stats st;
    assert_int_equal(gait_sim_run(s, r, 0.40, Z0_7, NULL, NULL, &st, &err), GAIT_OK);
    assert_int_equal(st.status, GAIT_SIM_OK);
    const gait_model_spec *sp = gait_model_get_spec(m);
    gait_dyn_body body;
    assert_int_equal(gait_dyn_body_from_model(sp, GAIT_SIDE_RIGHT, &body, &err), 0);
    size_t n = gait_sim_n_samples(s), nseg = gait_model_nseg(m);
    double worst = 0.0, peak = 0.0;
    for (size_t i = 0; i < n; i++) {
        const gait_sim_sample *q = gait_sim_sample_at(s, i);
        double zdd[GAIT_MODEL_MAX_NQ];
        assert_int_equal(gait_model_forward(m, d, q->z, q->zd, q->u, NULL, 0, zdd, &err), 0);
        exact e;
        assert_int_equal(exact_state(m, d, q->z, q->zd, zdd, &e), 0);
        double ext[3];
        exact_whole_body_load(sp, nseg, &e, zdd, ext);
        for (int L = 0; L < 2; L++) {
            gait_dyn_link_state ls[4];
            exact_leg_states(3, &e, q->zd, zdd, L, ls);
            double M[3];
            assert_int_equal(gait_dyn_chain(body.leg[L == 0 ? 1 : 0], ls, 3, sp->gravity,
                                            L == 0 ? ext : NULL, 2, M, NULL, &err), 0);
            for (size_t j = 0; j < 3; j++) {
                double ref = q->u[2 * j + (size_t)L];
                if (fabs(ref) > peak)
                    peak = fabs(ref);
                if (fabs(M[j] - ref) > worst)
                    worst = fabs(M[j] - ref);
            }
        }
    }
    printf("simulator step (MPC on the 7-link model, %zu control samples): applied torques "
           "recovered to %.3g N m (peak %.1f N m)\n", n, worst, peak);
    assert_true(n > 10);
    assert_true(worst < 1e-6);
    gait_sim_reference_free(r);
    gait_sim_cleanup(s);
    gait_model_data_free(d);
    gait_sim_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sim_step),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
