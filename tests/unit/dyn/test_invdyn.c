/* Unit tests of gait/invdyn.h against independent sources:
 *  - the body model's floating-base Newton-Euler (gait_model_inverse) on
 *    random consistent states, 7 and 9 links;
 *  - the body model's forward dynamics (Lagrange mass matrix) under known
 *    torques: a simulated single-support motion whose applied torques the
 *    bottom-up recursion must recover to 1e-6 N m (exact kinematics), and
 *    the whole trial pipeline (sampled positions, central differences, a
 *    plate) to a fraction of a percent;
 *  - closed forms for the criteria, the centre-of-mass integration and the
 *    energetics; Welch's t by hand;
 *  - symmetry: a left and a right stride of a symmetric walker (one leg the
 *    other's copy half a stride later) get mirrored estimated forces;
 *  - statics: an estimated centre of pressure off the foot (a still pose,
 *    its centre of mass known) held at the foot's edge, flagged, the rest
 *    in the trunk residual; the double-support share against brute force;
 *  - bad input: NaN, gaps, a force without a foot, too few frames. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/kin.h"
#include "gait/model.h"
#include "alloc_count.h"
#include "gait/trial.h"
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "exact.h"

static int model_nl(gait_model_variant v)
{
    return v == GAIT_MODEL_5LINK ? 2 : v == GAIT_MODEL_7LINK ? 3 : 4;
}

/* ------------------------------------------------------------------------
 * 1. Against the model's floating-base Newton-Euler
 * ------------------------------------------------------------------------ */

static void check_floating(gait_model_variant v)
{
    gait_error err;
    gait_model_spec sp;
    assert_int_equal(gait_model_spec_default(&sp, v, GAIT_CONTACT_FLOATING,
                                             GAIT_BSP_DELEVA_MALE, 1.78, 74.0, &err), 0);
    /* a prosthetic right shank (leg 2): lighter, COM higher */
    sp.seg[GAIT_SEG_SHANK2].mass *= 0.6;
    sp.seg[GAIT_SEG_SHANK2].com[0] *= 0.7;
    sp.seg[GAIT_SEG_SHANK2].inertia *= 0.5;
    gait_model *m = NULL;
    gait_model_data *d = NULL;
    assert_int_equal(gait_model_create(&sp, &m, &err), 0);
    assert_int_equal(gait_model_data_create(m, &d, &err), 0);
    gait_dyn_body body;
    assert_int_equal(gait_dyn_body_from_model(&sp, GAIT_SIDE_LEFT, &body, &err), 0);
    size_t nseg = gait_model_nseg(m), nq = gait_model_nq(m), nl = (size_t)model_nl(v);
    assert_int_equal(body.n_links, nl);
    unsigned long long rs = 12345;
    double worst = 0.0, worst_com = 0.0;
    for (int trial = 0; trial < 50; trial++) {
        double z[GAIT_MODEL_MAX_NQ], zd[GAIT_MODEL_MAX_NQ], zdd[GAIT_MODEL_MAX_NQ];
        for (size_t i = 0; i < nq; i++) {
            z[i] = gait_test_rand(&rs, -0.5, 0.5);
            zd[i] = gait_test_rand(&rs, -3, 3);
            zdd[i] = gait_test_rand(&rs, -30, 30);
        }
        z[nseg] = 0.3;
        z[nseg + 1] = 0.95;
        exact e;
        assert_int_equal(exact_state(m, d, z, zd, zdd, &e), 0);
        /* a ground force on foot 1 (shank 1 with 5 links) at a sole point */
        int fseg = nl == 2 ? GAIT_SEG_SHANK1 : GAIT_SEG_FOOT1;
        const double *ank = e.pts[GAIT_PT_ANKLE1];
        gait_model_force gf = { fseg, { ank[0] + 0.03, ank[1] - 0.07 }, { 80.0, 700.0 }, 0.0 };
        gait_model_id id;
        assert_int_equal(gait_model_inverse(m, d, z, zd, zdd, &gf, 1, &id, &err), 0);
        for (int L = 0; L < 2; L++) {
            gait_dyn_link_state st[4];
            exact_leg_states(nl, &e, zd, zdd, L, st);
            /* the COM from the fractions must be the model's COM point */
            for (size_t i = 0; i < nl; i++) {
                const gait_dyn_segment *bs = &body.leg[L][i];
                double v2[2] = { st[i].dist[0] - st[i].prox[0], st[i].dist[1] - st[i].prox[1] };
                double c[2] = { st[i].prox[0] + bs->com_long * v2[0] - bs->com_perp * v2[1],
                                st[i].prox[1] + bs->com_long * v2[1] + bs->com_perp * v2[0] };
                const double *mc = e.pts[GAIT_PT_SEG_COM0 + exact_leg_seg[L][i]];
                double dc = hypot(c[0] - mc[0], c[1] - mc[1]);
                if (dc > worst_com)
                    worst_com = dc;
            }
            double ext[3] = { gf.force[0], gf.force[1],
                              gf.point[0] * gf.force[1] - gf.point[1] * gf.force[0] };
            double M[4];
            assert_int_equal(gait_dyn_chain(body.leg[L], st, nl, sp.gravity,
                                            L == 0 ? ext : NULL, nl == 2 ? 1 : 2, M, NULL, &err),
                             0);
            for (size_t i = 0; i < nl; i++) {
                double ref = id.torque[2 * i + (size_t)L]; /* hip1, hip2, knee1, ... */
                double dlt = fabs(M[i] - ref) / (1.0 + fabs(ref));
                if (dlt > worst)
                    worst = dlt;
            }
        }
    }
    printf("floating %d-link: bottom-up vs model Newton-Euler max rel diff %.3g, COM %.3g m\n",
           (int)v, worst, worst_com);
    assert_true(worst < 1e-9);
    assert_true(worst_com < 1e-12);
    gait_model_data_free(d);
    gait_model_free(m);
}

static void test_vs_model_floating(void **state)
{
    (void)state;
    check_floating(GAIT_MODEL_5LINK);
    check_floating(GAIT_MODEL_7LINK);
    check_floating(GAIT_MODEL_9LINK);
}

/* ------------------------------------------------------------------------
 * 2. Forward dynamics under known torques, then recover them
 * ------------------------------------------------------------------------ */

#define SIM_RATE 1000.0
#define SIM_N 601

typedef struct sim {
    gait_model_spec sp;
    gait_model *m;
    gait_model_data *d;
    size_t nq, nu, nseg;
    double z[SIM_N][GAIT_MODEL_MAX_NQ], zd[SIM_N][GAIT_MODEL_MAX_NQ], zdd[SIM_N][GAIT_MODEL_MAX_NQ];
    double u[SIM_N][GAIT_MODEL_MAX_NU];
} sim;

/* Known torques: gravity compensation of the current posture (the model's
 * static inverse dynamics), a PD hold of a mid-stance posture and smooth
 * bursts. Whatever the law, the torques applied are known exactly. */
static void torques(const sim *s, double t, const double *z, const double *zd, double *u)
{
    static const double zref[9] = { 0.05, 0.1, -0.25, 0.05, -0.45, 0.0, 0.1, 0.0, 0.1 };
    size_t nj = gait_model_njoint(s->m);
    double zero[GAIT_MODEL_MAX_NQ] = { 0 };
    gait_model_id id;
    gait_error err;
    assert_int_equal(gait_model_inverse(s->m, s->d, z, zero, zero, NULL, 0, &id, &err), 0);
    /* joint j drives segment j + 1 relative to its proximal neighbour */
    for (size_t j = 0; j < nj; j++) {
        size_t sg = j + 1;
        size_t par = sg <= 2 ? 0 : sg - 2;
        double rel = (z[sg] - zref[sg]) - (z[par] - zref[par]);
        double rd = zd[sg] - zd[par];
        /* the toes are light (stiff for the integrator): soft gains at the MTP */
        double kp = j >= 6 ? 2.0 : 100.0, kd = j >= 6 ? 0.02 : 10.0, a = j >= 6 ? 0.3 : 15.0;
        u[j] = id.u[j] - kp * rel - kd * rd + a * sin(2.0 * M_PI * (1.3 + 0.2 * (double)j) * t);
    }
    /* ground torque P2 on the stance foot */
    u[nj] = id.u[nj] + 5.0 * sin(2.0 * M_PI * 0.9 * t);
}

static void sim_run(sim *s, gait_model_variant v)
{
    gait_error err;
    assert_int_equal(gait_model_spec_default(&s->sp, v, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_MALE, 1.75, 70.0, &err), 0);
    /* the 9-link amputee case: a stump-prosthesis shank and foot on leg 2 */
    if (v == GAIT_MODEL_9LINK) {
        s->sp.seg[GAIT_SEG_SHANK2].mass *= 0.55;
        s->sp.seg[GAIT_SEG_SHANK2].inertia *= 0.5;
        s->sp.seg[GAIT_SEG_FOOT2].mass *= 0.8;
    }
    s->sp.contact_torque_input = 1;
    assert_int_equal(gait_model_create(&s->sp, &s->m, &err), 0);
    assert_int_equal(gait_model_data_create(s->m, &s->d, &err), 0);
    s->nq = gait_model_nq(s->m);
    s->nu = gait_model_nu(s->m);
    s->nseg = gait_model_nseg(s->m);
    static const double z0[9] = { 0.05, 0.1, -0.25, 0.05, -0.45, 0.0, 0.1, 0.0, 0.1 };
    memcpy(s->z[0], z0, s->nq * sizeof z0[0]);
    memset(s->zd[0], 0, sizeof s->zd[0]);
    s->zd[0][1] = 0.8;
    const double h = 1.0 / SIM_RATE;
    for (size_t k = 0; k < SIM_N; k++) {
        double t = (double)k * h;
        torques(s, t, s->z[k], s->zd[k], s->u[k]);
        assert_int_equal(gait_model_forward(s->m, s->d, s->z[k], s->zd[k], s->u[k], NULL, 0,
                                            s->zdd[k], &err), 0);
        if (k + 1 == SIM_N)
            break;
        /* RK4 on (z, z') with the torque law evaluated at each stage */
        double k1z[9], k1v[9], k2z[9], k2v[9], k3z[9], k3v[9], k4z[9], k4v[9], zt[9], vt[9], ut[9];
        size_t nq = s->nq;
        for (size_t i = 0; i < nq; i++) {
            k1z[i] = s->zd[k][i];
            k1v[i] = s->zdd[k][i];
            zt[i] = s->z[k][i] + 0.5 * h * k1z[i];
            vt[i] = s->zd[k][i] + 0.5 * h * k1v[i];
        }
        torques(s, t + 0.5 * h, zt, vt, ut);
        assert_int_equal(gait_model_forward(s->m, s->d, zt, vt, ut, NULL, 0, k2v, &err), 0);
        for (size_t i = 0; i < nq; i++) {
            k2z[i] = vt[i];
            zt[i] = s->z[k][i] + 0.5 * h * k2z[i];
            vt[i] = s->zd[k][i] + 0.5 * h * k2v[i];
        }
        torques(s, t + 0.5 * h, zt, vt, ut);
        assert_int_equal(gait_model_forward(s->m, s->d, zt, vt, ut, NULL, 0, k3v, &err), 0);
        for (size_t i = 0; i < nq; i++) {
            k3z[i] = vt[i];
            zt[i] = s->z[k][i] + h * k3z[i];
            vt[i] = s->zd[k][i] + h * k3v[i];
        }
        torques(s, t + h, zt, vt, ut);
        assert_int_equal(gait_model_forward(s->m, s->d, zt, vt, ut, NULL, 0, k4v, &err), 0);
        for (size_t i = 0; i < nq; i++) {
            k4z[i] = vt[i];
            s->z[k + 1][i] = s->z[k][i] + h / 6.0 * (k1z[i] + 2 * k2z[i] + 2 * k3z[i] + k4z[i]);
            s->zd[k + 1][i] = s->zd[k][i] + h / 6.0 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]);
        }
    }
}

static void recover_torques(gait_model_variant v)
{
    gait_error err;
    sim *s = calloc(1, sizeof *s);
    assert_non_null(s);
    sim_run(s, v);
    const size_t nl = (size_t)model_nl(v);
    gait_dyn_body body;
    /* leg 1 (stance) = right */
    assert_int_equal(gait_dyn_body_from_model(&s->sp, GAIT_SIDE_RIGHT, &body, &err), 0);

    /* (a) exact kinematics: recursion vs the applied torques */
    double worst = 0.0, peak = 0.0;
    for (size_t k = 0; k < SIM_N; k++) {
        exact e;
        assert_int_equal(exact_state(s->m, s->d, s->z[k], s->zd[k], s->zdd[k], &e), 0);
        double ext[3];
        exact_whole_body_load(&s->sp, s->nseg, &e, s->zdd[k], ext);
        for (int L = 0; L < 2; L++) {
            gait_dyn_link_state st[4];
            exact_leg_states(nl, &e, s->zd[k], s->zdd[k], L, st);
            double M[4];
            int side = L == 0 ? 1 : 0;
            assert_int_equal(gait_dyn_chain(body.leg[side], st, nl, s->sp.gravity,
                                            L == 0 ? ext : NULL, 2, M, NULL, &err), 0);
            for (size_t i = 0; i < nl; i++) {
                double ref = s->u[k][2 * i + (size_t)L];
                if (fabs(ref) > peak)
                    peak = fabs(ref);
                if (fabs(M[i] - ref) > worst)
                    worst = fabs(M[i] - ref);
            }
        }
    }
    printf("%d-link simulated stance (forward dynamics, %d samples): applied torques recovered "
           "to %.3g N m (peak %.1f N m)\n", (int)v, SIM_N, worst, peak);
    assert_true(worst < 1e-6);

    /* (b) the trial pipeline on the sampled positions: central differences,
     * no filter, the whole-body load as a force plate under the stance foot */
    gait_dyn_motion mo;
    assert_int_equal(gait_dyn_motion_alloc(&mo, SIM_N, SIM_RATE, nl, 1, 0, 1, &err), 0);
    gait_trial *pt = NULL;
    assert_int_equal(gait_trial_create(&pt, SIM_N, 0, SIM_RATE, &err), 0);
    assert_int_equal(gait_trial_set_plates(pt, 1, SIM_N, SIM_RATE, &err), 0);
    gait_force_sample *fs = gait_trial_plate(pt, 0);
    for (size_t k = 0; k < SIM_N; k++) {
        exact e;
        assert_int_equal(exact_state(s->m, s->d, s->z[k], s->zd[k], s->zdd[k], &e), 0);
        for (int L = 0; L < 2; L++) {
            int side = L == 0 ? 1 : 0;
            for (int p = 0; p < 5; p++) {
                if (p == GAIT_DYN_PT_MTP && nl != 4)
                    continue;
                double *q = &mo.leg_xy[((k * 2 + (size_t)side) * GAIT_DYN_LEG_POINTS + (size_t)p) * 2];
                q[0] = e.pts[exact_leg_pt[L][p]][0];
                q[1] = e.pts[exact_leg_pt[L][p]][1];
            }
        }
        mo.trunk_xy[k * 2] = e.pts[GAIT_PT_TRUNK_TOP][0];
        mo.trunk_xy[k * 2 + 1] = e.pts[GAIT_PT_TRUNK_TOP][1];
        mo.contact[k * 2 + 1] = 1;
        double ext[3];
        exact_whole_body_load(&s->sp, s->nseg, &e, s->zdd[k], ext);
        /* plate sample: force in the lab (x, y up, z lateral), COP on y = c */
        double c = 0.0;
        fs[k].force[0] = ext[0];
        fs[k].force[1] = ext[1];
        fs[k].force[2] = 0.0;
        fs[k].cop[0] = (ext[2] + c * ext[0]) / ext[1];
        fs[k].cop[1] = c;
        fs[k].cop[2] = 0.0;
        fs[k].free_moment = 0.0;
    }
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0;
    o.force_cutoff_hz = 0.0;
    gait_dyn_result *r = NULL;
    assert_int_equal(gait_dyn_solve(&body, &mo, pt, NULL, &o, &r, &err), 0);
    double w2 = 0.0, wres = 0.0;
    for (size_t k = 2; k + 2 < SIM_N; k++) {
        for (int L = 0; L < 2; L++) {
            int side = L == 0 ? 1 : 0;
            for (size_t i = 0; i < nl; i++) {
                double got = r->moment_raw[(k * 2 + (size_t)side) * GAIT_DYN_MAX_JOINTS + i];
                double dlt = fabs(got - s->u[k][2 * i + (size_t)L]);
                if (dlt > w2)
                    w2 = dlt;
            }
            assert_int_equal(r->source[k * 2 + (size_t)side],
                             L == 0 ? GAIT_DYN_SRC_PLATE : GAIT_DYN_SRC_NONE);
        }
        double res = fabs(r->residual[k * 3 + 2]);
        if (res > wres)
            wres = res;
    }
    printf("same motion through gait_dyn_solve (positions at %.0f Hz, central differences): "
           "max torque error %.3g N m = %.3g %% of peak; trunk residual moment %.3g N m\n",
           SIM_RATE, w2, 100.0 * w2 / peak, wres);
    assert_true(w2 < 0.005 * peak);
    assert_true(wres < 0.005 * peak);

    /* (c) no plate: the same load estimated from whole-body dynamics, the
     * centre of pressure wherever that load puts it (the pinned model's
     * ground gives any moment: its torque P2 is an input) */
    o.cop_on_foot = 0;
    gait_dyn_result *r2 = NULL;
    assert_int_equal(gait_dyn_solve(&body, &mo, NULL, NULL, &o, &r2, &err), 0);
    double w3 = 0.0;
    for (size_t k = 2; k + 2 < SIM_N; k++) {
        assert_int_equal(r2->source[k * 2 + 1], GAIT_DYN_SRC_ESTIMATED);
        assert_true(r2->flags[k] & GAIT_DYN_FLAG_ESTIMATED);
        assert_false(r2->flags[k] & GAIT_DYN_FLAG_COP_CLAMPED);
        for (int L = 0; L < 2; L++)
            for (size_t i = 0; i < nl; i++) {
                int side = L == 0 ? 1 : 0;
                double got = r2->moment_raw[(k * 2 + (size_t)side) * GAIT_DYN_MAX_JOINTS + i];
                double dlt = fabs(got - s->u[k][2 * i + (size_t)L]);
                if (dlt > w3)
                    w3 = dlt;
            }
    }
    printf("estimated ground force (no plate, single support): max torque error %.3g N m\n", w3);
    assert_true(w3 < 0.005 * peak);

    /* (c0) the same with the centre of pressure held on the foot (the
     * default): where the load's own centre of pressure x = M0 / Fy is on
     * the foot the moments are (c)'s to the bit; elsewhere it sits at the
     * foot's edge (the frame flagged), the forces are (c)'s, and the
     * moment it leaves out, (x - x_edge) Fy, is the trunk's residual */
    {
        o.cop_on_foot = 1;
        gait_dyn_result *rc0 = NULL;
        assert_int_equal(gait_dyn_solve(&body, &mo, NULL, NULL, &o, &rc0, &err), 0);
        size_t ncl = 0, nin = 0;
        double dres = 0.0;
        for (size_t k = 2; k + 2 < SIM_N; k++) {
            const double *g2 = &r2->grf[(k * 2 + 1) * 3], *g0 = &rc0->grf[(k * 2 + 1) * 3];
            double x = g2[2] / g2[1];
            const double *an = &mo.leg_xy[((k * 2 + 1) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_ANKLE) * 2];
            const double *to = &mo.leg_xy[((k * 2 + 1) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_TOE) * 2];
            double lo = fmin(an[0] - 0.09, to[0]), hi = fmax(an[0] + 0.18, to[0] + 0.05);
            assert_true(g0[0] == g2[0] && g0[1] == g2[1]);
            if (x >= lo && x <= hi) {
                nin++;
                assert_false(rc0->cop_clamped[k * 2 + 1]);
                assert_true(g0[2] == g2[2] && rc0->cop_excess[k] == 0.0);
                for (size_t i = 0; i < nl; i++)
                    assert_true(rc0->moment_raw[(k * 2 + 1) * GAIT_DYN_MAX_JOINTS + i] ==
                                r2->moment_raw[(k * 2 + 1) * GAIT_DYN_MAX_JOINTS + i]);
            } else {
                ncl++;
                double xe = x < lo ? lo : hi, ex = (x - xe) * g2[1];
                assert_true(rc0->cop_clamped[k * 2 + 1] && (rc0->flags[k] & GAIT_DYN_FLAG_COP_CLAMPED));
                assert_true(fabs(g0[2] / g0[1] - xe) < 1e-12);
                assert_true(fabs(rc0->cop_excess[k] - ex) < 1e-9 * (1.0 + fabs(ex)));
                /* the trunk residual: r2's (consistent data: ~0) plus the excess */
                dres = fmax(dres, fabs(rc0->residual[k * 3 + 2] - r2->residual[k * 3 + 2] - ex));
            }
        }
        printf("centre of pressure held on the foot: %zu of %zu frames clamped, the trunk "
               "residual moment their excess to %.3g N m\n", ncl, ncl + nin, dres);
        assert_true(dres < 1e-6);
        gait_dyn_result_free(rc0);
    }

    /* (c') no plate and no estimate: the foot down without force is flagged,
     * the stride's centre-of-mass figures are NaN, not numbers */
    o.estimate_forces = 0;
    gait_dyn_result *r3 = NULL;
    assert_int_equal(gait_dyn_solve(&body, &mo, NULL, NULL, &o, &r3, &err), 0);
    assert_true(r3->flags[100] & GAIT_DYN_FLAG_NO_FORCE);
    gait_dyn_stride_summary s3;
    assert_int_equal(gait_dyn_stride(r3, &body, 10, SIM_N - 11, 1.4, NAN, &s3, &err), 0);
    assert_true(s3.flags & GAIT_DYN_STRIDE_PARTIAL_FORCE);
    assert_true(isnan(s3.com.loss_lower_limit) && isnan(s3.com.work_pos));
    gait_dyn_result_free(r3);

    /* (c'') the trunk's top given as a lower-body set's pelvis axis
     * instead (no trunk: gait_dyn_motion.pelvis_axis_xy): the same leg
     * moments and, with the axis as the hip's reference, the same hip
     * power; no centre of mass without the trunk */
    {
        gait_dyn_motion ma = mo;
        ma.pelvis_axis_xy = mo.trunk_xy;
        ma.trunk_xy = NULL;
        gait_dyn_result *ra = NULL;
        assert_int_equal(gait_dyn_solve(&body, &ma, pt, NULL, &o, &ra, &err), 0);
        double dm = 0.0, dp = 0.0;
        size_t np = 0;
        for (size_t k = 2; k + 2 < SIM_N; k++)
            for (int sd = 0; sd < 2; sd++)
                for (size_t i = 0; i < nl; i++) {
                    size_t q = (k * 2 + (size_t)sd) * GAIT_DYN_MAX_JOINTS + i;
                    dm = fmax(dm, fabs(ra->moment[q] - r->moment[q]));
                    if (isfinite(r->power[q])) {
                        assert_true(isfinite(ra->power[q]));
                        dp = fmax(dp, fabs(ra->power[q] - r->power[q]));
                        np += i == 0;
                    }
                }
        printf("pelvis axis in place of the trunk: moments within %.3g N m, hip power within "
               "%.3g W (%zu hip samples)\n", dm, dp, np);
        assert_true(dm < 1e-9 && dp < 1e-9 && np > 100);
        assert_true(ra->flags[100] & GAIT_DYN_FLAG_NO_TRUNK);
        assert_true(isnan(ra->com[100 * 2]));
        gait_dyn_result_free(ra);
    }

    /* (c''') a trunk and a pelvis axis (a full-body set with pelvis
     * markers): the axis, not the trunk, is the hip's reference, the trunk
     * stays the trunk. A vertical axis over the hips' midpoint (omega_pelvis
     * = 0) gives the hip the rates a vertical trunk gives it, and r's
     * centre of mass */
    {
        gait_dyn_motion ma = mo, mb = mo;
        double *vert = malloc(SIM_N * 2 * sizeof *vert);
        assert_non_null(vert);
        for (size_t k = 0; k < SIM_N; k++) {
            const double *h0 = &mo.leg_xy[((k * 2 + 0) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_HIP) * 2];
            const double *h1 = &mo.leg_xy[((k * 2 + 1) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_HIP) * 2];
            vert[k * 2] = 0.5 * (h0[0] + h1[0]);
            vert[k * 2 + 1] = 0.5 * (h0[1] + h1[1]) + 0.5;
        }
        ma.pelvis_axis_xy = vert;
        mb.trunk_xy = vert;
        gait_dyn_result *ra = NULL, *rb = NULL;
        assert_int_equal(gait_dyn_solve(&body, &ma, pt, NULL, &o, &ra, &err), 0);
        assert_int_equal(gait_dyn_solve(&body, &mb, pt, NULL, &o, &rb, &err), 0);
        double dw = 0.0, dm = 0.0, dc = 0.0;
        size_t nw = 0;
        for (size_t k = 2; k + 2 < SIM_N; k++) {
            for (int sd = 0; sd < 2; sd++) {
                size_t q = (k * 2 + (size_t)sd) * GAIT_DYN_MAX_JOINTS;
                dm = fmax(dm, fabs(ra->moment[q] - r->moment[q]));
                if (isfinite(rb->omega[q])) {
                    dw = fmax(dw, fabs(ra->omega[q] - rb->omega[q]));
                    nw++;
                }
            }
            if (isfinite(r->com[k * 2]))
                dc = fmax(dc, fabs(ra->com[k * 2] - r->com[k * 2]));
        }
        printf("pelvis axis beside the trunk: hip rates as a vertical trunk's within %.3g "
               "rad/s (%zu samples), moments within %.3g N m, COM within %.3g m\n", dw, nw, dm, dc);
        assert_true(dw < 1e-9 && nw > 100 && dm < 1e-9 && dc < 1e-12);
        gait_dyn_result_free(ra);
        gait_dyn_result_free(rb);
        free(vert);
    }

    /* (d) a stride summary of it: criteria agree with the direct formula */
    gait_dyn_stride_summary ss;
    assert_int_equal(gait_dyn_stride(r, &body, 10, SIM_N - 11, 1.4, NAN, &ss, &err), 0);
    double j2 = 0.0;
    for (size_t k = 10; k <= SIM_N - 11; k++) {
        double wgt = (k == 10 || k == SIM_N - 11) ? 0.5 : 1.0;
        j2 += wgt * fabs(r->moment[(k * 2 + 1) * GAIT_DYN_MAX_JOINTS + GAIT_DYN_KNEE]);
    }
    j2 /= SIM_RATE;
    assert_true(fabs(ss.joint[1][GAIT_DYN_KNEE].crit.J2 - j2) < 1e-9 * (1.0 + j2));
    assert_true(fabs(ss.K - ss.T / (ss.P * ss.L)) < 1e-15);
    double sig[GAIT_DYN_N_SIG_ENERGY];
    assert_int_equal(gait_dyn_signature_energy(&ss, body.mass, sig, &err), 0);
    assert_true(fabs(sig[1] - (ss.joint[0][1].crit.J2 + ss.joint[1][1].crit.J2) / body.mass) < 1e-12);
    assert_true(fabs(sig[3] - ss.total.J3) < 1e-15);
    for (int i = 0; i < GAIT_DYN_N_SIG_ENERGY; i++)
        assert_true(isfinite(sig[i]));
    assert_int_equal(gait_dyn_signature_energy(&ss, 0.0, sig, &err), GAIT_EINVAL);

    gait_dyn_result_free(r);
    gait_dyn_result_free(r2);
    gait_trial_free(pt);
    gait_dyn_motion_release(&mo);
    gait_model_data_free(s->d);
    gait_model_free(s->m);
    free(s);
}

static void test_recover_torques(void **state)
{
    (void)state;
    recover_torques(GAIT_MODEL_7LINK);
    recover_torques(GAIT_MODEL_9LINK);
}

/* ------------------------------------------------------------------------
 * 3. Closed forms
 * ------------------------------------------------------------------------ */

static void test_criteria(void **state)
{
    (void)state;
    gait_error err;
    const size_t n = 2001;
    const double T = 1.1, A = 50.0, P = 700.0, L = 1.3, dt = T / (double)(n - 1);
    double *M = malloc(n * sizeof *M);
    for (size_t i = 0; i < n; i++)
        M[i] = A * sin(2.0 * M_PI * (double)i * dt / T);
    gait_dyn_criteria c;
    assert_int_equal(gait_dyn_criteria_compute(M, n, 1, dt, P, L, &c, &err), 0);
    /* int_0^T |A sin| = 2 A T / pi; int_0^T A^2 sin^2 = A^2 T / 2; K = T / (P L) */
    double K = T / (P * L);
    assert_true(fabs(c.J2 - 2.0 * A * T / M_PI) < 1e-5 * c.J2);
    assert_true(fabs(c.J3 - K * 2.0 * A * T / M_PI) < 1e-5 * c.J3);
    assert_true(fabs(c.J4 - K * A * A * T / 2.0) < 1e-6 * c.J4);
    /* the per-stride kernels allocate nothing */
    if (alloc_count_available()) {
        gait_dyn_segment sg[3] = { { 7, 0.43, 0, 0.1 }, { 3, 0.43, 0, 0.04 }, { 1, 0.4, 0.1, 0.004 } };
        gait_dyn_link_state st[3] = { { { 0, 1 }, { 0.1, 0.55 }, { 1, 2 }, 1, 3 },
                                      { { 0.1, 0.55 }, { 0, 0.1 }, { -1, 0 }, 2, -3 },
                                      { { 0, 0.1 }, { 0.15, 0 }, { 0, 1 }, 0.5, 4 } };
        double ext[3] = { 50, 700, 20 }, Mo[3], Fo[3][2];
        alloc_count_arm();
        gait_dyn_chain(sg, st, 3, 9.81, ext, 2, Mo, Fo, &err);
        gait_dyn_criteria_compute(M, n, 1, dt, P, L, &c, &err);
        long na = alloc_count_disarm();
        assert_int_equal(na, 0);
    } else {
        printf("allocation count skipped: allocator not interposable (sanitizer build)\n");
    }
    /* bad input */
    gait_dyn_criteria keep = { 1, 2, 3 };
    M[7] = NAN;
    assert_int_equal(gait_dyn_criteria_compute(M, n, 1, dt, P, L, &keep, &err), GAIT_ENONFINITE);
    assert_true(keep.J2 == 1 && keep.J3 == 2 && keep.J4 == 3);
    assert_int_equal(gait_dyn_criteria_compute(M, n, 1, dt, 0.0, L, &keep, &err), GAIT_EINVAL);
    assert_int_equal(gait_dyn_criteria_compute(M, 1, 1, dt, P, L, &keep, &err), GAIT_EINVAL);
    free(M);
}

static void test_com_integration(void **state)
{
    (void)state;
    gait_error err;
    /* y = y0 + a sin(w t), x = v t + b sin(2 w t) over one period T:
     * forces M y'' + M g and M x''; integrating must give them back. */
    const size_t n = 1001;
    const double T = 1.0, w = 2.0 * M_PI / T, a = 0.025, b = 0.02, v = 1.3, Mb = 72.0,
                 g = 9.81, y0 = 0.95, dt = T / (double)(n - 1);
    double *buf = malloc(n * 6 * sizeof *buf);
    double *fx = buf, *fy = buf + n, *x = buf + 2 * n, *y = buf + 3 * n, *vx = buf + 4 * n,
           *vy = buf + 5 * n;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i * dt;
        fy[i] = Mb * (-a * w * w * sin(w * t) + g);
        fx[i] = Mb * (-4.0 * b * w * w * sin(2.0 * w * t));
    }
    double wr;
    assert_int_equal(gait_dyn_com_integrate(fx, fy, n, dt, Mb, g, v * T, 0.0, y0, x, y, vx, vy,
                                            &wr, &err), 0);
    double ex = 0, ey = 0, ev = 0;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i * dt;
        ex = fmax(ex, fabs(x[i] - (v * t + b * sin(2.0 * w * t))));
        ey = fmax(ey, fabs(y[i] - (y0 + a * sin(w * t))));
        ev = fmax(ev, fabs(vy[i] - a * w * cos(w * t)));
    }
    printf("COM integration on a closed form: max error x %.2g m, y %.2g m, vy %.2g m/s\n", ex,
           ey, ev);
    assert_true(ex < 1e-5 && ey < 1e-5 && ev < 1e-4);
    assert_true(fabs(wr - 1.0) < 1e-9);

    /* energetics: potential drops 2 a per period, kinetic rises by
     * the positive increments of M/2 v^2 */
    gait_dyn_com_energetics e;
    assert_int_equal(gait_dyn_com_energetics_compute(x, y, vx, vy, fx, fy, NULL, n, dt, Mb, g,
                                                     &e, &err), 0);
    assert_true(fabs(e.potential_neg - Mb * g * 2.0 * a) < 1e-3 * Mb * g * 2.0 * a);
    double kp = 0.0;
    for (size_t i = 0; i + 1 < n; i++) {
        double t0 = (double)i * dt, t1 = t0 + dt;
        double v0x = v + 2 * b * w * cos(2 * w * t0), v0y = a * w * cos(w * t0);
        double v1x = v + 2 * b * w * cos(2 * w * t1), v1y = a * w * cos(w * t1);
        double d = 0.5 * Mb * ((v1x * v1x + v1y * v1y) - (v0x * v0x + v0y * v0y));
        if (d > 0)
            kp += d;
    }
    assert_true(fabs(e.kinetic_pos - kp) < 1e-3 * kp);
    assert_true(fabs(e.loss_lower_limit - (e.kinetic_pos + e.potential_neg)) < 1e-12);
    assert_true(fabs(e.y_excursion - 2.0 * a) < 1e-5);
    /* over a periodic stride the net external work is ~0: W+ = -W- */
    assert_true(fabs(e.work_pos + e.work_neg) < 1e-3 * e.work_pos);

    /* a 2 % body-weight mismatch is reported, not integrated into a drift */
    for (size_t i = 0; i < n; i++)
        fy[i] *= 1.02;
    assert_int_equal(gait_dyn_com_integrate(fx, fy, n, dt, Mb, g, v * T, 0.0, y0, x, y, vx, vy,
                                            &wr, &err), 0);
    assert_true(fabs(wr - 1.02) < 1e-9);
    assert_true(fabs(y[n - 1] - y[0]) < 1e-9);
    fy[3] = NAN;
    assert_int_equal(gait_dyn_com_integrate(fx, fy, n, dt, Mb, g, v * T, 0.0, y0, x, y, vx, vy,
                                            &wr, &err), GAIT_ENONFINITE);
    free(buf);
}

static void test_compare(void **state)
{
    (void)state;
    gait_error err;
    gait_dyn_stride_summary a[3], b[4];
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    const double va[3] = { 10, 12, 14 }, vb[4] = { 20, 21, 22, 23 };
    for (int i = 0; i < 3; i++) {
        for (int s = 0; s < 2; s++)
            for (int j = 0; j < 4; j++) {
                a[i].joint[s][j].crit.J2 = va[i];
                a[i].joint[s][j].crit.J3 = a[i].joint[s][j].crit.J4 = NAN;
            }
        a[i].total.J2 = va[i];
    }
    for (int i = 0; i < 4; i++) {
        for (int s = 0; s < 2; s++)
            for (int j = 0; j < 4; j++) {
                b[i].joint[s][j].crit.J2 = vb[i];
                b[i].joint[s][j].crit.J3 = b[i].joint[s][j].crit.J4 = NAN;
            }
        b[i].total.J2 = vb[i];
    }
    gait_dyn_compare_row rows[GAIT_DYN_COMPARE_MAX_ROWS];
    size_t nr = 0;
    assert_int_equal(gait_dyn_compare(a, 3, b, 4, rows, GAIT_DYN_COMPARE_MAX_ROWS, &nr, &err), 0);
    const gait_dyn_compare_row *t = NULL;
    for (size_t i = 0; i < nr; i++)
        if (!strcmp(rows[i].name, "J2 total"))
            t = &rows[i];
    assert_non_null(t);
    /* by hand: means 12, 21.5; SD 2, 1.29099; t = 9.5 / sqrt(4/3 + 1.6667/4) */
    double q0 = 4.0 / 3.0, q1 = (5.0 / 3.0) / 4.0;
    assert_true(fabs(t->mean[0] - 12.0) < 1e-12 && fabs(t->mean[1] - 21.5) < 1e-12);
    assert_true(fabs(t->diff - 9.5) < 1e-12);
    assert_true(fabs(t->welch_t - 9.5 / sqrt(q0 + q1)) < 1e-9);
    double df = (q0 + q1) * (q0 + q1) / (q0 * q0 / 2.0 + q1 * q1 / 3.0);
    assert_true(fabs(t->welch_df - df) < 1e-9);
    assert_string_equal(t->unit, "N m s");
    assert_int_equal(gait_dyn_compare(a, 0, b, 4, rows, 10, &nr, &err), GAIT_EINVAL);
    /* too little room: an error, nothing written */
    gait_dyn_compare_row few[2];
    memset(few, 0x33, sizeof few);
    size_t nr2 = 77;
    assert_int_equal(gait_dyn_compare(a, 3, b, 4, few, 2, &nr2, &err), GAIT_ERANGE);
    assert_int_equal(nr2, 77);
    assert_int_equal(((unsigned char *)few)[0], 0x33);
}

/* ------------------------------------------------------------------------
 * 4. Bad input
 * ------------------------------------------------------------------------ */

static void simple_body(gait_dyn_body *b)
{
    memset(b, 0, sizeof *b);
    b->mass = 70.0;
    b->gravity = 9.81;
    b->n_links = 3;
    for (int s = 0; s < 2; s++) {
        b->leg[s][0] = (gait_dyn_segment){ 7.0, 0.43, 0.0, 0.12 };
        b->leg[s][1] = (gait_dyn_segment){ 3.2, 0.43, 0.0, 0.04 };
        b->leg[s][2] = (gait_dyn_segment){ 1.0, 0.4, 0.0, 0.004 };
    }
}

/* simple_body with a 48 kg trunk (HAT), the body mass its segments' sum */
static void trunk_body(gait_dyn_body *b)
{
    simple_body(b);
    b->trunk = (gait_dyn_segment){ 48.0, 0.5, 0.0, 2.0 };
    b->mass = 48.0 + 2 * (7.0 + 3.2 + 1.0);
}

/* A standing pose with a small sway, both legs. */
static void standing(gait_dyn_motion *m, size_t n)
{
    gait_error err;
    assert_int_equal(gait_dyn_motion_alloc(m, n, 100.0, 3, 0, 0, 0, &err), 0);
    for (size_t f = 0; f < n; f++) {
        double sway = 0.01 * sin(0.1 * (double)f);
        for (int s = 0; s < 2; s++) {
            double *p = &m->leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS) * 2];
            double x = s ? 0.15 : 0.0;
            p[0] = x + sway; p[1] = 0.9;
            p[2] = x + sway * 0.5; p[3] = 0.5;
            p[4] = x; p[5] = 0.08;
            p[8] = x + 0.15; p[9] = 0.02;
        }
    }
}

static void test_bad_input(void **state)
{
    (void)state;
    gait_error err;
    gait_dyn_body b;
    simple_body(&b);
    gait_dyn_motion m;
    standing(&m, 200);
    gait_dyn_result *r = NULL;

    /* NaN body parameter */
    gait_dyn_body bb = b;
    bb.leg[1][1].inertia = NAN;
    assert_int_equal(gait_dyn_solve(&bb, &m, NULL, NULL, NULL, &r, &err), GAIT_EINVAL);
    assert_null(r);
    assert_non_null(strstr(err.msg, "right leg link 1"));

    /* too few frames */
    gait_dyn_motion shortm = m;
    shortm.n_frames = 3;
    assert_int_equal(gait_dyn_solve(&b, &shortm, NULL, NULL, NULL, &r, &err), GAIT_ENODATA);
    assert_null(r);

    /* a plate loaded where no foot is: the force has no contact */
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, 200, 0, 100.0, &err), 0);
    assert_int_equal(gait_trial_set_plates(t, 1, 200, 100.0, &err), 0);
    gait_force_sample *fs = gait_trial_plate(t, 0);
    for (size_t f = 0; f < 200; f++) {
        fs[f].force[0] = 0; fs[f].force[1] = 0; fs[f].force[2] = 0;
        fs[f].cop[0] = fs[f].cop[1] = fs[f].cop[2] = NAN;
        fs[f].free_moment = 0;
    }
    for (size_t f = 50; f < 120; f++) {
        fs[f].force[1] = 600.0;
        fs[f].cop[0] = 2.5; /* 2.5 m ahead of both feet */
        fs[f].cop[1] = 0.0;
        fs[f].cop[2] = 0.0;
    }
    assert_int_equal(gait_dyn_solve(&b, &m, t, NULL, NULL, &r, &err), GAIT_EINVAL);
    assert_null(r);
    assert_non_null(strstr(err.msg, "no foot"));
    printf("force without contact: %s\n", err.msg);

    /* the same force under the right foot is fine and goes to the right */
    for (size_t f = 50; f < 120; f++)
        fs[f].cop[0] = 0.2;
    assert_int_equal(gait_dyn_solve(&b, &m, t, NULL, NULL, &r, &err), 0);
    assert_int_equal(r->source[80 * 2 + 1], GAIT_DYN_SRC_PLATE);
    assert_int_equal(r->source[80 * 2 + 0], GAIT_DYN_SRC_NONE);
    gait_dyn_result_free(r);
    r = NULL;

    /* a gap (NaN knee) in the middle: flagged, moments NaN, strides over it refused */
    for (size_t f = 100; f < 104; f++)
        m.leg_xy[((f * 2 + 0) * GAIT_DYN_LEG_POINTS + GAIT_DYN_PT_KNEE) * 2] = NAN;
    assert_int_equal(gait_dyn_solve(&b, &m, t, NULL, NULL, &r, &err), 0);
    for (size_t f = 100; f < 104; f++) {
        assert_true(r->flags[f] & GAIT_DYN_FLAG_GAP);
        for (int s = 0; s < 2; s++)
            for (int j = 0; j < 3; j++)
                assert_true(isnan(r->moment[(f * 2 + (size_t)s) * GAIT_DYN_MAX_JOINTS + (size_t)j]));
    }
    assert_true(r->flags[99] & GAIT_DYN_FLAG_EDGE);
    assert_true(isfinite(r->moment[(60 * 2 + 1) * GAIT_DYN_MAX_JOINTS + 1]));
    gait_dyn_stride_summary ss;
    memset(&ss, 0x5a, sizeof ss);
    unsigned char before = ((unsigned char *)&ss)[0];
    assert_int_equal(gait_dyn_stride(r, &b, 60, 140, 1.2, NAN, &ss, &err), GAIT_ENODATA);
    assert_int_equal(((unsigned char *)&ss)[0], before);
    assert_non_null(strstr(err.msg, "frame 100"));
    /* a stride clear of it works */
    assert_int_equal(gait_dyn_stride(r, &b, 20, 95, 1.2, NAN, &ss, &err), 0);
    assert_true(isfinite(ss.joint[1][GAIT_DYN_KNEE].crit.J2));
    assert_true(isnan(ss.joint[0][GAIT_DYN_MTP].crit.J2));
    gait_dyn_result_free(r);

    /* a plane that is not orthonormal */
    gait_dyn_plane pl = { { 1, 0, 0 }, { 0.5, 1, 0 }, 0, NULL, 0 };
    r = NULL;
    assert_int_equal(gait_dyn_solve(&b, &m, t, &pl, NULL, &r, &err), GAIT_EINVAL);
    assert_null(r);
    gait_trial_free(t);
    gait_dyn_motion_release(&m);
}

/* Double support without plates: the estimate splits the whole-body load
 * so that the two feet sum to it, the trailing foot unloading smoothly. */
static void test_double_support_estimate(void **state)
{
    (void)state;
    gait_error err;
    gait_dyn_body b;
    trunk_body(&b);
    gait_dyn_motion m;
    const size_t n = 300;
    assert_int_equal(gait_dyn_motion_alloc(&m, n, 100.0, 3, 1, 0, 1, &err), 0);
    for (size_t f = 0; f < n; f++) {
        double t = (double)f / 100.0, xh = 0.3 * t + 0.02 * sin(3.0 * t);
        for (int s = 0; s < 2; s++) {
            double *p = &m.leg_xy[((f * 2 + (size_t)s) * GAIT_DYN_LEG_POINTS) * 2];
            double x = s ? 0.35 : -0.25;
            p[0] = xh; p[1] = 0.9 + 0.01 * cos(3.0 * t);
            p[2] = 0.5 * (xh + x); p[3] = 0.48;
            p[4] = x; p[5] = 0.08;
            p[8] = x + 0.15; p[9] = 0.02;
            m.contact[f * 2 + (size_t)s] = (unsigned char)(s == 0 ? f < 200 : f >= 100);
        }
        m.trunk_xy[f * 2] = xh;
        m.trunk_xy[f * 2 + 1] = 1.45;
    }
    gait_dyn_result *r = NULL;
    assert_int_equal(gait_dyn_solve(&b, &m, NULL, NULL, NULL, &r, &err), 0);
    double prev = INFINITY;
    for (size_t f = 100; f < 200; f++) {
        assert_int_equal(r->source[f * 2], GAIT_DYN_SRC_ESTIMATED);
        assert_int_equal(r->source[f * 2 + 1], GAIT_DYN_SRC_ESTIMATED);
        double fy0 = r->grf[(f * 2) * 3 + 1], fy1 = r->grf[(f * 2 + 1) * 3 + 1];
        double tot = (b.trunk.mass + 2 * (7.0 + 3.2 + 1.0)) * (r->com_acc[f * 2 + 1] + 9.81);
        assert_true(fabs(fy0 + fy1 - tot) < 1e-6 * tot);
        assert_true(fy0 <= prev + 1e-9); /* the trailing (left) foot unloads */
        prev = fy0;
        /* horizontal: the whole-body load in sum, each foot's along its
         * line to the centre of mass (the trailing foot, behind it, pushes
         * forward; the leading one, ahead of it, brakes) */
        double fx0 = r->grf[(f * 2) * 3], fx1 = r->grf[(f * 2 + 1) * 3];
        double totx = (b.trunk.mass + 2 * (7.0 + 3.2 + 1.0)) * r->com_acc[f * 2];
        assert_true(fabs(fx0 + fx1 - totx) < 1e-6 * (1.0 + fabs(totx)));
        if (f > 110 && f < 190) {
            double c0 = r->grf[(f * 2) * 3 + 2] / fy0, c1 = r->grf[(f * 2 + 1) * 3 + 2] / fy1;
            assert_true(c0 < r->com[f * 2] && c1 > r->com[f * 2]);
            assert_true(fx0 > 0.0 && fx1 < 0.0);
        }
    }
    /* single support after: all on the right */
    assert_true(fabs(r->grf[(250 * 2) * 3 + 1]) < 1e-12);
    assert_int_equal(r->source[250 * 2], GAIT_DYN_SRC_NONE);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);
}


/* ------------------------------------------------------------------------
 * 5. Stride records of a symmetric walker
 * ------------------------------------------------------------------------ */

/* A planar walker whose right leg is its left leg half a stride later and
 * half a stride length ahead: stride T, length L, stance 60 % (double
 * supports 0-10 % and 50-60 % of a left stride). Feet rigid, planted in
 * stance (ankle 8 cm up, toe 15 cm ahead of it, 2 cm up); in swing moved
 * by s(u) = u - sin(2 pi u) / (2 pi) (velocity and acceleration 0 at both
 * ends) and lifted 5 cm. The hips (both at the hip midpoint) progress at
 * L / T with a 2 cm surge and bob twice a stride; knee halfway between hip
 * and ankle, 5 cm forward; neck 0.5 m above the hips. */
#define SW_T 1.1
#define SW_L 1.3
#define SW_DT 0.01

static void sw_foot(double t, double off, double ank[2], double toe[2])
{
    /* t - off: time since this foot's first strike; k: its stance number */
    double u = (t - off) / SW_T, k = floor(u), ph = u - k;
    double x, y = 0.08;
    if (ph <= 0.6) {
        x = k * SW_L;
    } else {
        double q = (ph - 0.6) / 0.4;
        x = (k + q - sin(2.0 * M_PI * q) / (2.0 * M_PI)) * SW_L;
        y += 0.05 * sin(M_PI * q);
    }
    x += off / SW_T * SW_L;
    ank[0] = x;
    ank[1] = y;
    toe[0] = x + 0.15;
    toe[1] = y - 0.06;
}

static void sw_pose(double t, double q[GAIT_JOINT_COUNT][2])
{
    for (int j = 0; j < GAIT_JOINT_COUNT; j++)
        q[j][0] = q[j][1] = NAN;
    double w = 4.0 * M_PI / SW_T;
    double hx = SW_L / SW_T * t + 0.02 * sin(w * t), hy = 0.92 + 0.02 * cos(w * t);
    for (int s = 0; s < 2; s++) {
        int o = s ? GAIT_JOINT_SIDE_OFFSET : 0;
        double ank[2], toe[2];
        sw_foot(t, s ? 0.5 * SW_T : 0.0, ank, toe);
        q[GAIT_JOINT_HIP_L + o][0] = hx;
        q[GAIT_JOINT_HIP_L + o][1] = hy;
        q[GAIT_JOINT_KNEE_L + o][0] = 0.5 * (hx + ank[0]) + 0.05;
        q[GAIT_JOINT_KNEE_L + o][1] = 0.5 * (hy + ank[1]);
        q[GAIT_JOINT_ANKLE_L + o][0] = ank[0];
        q[GAIT_JOINT_ANKLE_L + o][1] = ank[1];
        q[GAIT_JOINT_TOE_L + o][0] = toe[0];
        q[GAIT_JOINT_TOE_L + o][1] = toe[1];
    }
    q[GAIT_JOINT_NECK][0] = hx + 0.02;
    q[GAIT_JOINT_NECK][1] = hy + 0.5;
}

/* The stride of side starting at its strike t0 (the left's at k T, the
 * right's at (k + 1/2) T), as the kinematics pipeline records it. */
static void sw_stride(gait_stride *st, gait_side side, double t0)
{
    memset(st, 0, sizeof *st);
    st->side = side;
    st->n_raw = (size_t)(SW_T / SW_DT + 0.5) + 1;
    st->raw_dt_s = SW_DT;
    st->start_time_s = t0;
    st->end_time_s = t0 + SW_T;
    st->foot_off = 0.6;
    st->opp_foot_off = 0.1;
    st->opp_foot_strike = 0.5;
    st->st.stride_length_m = SW_L;
    st->st.stride_time_s = SW_T;
    for (size_t i = 0; i < st->n_raw; i++)
        sw_pose(t0 + (double)i * SW_DT, st->raw_xy[i]);
}

/* Estimated forces of a left and a right stride of the symmetric walker:
 * the same samples with the legs swapped (the right stride is the left one
 * half a stride later, translation aside) must give the same force to the
 * own foot and to the opposite one at every sample. In the first double
 * support the load passes from the opposite foot (trailing: down since
 * before the record) to the own foot (leading: it strikes at sample 0),
 * which takes none at its strike; so again at the last sample, where the
 * own foot strikes anew. */
static void test_stride_mirror(void **state)
{
    (void)state;
    static gait_stride st[2];
    gait_error err;
    gait_dyn_body b;
    assert_int_equal(gait_dyn_body_default(&b, 7, 2, 1.75, 70.0, &err), 0);
    sw_stride(&st[0], GAIT_SIDE_LEFT, 2.0 * SW_T);
    sw_stride(&st[1], GAIT_SIDE_RIGHT, 2.5 * SW_T);
    gait_dyn_stride_work *w = NULL;
    assert_int_equal(gait_dyn_stride_work_setup(&w, &err), 0);
    const size_t n = st[0].n_raw;
    double fy[2][GAIT_STRIDE_MAX_RAW][2], fx[2][GAIT_STRIDE_MAX_RAW][2]; /* [stride][i][own, opp] */
    double W = b.mass * b.gravity, worst = 0.0;
    for (int k = 0; k < 2; k++) {
        gait_dyn_stride_summary sum;
        assert_int_equal(gait_dyn_stride_work_solve(w, &b, &st[k], NULL, NULL, &sum, &err), 0);
        const gait_dyn_result *r = gait_dyn_stride_work_result(w);
        int own = k; /* stride 0 left, stride 1 right */
        for (size_t i = 0; i < n; i++)
            for (int q = 0; q < 2; q++) {
                int sd = q ? 1 - own : own;
                fx[k][i][q] = r->grf[(i * 2 + (size_t)sd) * 3];
                fy[k][i][q] = r->grf[(i * 2 + (size_t)sd) * 3 + 1];
            }
    }
    for (size_t i = 0; i < n; i++)
        for (int q = 0; q < 2; q++) {
            worst = fmax(worst, fabs(fy[0][i][q] - fy[1][i][q]));
            worst = fmax(worst, fabs(fx[0][i][q] - fx[1][i][q]));
        }
    printf("symmetric walker: left and right strides' own/opposite forces differ by at most "
           "%.3g N (body weight %.0f N); first double support own/opposite Fy:", worst, W);
    for (size_t i = 0; i <= 12; i += 3)
        printf(" %.0f/%.0f", fy[0][i][0], fy[0][i][1]);
    printf("; last sample %.0f/%.0f\n", fy[0][n - 1][0], fy[0][n - 1][1]);
    assert_true(worst < 1e-6 * W);
    for (int k = 0; k < 2; k++) {
        /* the own foot strikes at 0: no load yet, the opposite carries it */
        assert_true(fabs(fy[k][0][0]) < 1e-9 * W);
        assert_true(fy[k][0][1] > 0.5 * W);
        /* over the double support (samples 0..11: opposite foot off at
         * 10 %) the load moves from the opposite foot to the own one */
        for (size_t i = 1; i <= 11; i++) {
            assert_true(fy[k][i][0] >= fy[k][i - 1][0] - 1e-9 * W);
            assert_true(fy[k][i][1] <= fy[k][i - 1][1] + 1e-9 * W);
        }
        assert_true(fabs(fy[k][11][1]) < 1e-9 * W);
        /* single support on the own foot, then the own foot's next
         * strike at the last sample: none on it there either */
        assert_true(fabs(fy[k][20][1]) < 1e-12 && fy[k][20][0] > 0.5 * W);
        assert_true(fabs(fy[k][n - 1][0]) < 1e-9 * W);
        assert_true(fy[k][n - 1][1] > 0.5 * W);
    }
    gait_dyn_stride_work_cleanup(w);
}


/* ------------------------------------------------------------------------
 * 6. The estimated centre of pressure held on the foot
 * ------------------------------------------------------------------------ */

/* A still pose (every acceleration 0: the ground holds the weight W at the
 * centre of mass' x, M0 = x_c W, exactly) over n frames: the left foot
 * down (ankle (0, 0.08), toe (0.15, 0.02): its extent [-0.09, 0.20] by
 * gait/invdyn.h, the toe's margin ahead of the ankle's), the hips at
 * (hx, 0.9), the trunk's top lean ahead of them at 1.45 m; the right foot
 * down at ankle rx (both = 1) or held up in front. Returns x_c, from the
 * segments directly (c = p + com_long (d - p)). */
static double still_pose(gait_dyn_motion *m, const gait_dyn_body *b, size_t n, double hx,
                         double lean, int both, double rx)
{
    gait_error err;
    assert_int_equal(gait_dyn_motion_alloc(m, n, 100.0, 3, 1, 0, 1, &err), 0);
    double pt[2][5][2] = {
        { { hx, 0.9 }, { 0.5 * hx + 0.04, 0.49 }, { 0.0, 0.08 }, { NAN, NAN }, { 0.15, 0.02 } },
        { { hx, 0.9 }, { hx + 0.12, 0.55 }, { hx + 0.05, 0.2 }, { NAN, NAN }, { hx + 0.2, 0.18 } },
    };
    if (both) {
        double r[5][2] = { { hx, 0.9 }, { 0.5 * (hx + rx) + 0.04, 0.49 }, { rx, 0.08 },
                           { NAN, NAN }, { rx + 0.15, 0.02 } };
        memcpy(pt[1], r, sizeof r);
    }
    double top[2] = { hx + lean, 1.45 };
    for (size_t f = 0; f < n; f++) {
        memcpy(&m->leg_xy[f * 2 * GAIT_DYN_LEG_POINTS * 2], pt, sizeof pt);
        m->trunk_xy[f * 2] = top[0];
        m->trunk_xy[f * 2 + 1] = top[1];
        m->contact[f * 2] = 1;
        m->contact[f * 2 + 1] = (unsigned char)both;
    }
    double sm = 0.0, sx = 0.0;
    for (int sd = 0; sd < 2; sd++)
        for (int l = 0; l < 3; l++) {
            const double *p0 = pt[sd][l], *p1 = pt[sd][l == 2 ? 4 : l + 1];
            double c = p0[0] + b->leg[sd][l].com_long * (p1[0] - p0[0]);
            sm += b->leg[sd][l].mass;
            sx += b->leg[sd][l].mass * c;
        }
    sm += b->trunk.mass;
    sx += b->trunk.mass * (hx + b->trunk.com_long * lean);
    return sx / sm;
}

/* Single support with the centre of mass 0.1 m beyond the toe's margin:
 * the whole-body moment puts the centre of pressure at x_c, off the foot;
 * it is held at the foot's front edge (0.20 m), the frames flagged, the
 * moment (x_c - 0.20) W left to the trunk residual, and the ankle's
 * plantarflexor moment the foot's statics with the force there,
 * 0.20 W - x_foot m_foot g (not x_c W - ...). The same pose with the
 * centre of mass over the foot is untouched; and with a plate measuring
 * the off-foot load the foot keeps it. Then double support: the moment
 * shared between the feet under their bounds against a brute-force
 * minimisation, and beyond both feet each at its front edge. */
static void test_cop_clamp(void **state)
{
    (void)state;
    gait_error err;
    gait_dyn_body b;
    trunk_body(&b);
    const double W = b.mass * b.gravity;
    const size_t n = 50;
    gait_dyn_options o;
    gait_dyn_options_default(&o);
    o.kin_cutoff_hz = 0.0;
    o.force_cutoff_hz = 0.0;

    /* (a) off the foot */
    gait_dyn_motion m;
    double xc = still_pose(&m, &b, n, 0.30, 0.10, 0, 0.0);
    assert_true(xc > 0.30 && xc < 0.38); /* beyond 0.20, a plate would still find the foot */
    gait_dyn_result *r = NULL;
    assert_int_equal(gait_dyn_solve(&b, &m, NULL, NULL, &o, &r, &err), 0);
    double ex = (xc - 0.20) * W, worst = 0.0;
    double xf = 0.0 + b.leg[0][2].com_long * 0.15; /* the foot's centre of mass */
    double ank = 0.20 * W - xf * b.leg[0][2].mass * b.gravity;
    for (size_t f = 0; f < n; f++) {
        const double *g = &r->grf[(f * 2) * 3];
        assert_int_equal(r->source[f * 2], GAIT_DYN_SRC_ESTIMATED);
        assert_true(r->cop_clamped[f * 2] && !r->cop_clamped[f * 2 + 1]);
        assert_true(r->flags[f] & GAIT_DYN_FLAG_COP_CLAMPED);
        worst = fmax(worst, fabs(g[1] - W) / W);
        worst = fmax(worst, fabs(g[2] / g[1] - 0.20));
        worst = fmax(worst, fabs(r->cop_excess[f] - ex) / ex);
        worst = fmax(worst, fabs(r->residual[f * 3 + 2] - ex) / ex);
        worst = fmax(worst, fabs(r->moment[(f * 2) * GAIT_DYN_MAX_JOINTS + GAIT_DYN_ANKLE] - ank) / ank);
    }
    printf("centre of mass at %.3f m, 0.20 m the foot's front edge: centre of pressure held "
           "there, excess %.1f N m to the trunk residual, ankle %.1f N m (unclamped %.1f); "
           "worst relative deviation %.3g\n", xc, ex, ank,
           xc * W - xf * b.leg[0][2].mass * b.gravity, worst);
    assert_true(worst < 1e-9);
    gait_dyn_stride_summary ss;
    assert_int_equal(gait_dyn_stride(r, &b, 5, 44, 1.2, NAN, &ss, &err), 0);
    assert_true(ss.est_frames[0] == 40 && ss.cop_clamped[0] == 40);
    assert_true(ss.est_frames[1] == 0 && ss.cop_clamped[1] == 0);
    assert_true((ss.flags & GAIT_DYN_STRIDE_COP_CLAMPED) && ss.cop_legs == 1u);
    assert_true(fabs(ss.cop_excess_max - ex) < 1e-9 * ex);
    gait_dyn_result_free(r);

    /* (a') a plate under the foot measuring that load: kept as measured */
    gait_trial *t = NULL;
    assert_int_equal(gait_trial_create(&t, n, 0, 100.0, &err), 0);
    assert_int_equal(gait_trial_set_plates(t, 1, n, 100.0, &err), 0);
    gait_force_sample *fs = gait_trial_plate(t, 0);
    for (size_t f = 0; f < n; f++) {
        fs[f].force[0] = 0.0;
        fs[f].force[1] = W;
        fs[f].force[2] = 0.0;
        fs[f].cop[0] = xc;
        fs[f].cop[1] = fs[f].cop[2] = 0.0;
        fs[f].free_moment = 0.0;
    }
    assert_int_equal(gait_dyn_solve(&b, &m, t, NULL, &o, &r, &err), 0);
    for (size_t f = 0; f < n; f++) {
        assert_int_equal(r->source[f * 2], GAIT_DYN_SRC_PLATE);
        assert_false(r->flags[f] & GAIT_DYN_FLAG_COP_CLAMPED);
        assert_true(fabs(r->grf[(f * 2) * 3 + 2] / r->grf[(f * 2) * 3 + 1] - xc) < 1e-12);
        assert_true(r->cop_excess[f] == 0.0);
    }
    gait_dyn_result_free(r);
    gait_trial_free(t);
    gait_dyn_motion_release(&m);

    /* (b) over the foot: nothing held, nothing flagged */
    xc = still_pose(&m, &b, n, 0.06, 0.0, 0, 0.0);
    assert_true(xc > -0.09 && xc < 0.20);
    assert_int_equal(gait_dyn_solve(&b, &m, NULL, NULL, &o, &r, &err), 0);
    for (size_t f = 0; f < n; f++) {
        assert_false(r->flags[f] & GAIT_DYN_FLAG_COP_CLAMPED);
        assert_true(fabs(r->grf[(f * 2) * 3 + 2] / r->grf[(f * 2) * 3 + 1] - xc) < 1e-9);
        assert_true(r->cop_excess[f] == 0.0 && fabs(r->residual[f * 3 + 2]) < 1e-9);
    }
    assert_int_equal(gait_dyn_stride(r, &b, 5, 44, 1.2, NAN, &ss, &err), 0);
    assert_true(ss.est_frames[0] == 40 && ss.cop_clamped[0] == 0 && ss.cop_excess_max == 0.0);
    assert_false(ss.flags & GAIT_DYN_STRIDE_COP_CLAMPED);
    gait_dyn_result_free(r);
    gait_dyn_motion_release(&m);

    /* (c) double support, the right foot down 0.6 m ahead (extent [0.51,
     * 0.80]), the load passing from the left (trailing: further back) to
     * the right over the record; each frame's centres of pressure against
     * a brute-force minimisation of sum (x_i - mid_i)^2 under sum F_i x_i =
     * x_c W and the bounds (x_left on a grid, x_right from the constraint;
     * none feasible: both feet at the edges nearest M, the rest the
     * excess), for a centre of mass between the feet (feasible while the
     * vertical shares allow, beyond the front or the back edges near the
     * ends of the transfer) and one ahead of both */
    const double pos[2][2] = { { 0.40, 0.0 }, { 0.85, 0.15 } };
    for (int c = 0; c < 2; c++) {
        xc = still_pose(&m, &b, n, pos[c][0], pos[c][1], 1, 0.6);
        assert_int_equal(gait_dyn_solve(&b, &m, NULL, NULL, &o, &r, &err), 0);
        const double lo[2] = { -0.09, 0.51 }, hi[2] = { 0.20, 0.80 }, mid[2] = { 0.075, 0.675 };
        double dev = 0.0, dex = 0.0;
        size_t nclamp = 0, nref = 0;
        for (size_t f = 0; f < n; f++) {
            double F[2] = { r->grf[(f * 2) * 3 + 1], r->grf[(f * 2 + 1) * 3 + 1] };
            assert_true(fabs(F[0] + F[1] - W) < 1e-9 * W);
            nclamp += r->cop_clamped[f * 2] || r->cop_clamped[f * 2 + 1];
            double M = xc * W, best = INFINITY, bx[2] = { NAN, NAN };
            if (F[0] < 0.01 * W || F[1] < 0.01 * W)
                continue; /* a foot all but unloaded: its centre of pressure hardly matters */
            for (int q = 0; q <= 200000; q++) {
                double x0 = lo[0] + (hi[0] - lo[0]) * q / 200000.0, x1 = (M - F[0] * x0) / F[1];
                if (x1 < lo[1] || x1 > hi[1])
                    continue;
                double obj = (x0 - mid[0]) * (x0 - mid[0]) + (x1 - mid[1]) * (x1 - mid[1]);
                if (obj < best) {
                    best = obj;
                    bx[0] = x0;
                    bx[1] = x1;
                }
            }
            double exr = 0.0;
            if (!isfinite(best)) {
                /* no placement makes M: both at the edges nearest it */
                const double *e = M > F[0] * hi[0] + F[1] * hi[1] ? hi : lo;
                bx[0] = e[0];
                bx[1] = e[1];
                exr = M - F[0] * e[0] - F[1] * e[1];
            }
            nref++;
            for (int sd = 0; sd < 2; sd++)
                dev = fmax(dev, fabs(r->grf[(f * 2 + (size_t)sd) * 3 + 2] / F[sd] - bx[sd]));
            dex = fmax(dex, fabs(r->cop_excess[f] - exr));
            dex = fmax(dex, fabs(r->residual[f * 3 + 2] - exr));
        }
        printf("double support, centre of mass at %.3f m: %zu of %zu frames held at an edge; "
               "centres of pressure within %.2g m of the brute force (%zu frames), excess "
               "and trunk residual within %.2g N m\n", xc, nclamp, n, dev, nref, dex);
        assert_true(nref > 30 && nclamp > 0);
        assert_true(dev < 2e-5 && dex < 1e-6 * W);
        gait_dyn_result_free(r);
        gait_dyn_motion_release(&m);
    }
}

/* gait_dyn_segment_join against point masses: each link as two masses
 * m/2 at its centre +- sqrt(I/m) along its axis (the same mass, centre and
 * inertia), the joined link's centre and inertia summed from the four
 * points directly; bad input refused, out untouched. */
static void test_segment_join(void **state)
{
    (void)state;
    gait_dyn_segment a = { 0.8, 0.4, 0.05, 0.002 }, b = { 0.1, 0.5, -0.1, 0.0001 }, o;
    double la = 0.16, lb = 0.06;
    assert_int_equal(gait_dyn_segment_join(&a, la, &b, lb, &o, NULL), GAIT_OK);
    double px[4], py[4], pm[4];
    const gait_dyn_segment *s2[2] = { &a, &b };
    double base[2] = { 0.0, la }, len[2] = { la, lb };
    for (int k = 0; k < 2; k++) {
        double cx = base[k] + s2[k]->com_long * len[k], cy = s2[k]->com_perp * len[k];
        double r = sqrt(s2[k]->inertia / s2[k]->mass);
        for (int q = 0; q < 2; q++) {
            px[2 * k + q] = cx + (q ? r : -r);
            py[2 * k + q] = cy;
            pm[2 * k + q] = 0.5 * s2[k]->mass;
        }
    }
    double M = 0, X = 0, Y = 0, I = 0;
    for (int q = 0; q < 4; q++) {
        M += pm[q];
        X += pm[q] * px[q];
        Y += pm[q] * py[q];
    }
    X /= M;
    Y /= M;
    for (int q = 0; q < 4; q++)
        I += pm[q] * ((px[q] - X) * (px[q] - X) + (py[q] - Y) * (py[q] - Y));
    printf("join: mass %.4f (%.4f), centre %.6f %.6f (%.6f %.6f), inertia %.8f (%.8f)\n", o.mass, M,
           o.com_long * (la + lb), o.com_perp * (la + lb), X, Y, o.inertia, I);
    assert_true(fabs(o.mass - M) < 1e-12);
    assert_true(fabs(o.com_long * (la + lb) - X) < 1e-12 && fabs(o.com_perp * (la + lb) - Y) < 1e-12);
    assert_true(fabs(o.inertia - I) < 1e-12);
    gait_dyn_segment keep = o;
    gait_dyn_segment bad = b;
    bad.mass = 0.0;
    assert_int_equal(gait_dyn_segment_join(&a, la, &bad, lb, &o, NULL), GAIT_EINVAL);
    assert_int_equal(gait_dyn_segment_join(&a, NAN, &b, lb, &o, NULL), GAIT_EINVAL);
    assert_int_equal(gait_dyn_segment_join(&a, la, &b, -1.0, &o, NULL), GAIT_EINVAL);
    assert_int_equal(gait_dyn_segment_join(NULL, la, &b, lb, &o, NULL), GAIT_EINVAL);
    assert_memory_equal(&keep, &o, sizeof o);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vs_model_floating),
        cmocka_unit_test(test_recover_torques),
        cmocka_unit_test(test_criteria),
        cmocka_unit_test(test_com_integration),
        cmocka_unit_test(test_compare),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_double_support_estimate),
        cmocka_unit_test(test_segment_join),
        cmocka_unit_test(test_stride_mirror),
        cmocka_unit_test(test_cop_clamp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
