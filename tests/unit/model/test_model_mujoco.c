/* Independent oracle for core/src/model: the same chain as MJCF (mjchain.c,
 * built from the spec only), loaded by MuJoCo. For every variant and both
 * contact configurations, over 1000+ random states:
 *   mass matrix      J^T B J            vs mj_fullM(qM)
 *   bias             J^T h              vs qfrc_bias
 *   segment COMs     gait_model_points  vs xipos
 *   external force   J^T Q_ext          vs mj_applyFT
 *   forward dynamics z''                vs J qacc with qfrc_applied = J^T (C u + Q_ext)
 * where z = J q maps MuJoCo's relative joint angles to absolute ones.
 * Exit 77 (skip) when MuJoCo was not found at configure time. */
#include <stdio.h>

#ifndef GAIT_HAVE_MUJOCO
int main(void)
{
    printf("SKIP: MuJoCo (libmujoco-dev) not found at configure time\n");
    return 77;
}
#else

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <mujoco/mujoco.h>

#include "gait/model.h"
#include "mjchain.h"
#include "model_testlib.h"
#include "testutil.h"

#define NQ GAIT_MODEL_MAX_NQ
#define NU GAIT_MODEL_MAX_NU
#define NSTATES 1000

static double max_abs(size_t n, const double *a)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++)
        m = fmax(m, fabs(a[i]));
    return m;
}

/* Largest |a - b| relative to the largest |b| of the set (norm-wise), and
 * entry-wise relative with that floor scaled by 1e-6. */
static void rel_err(size_t n, const double *a, const double *ref, double *normwise,
                    double *entrywise)
{
    double s = fmax(max_abs(n, ref), 1e-300), nw = 0.0, ew = 0.0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(a[i] - ref[i]);
        nw = fmax(nw, d / s);
        ew = fmax(ew, d / fmax(fabs(ref[i]), 1e-6 * s));
    }
    *normwise = fmax(*normwise, nw);
    *entrywise = fmax(*entrywise, ew);
}

static void run_case(gait_model_variant v, gait_model_contact c, gait_bsp_table t, double *worst)
{
    gait_model_spec sp;
    assert_int_equal(gait_model_spec_default(&sp, v, c, t, 1.74, 71.0, NULL), 0);
    sp.contact_fraction = 0.35;
    sp.ground[0] = 0.4;
    sp.ground[1] = 0.02;
    /* A prosthetic-looking swing shank: lighter, COM higher, to make the
     * sides differ. */
    sp.seg[GAIT_SEG_SHANK2].mass *= 0.6;
    sp.seg[GAIT_SEG_SHANK2].com[0] *= 0.8;
    sp.seg[GAIT_SEG_SHANK2].com[1] = 0.01;
    gait_model *m;
    gait_model_data *d;
    assert_int_equal(gait_model_create(&sp, &m, NULL), 0);
    assert_int_equal(gait_model_data_create(m, &d, NULL), 0);
    size_t nq = gait_model_nq(m), nu = gait_model_nu(m), n = gait_model_nseg(m);

    static char xml[65536];
    mjchain ch;
    assert_int_equal(mjchain_xml(&sp, xml, sizeof xml, &ch), 0);
    char path[256], mjerr[1000];
    assert_int_equal(mjchain_write_temp(xml, path, sizeof path), 0);
    mjModel *mm = mj_loadXML(path, NULL, mjerr, sizeof mjerr);
    unlink(path);
    if (!mm)
        fail_msg("mj_loadXML: %s\n%s", mjerr, xml);
    mjData *md = mj_makeData(mm);
    assert_int_equal(mm->nv, (int)nq);
    assert_int_equal(mm->nq, (int)nq);

    double C[NQ * NU];
    gait_model_input_map(m, C);
    unsigned long long rng = 2024 + (unsigned)v * 3 + (unsigned)c;
    double eM[2] = {0, 0}, eh[2] = {0, 0}, ex[2] = {0, 0}, ef[2] = {0, 0}, ea[2] = {0, 0};
    for (int it = 0; it < NSTATES; it++) {
        double z[NQ], zd[NQ], q[NQ], qd[NQ], u[NU];
        mt_random_state(&rng, m, 0.8, 4.0, z, zd);
        for (size_t j = 0; j < nu; j++)
            u[j] = gait_test_rand(&rng, -60, 60);
        mjchain_abs_to_rel_coords(&ch, z, q);
        mjchain_abs_to_rel_coords(&ch, zd, qd);
        /* External force on the distal swing segment and on the trunk. */
        double pts[GAIT_PT_COUNT][2];
        assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
        gait_model_force f[2];
        f[0].segment = (int)n - 1 == GAIT_SEG_SHANK2 ? GAIT_SEG_SHANK2
                                                     : (n == 7 ? GAIT_SEG_FOOT2 : GAIT_SEG_TOE2);
        f[0].point[0] = pts[GAIT_PT_ANKLE2][0] + gait_test_rand(&rng, -0.1, 0.2);
        f[0].point[1] = pts[GAIT_PT_ANKLE2][1] + gait_test_rand(&rng, -0.1, 0.1);
        f[0].force[0] = gait_test_rand(&rng, -200, 200);
        f[0].force[1] = gait_test_rand(&rng, 0, 900);
        f[0].moment = gait_test_rand(&rng, -10, 10);
        f[1].segment = GAIT_SEG_TRUNK;
        f[1].point[0] = pts[GAIT_PT_TRUNK_TOP][0];
        f[1].point[1] = pts[GAIT_PT_TRUNK_TOP][1];
        f[1].force[0] = gait_test_rand(&rng, -80, 80);
        f[1].force[1] = gait_test_rand(&rng, -80, 80);
        f[1].moment = 0.0;

        double B[NQ * NQ], h[NQ], Qe[NQ], zdd[NQ];
        assert_int_equal(gait_model_mass_matrix(m, d, z, B, NULL), 0);
        assert_int_equal(gait_model_bias(m, d, z, zd, h, NULL), 0);
        assert_int_equal(gait_model_external(m, d, z, f, 2, Qe, NULL), 0);
        assert_int_equal(gait_model_forward(m, d, z, zd, u, f, 2, zdd, NULL), 0);

        double Qtot[NQ], Qrel[NQ];
        for (size_t i = 0; i < nq; i++) {
            Qtot[i] = Qe[i];
            for (size_t j = 0; j < nu; j++)
                Qtot[i] += C[i * nu + j] * u[j];
        }
        mjchain_to_rel_vector(&ch, Qtot, Qrel);
        for (size_t i = 0; i < nq; i++) {
            md->qpos[i] = q[i];
            md->qvel[i] = qd[i];
            md->qfrc_applied[i] = Qrel[i];
        }
        mj_forward(mm, md);

        double Brel[NQ * NQ], Mmj[NQ * NQ], hrel[NQ];
        mjchain_to_rel_matrix(&ch, B, Brel);
        mj_fullM(mm, Mmj, md->qM);
        rel_err(nq * nq, Brel, Mmj, &eM[0], &eM[1]);
        mjchain_to_rel_vector(&ch, h, hrel);
        rel_err(nq, hrel, md->qfrc_bias, &eh[0], &eh[1]);

        /* COMs: body k + 1 is segment ch.body_seg[k]. */
        double com_ours[2 * GAIT_MODEL_MAX_SEG], com_mj[2 * GAIT_MODEL_MAX_SEG];
        for (int k = 0; k < ch.nseg; k++) {
            int s = ch.body_seg[k];
            com_ours[2 * k] = pts[GAIT_PT_SEG_COM0 + s][0];
            com_ours[2 * k + 1] = pts[GAIT_PT_SEG_COM0 + s][1];
            com_mj[2 * k] = md->xipos[3 * (k + 1)];
            com_mj[2 * k + 1] = md->xipos[3 * (k + 1) + 1];
        }
        rel_err(2 * (size_t)ch.nseg, com_ours, com_mj, &ex[0], &ex[1]);

        /* External forces through mj_applyFT. */
        double qf[NQ], Qerel[NQ];
        memset(qf, 0, sizeof qf);
        for (int k = 0; k < 2; k++) {
            int body = mj_name2id(mm, mjOBJ_BODY, gait_segment_name(f[k].segment));
            assert_true(body > 0);
            mjtNum F[3] = {f[k].force[0], f[k].force[1], 0};
            mjtNum T[3] = {0, 0, f[k].moment};
            mjtNum P[3] = {f[k].point[0], f[k].point[1], 0};
            mj_applyFT(mm, md, F, T, P, body, qf);
        }
        mjchain_to_rel_vector(&ch, Qe, Qerel);
        rel_err(nq, Qerel, qf, &ef[0], &ef[1]);

        /* Forward dynamics: z'' = J qacc. */
        double zmj[NQ];
        for (size_t i = 0; i < nq; i++) {
            double s = 0.0;
            for (size_t j = 0; j < nq; j++)
                s += ch.J[i * nq + j] * md->qacc[j];
            zmj[i] = s;
        }
        rel_err(nq, zdd, zmj, &ea[0], &ea[1]);
    }
    /* MuJoCo's integrator option must not change qM or qfrc_bias (they are
     * computed before integration): reload with Euler and implicit. */
    static const char *const integ[2] = {"Euler", "implicit"};
    double eint = 0.0;
    for (int k = 0; k < 2; k++) {
        static char xml2[65536];
        char *at = strstr(xml, "integrator=\"RK4\"");
        assert_non_null(at);
        snprintf(xml2, sizeof xml2, "%.*sintegrator=\"%s\"%s", (int)(at - xml), xml, integ[k],
                 at + strlen("integrator=\"RK4\""));
        assert_int_equal(mjchain_write_temp(xml2, path, sizeof path), 0);
        mjModel *m2 = mj_loadXML(path, NULL, mjerr, sizeof mjerr);
        unlink(path);
        if (!m2)
            fail_msg("mj_loadXML (%s): %s", integ[k], mjerr);
        mjData *d2 = mj_makeData(m2);
        for (int it = 0; it < 50; it++) {
            double z[NQ], zd[NQ], q[NQ], qd[NQ], M1[NQ * NQ], M2[NQ * NQ];
            mt_random_state(&rng, m, 0.8, 4.0, z, zd);
            mjchain_abs_to_rel_coords(&ch, z, q);
            mjchain_abs_to_rel_coords(&ch, zd, qd);
            for (size_t i = 0; i < nq; i++) {
                md->qpos[i] = d2->qpos[i] = q[i];
                md->qvel[i] = d2->qvel[i] = qd[i];
                md->qfrc_applied[i] = 0.0;
            }
            mj_forward(mm, md);
            mj_forward(m2, d2);
            mj_fullM(mm, M1, md->qM);
            mj_fullM(m2, M2, d2->qM);
            for (size_t i = 0; i < nq * nq; i++)
                eint = fmax(eint, fabs(M1[i] - M2[i]));
            for (size_t i = 0; i < nq; i++)
                eint = fmax(eint, fabs(md->qfrc_bias[i] - d2->qfrc_bias[i]));
        }
        mj_deleteData(d2);
        mj_deleteModel(m2);
    }
    assert_true(eint == 0.0);
    printf("MuJoCo %d-link %-8s (%d states): max rel error norm-wise / entry-wise: "
           "M %.2e / %.2e, bias %.2e / %.2e, COM %.2e / %.2e, ext force %.2e / %.2e, "
           "qacc %.2e / %.2e\n",
           (int)v, mt_contact_name(c), NSTATES, eM[0], eM[1], eh[0], eh[1], ex[0], ex[1], ef[0],
           ef[1], ea[0], ea[1]);
    worst[0] = fmax(worst[0], fmax(eM[1], eh[1]));
    worst[1] = fmax(worst[1], fmax(ex[1], ef[1]));
    worst[2] = fmax(worst[2], ea[1]);
    mj_deleteData(md);
    mj_deleteModel(mm);
    gait_model_data_free(d);
    gait_model_free(m);
}

static void test_against_mujoco(void **state)
{
    (void)state;
    static const gait_model_variant vs[3] = {GAIT_MODEL_5LINK, GAIT_MODEL_7LINK, GAIT_MODEL_9LINK};
    double worst[3] = {0, 0, 0};
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++)
            run_case(vs[vi], ci ? GAIT_CONTACT_FLOATING : GAIT_CONTACT_PINNED,
                     (vi + ci) % 2 ? GAIT_BSP_DEMPSTER_WINTER : GAIT_BSP_DELEVA_MALE, worst);
    printf("MuJoCo %s: worst entry-wise relative error, M and bias %.2e, COM and external "
           "forces %.2e, forward dynamics %.2e\n",
           mj_versionString(), worst[0], worst[1], worst[2]);
    assert_true(worst[0] <= 1e-8);
    assert_true(worst[1] <= 1e-8);
    assert_true(worst[2] <= 1e-8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_mujoco),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
#endif
