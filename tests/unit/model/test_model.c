/* Unit tests of core/src/model (gait/model.h), every variant (5, 7, 9 links)
 * and both contact configurations:
 *  - energy conservation of a 2 s RK4 simulation at 1 kHz, zero inputs;
 *  - inverse dynamics of forward dynamics returns the inputs (1e-9);
 *  - analytic linearisation against central finite differences (1e-6);
 *  - physics checks with a closed-form answer (free fall, static ground
 *    torque = M g (x_com - x_contact));
 *  - point Jacobian against finite differences of the point position;
 *  - the heel-strike impact map: the contact sticks, angular momentum about
 *    it is conserved, linear momentum changes by the impulse, kinetic
 *    energy is lost, a second impact is the identity;
 *  - double support (both feet held): the constraint acceleration, the held
 *    forces against inverse dynamics, energy and feet drift of an
 *    unactuated closed-chain simulation;
 *  - bad input; no allocation in the dynamics calls;
 *  - the body-segment tables in the code against ../shared/data/bmc (skipped
 *    without GAIT_DATA).
 * The independent MuJoCo oracle is test_model_mujoco.c. */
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
#include "gait/model.h"
#include "model/model_int.h" /* gm_sincos, the model's own sin/cos kernel */
#include "model_testlib.h"
#include "testutil.h"

#define NQ GAIT_MODEL_MAX_NQ
#define NU GAIT_MODEL_MAX_NU

static const gait_model_variant variants[3] = {GAIT_MODEL_5LINK, GAIT_MODEL_7LINK,
                                               GAIT_MODEL_9LINK};
static const gait_model_contact contacts[2] = {GAIT_CONTACT_PINNED, GAIT_CONTACT_FLOATING};

static double max_abs(size_t n, const double *a)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++)
        if (fabs(a[i]) > m)
            m = fabs(a[i]);
    return m;
}

/* ---------------------------------------------------------------- energy */

static void rhs(const gait_model *m, gait_model_data *d, const double *x, double *dx)
{
    size_t nq = gait_model_nq(m);
    double zdd[NQ];
    int rc = gait_model_forward(m, d, x, x + nq, NULL, NULL, 0, zdd, NULL);
    assert_int_equal(rc, 0);
    memcpy(dx, x + nq, sizeof(double) * nq);
    memcpy(dx + nq, zdd, sizeof(double) * nq);
}

/* Fixed-step RK4 at h for 2 s from x0 with zero inputs; returns the largest
 * |E - E0| / |E0| and the largest kinetic energy. */
static double rk4_drift(const gait_model *m, gait_model_data *d, const double *x0, double h,
                        double *Tmax, double *E0out)
{
    size_t nq = gait_model_nq(m), nx = 2 * nq;
    double x[2 * NQ], k1[2 * NQ], k2[2 * NQ], k3[2 * NQ], k4[2 * NQ], t[2 * NQ];
    memcpy(x, x0, sizeof(double) * nx);
    double T, V;
    assert_int_equal(gait_model_energy(m, d, x, x + nq, &T, &V, NULL), 0);
    double E0 = T + V, worst = 0.0;
    *Tmax = T;
    int steps = (int)lround(2.0 / h);
    for (int step = 0; step < steps; step++) {
        rhs(m, d, x, k1);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + 0.5 * h * k1[i];
        rhs(m, d, t, k2);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + 0.5 * h * k2[i];
        rhs(m, d, t, k3);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + h * k3[i];
        rhs(m, d, t, k4);
        for (size_t i = 0; i < nx; i++)
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        assert_int_equal(gait_model_energy(m, d, x, x + nq, &T, &V, NULL), 0);
        *Tmax = fmax(*Tmax, T);
        worst = fmax(worst, fabs(T + V - E0));
    }
    *E0out = E0;
    return worst / fabs(E0);
}

/* Floating base: the energy of the motion about the COM, T - 1/2 M |v_com|^2,
 * is conserved on its own (gravity only accelerates the COM), which is a
 * much stricter test than T + V dominated by the free fall. Returns its
 * largest relative change over 2 s of RK4 at h. */
static double rk4_internal_drift(const gait_model *m, gait_model_data *d, const double *x0,
                                 double h, double *Tint0)
{
    size_t nq = gait_model_nq(m), nx = 2 * nq;
    double x[2 * NQ], k1[2 * NQ], k2[2 * NQ], k3[2 * NQ], k4[2 * NQ], t[2 * NQ];
    double M = gait_model_total_mass(m), T, V, p[2], v[2];
    memcpy(x, x0, sizeof(double) * nx);
    assert_int_equal(gait_model_energy(m, d, x, x + nq, &T, &V, NULL), 0);
    assert_int_equal(gait_model_com(m, d, x, x + nq, p, v, NULL), 0);
    double I0 = T - 0.5 * M * (v[0] * v[0] + v[1] * v[1]), worst = 0.0;
    int steps = (int)lround(2.0 / h);
    for (int step = 0; step < steps; step++) {
        rhs(m, d, x, k1);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + 0.5 * h * k1[i];
        rhs(m, d, t, k2);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + 0.5 * h * k2[i];
        rhs(m, d, t, k3);
        for (size_t i = 0; i < nx; i++)
            t[i] = x[i] + h * k3[i];
        rhs(m, d, t, k4);
        for (size_t i = 0; i < nx; i++)
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        assert_int_equal(gait_model_energy(m, d, x, x + nq, &T, &V, NULL), 0);
        assert_int_equal(gait_model_com(m, d, x, x + nq, p, v, NULL), 0);
        worst = fmax(worst, fabs(T - 0.5 * M * (v[0] * v[0] + v[1] * v[1]) - I0));
    }
    *Tint0 = I0;
    return worst / I0;
}

/* The stable hanging equilibrium of a pinned chain. With absolute angles
 * the gravity term of angle i depends on th_i alone, g_i = g (cos th_i A_x
 * - sin th_i A_y), so A_i is read off g(0) and g(pi/2) and every segment
 * is turned until R(th_i) A_i points straight down. */
static void hanging_pose(const gait_model *m, gait_model_data *d, double *z)
{
    size_t n = gait_model_nseg(m);
    double z0[NQ] = {0}, z1[NQ] = {0}, g0[NQ], g1[NQ];
    for (size_t i = 0; i < n; i++)
        z1[i] = M_PI / 2.0;
    assert_int_equal(gait_model_gravity(m, d, z0, g0, NULL), 0);
    assert_int_equal(gait_model_gravity(m, d, z1, g1, NULL), 0);
    for (size_t i = 0; i < n; i++)
        z[i] = -M_PI / 2.0 - atan2(-g1[i], g0[i]);
}

static void test_energy_conservation(void **state)
{
    (void)state;
    double overall = 0.0;
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++) {
            gait_model *m;
            gait_model_data *d;
            assert_int_equal(mt_make(variants[vi], contacts[ci], GAIT_BSP_DELEVA_MALE, &m, &d), 0);
            size_t nq = gait_model_nq(m), n = gait_model_nseg(m);
            unsigned long long rng = 1234 + (unsigned)vi * 7 + (unsigned)ci;
            double x[2 * NQ], Tmax, E0;
            mt_random_state(&rng, m, 0.1, 0.5, x, x + nq);
            if (contacts[ci] == GAIT_CONTACT_PINNED) {
                /* Asserted case: moderate swinging about the hanging
                 * equilibrium (0.1 rad, 0.5 rad/s). */
                double zh[NQ];
                hanging_pose(m, d, zh);
                for (size_t i = 0; i < n; i++)
                    x[i] = zh[i] + gait_test_rand(&rng, -0.1, 0.1);
            }
            double rel = rk4_drift(m, d, x, 1e-3, &Tmax, &E0);
            printf("energy %d-link %-8s: E0 = %9.3f J, max kinetic %8.2f J, 2 s RK4 at 1 kHz: "
                   "max |E - E0| / |E0| = %.3e\n",
                   (int)variants[vi], mt_contact_name(contacts[ci]), E0, Tmax, rel);
            overall = fmax(overall, rel);
            if (contacts[ci] == GAIT_CONTACT_FLOATING) {
                double I0, ri = rk4_internal_drift(m, d, x, 1e-3, &I0);
                printf("   (motion about the COM: T - M|v_com|^2/2 = %.3f J, max relative "
                       "change %.3e)\n", I0, ri);
                overall = fmax(overall, ri);
            }
            if (contacts[ci] == GAIT_CONTACT_PINNED) {
                /* Reported only: the collapse from the upright walking
                 * pose. With zero torques the light free feet then spin
                 * (angular accelerations ~1e4 rad/s^2) and a fixed 1 ms
                 * step is not enough; halving the step cuts the drift by
                 * ~16, the signature of RK4's own error, not of the model. */
                double T2, rel1, rel2;
                mt_random_state(&rng, m, 0.1, 0.5, x, x + nq);
                rel1 = rk4_drift(m, d, x, 1e-3, &Tmax, &E0);
                rel2 = rk4_drift(m, d, x, 5e-4, &T2, &E0);
                printf("   (upright collapse, not asserted: drift %.2e at 1 ms, %.2e at 0.5 ms, "
                       "ratio %.1f, max kinetic %.0f J)\n", rel1, rel2, rel1 / rel2, Tmax);
            }
            gait_model_data_free(d);
            gait_model_free(m);
        }
    assert_true(overall < 1e-6);
}

/* ----------------------------------------------------------- consistency */

static size_t make_forces(unsigned long long *rng, const gait_model *m, gait_model_data *d,
                          const double *z, gait_model_force *f)
{
    /* A ground reaction on the swing leg's distal segment at a point near
     * its ankle/toe, and a push on the trunk. */
    double pts[GAIT_PT_COUNT][2];
    assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
    size_t n = gait_model_nseg(m);
    int seg = n == 5 ? GAIT_SEG_SHANK2 : GAIT_SEG_FOOT2;
    f[0].segment = seg;
    f[0].point[0] = pts[GAIT_PT_ANKLE2][0] + gait_test_rand(rng, -0.05, 0.15);
    f[0].point[1] = pts[GAIT_PT_ANKLE2][1] - gait_test_rand(rng, 0.0, 0.07);
    f[0].force[0] = gait_test_rand(rng, -150, 150);
    f[0].force[1] = gait_test_rand(rng, 100, 800);
    f[0].moment = gait_test_rand(rng, -5, 5);
    f[1].segment = GAIT_SEG_TRUNK;
    f[1].point[0] = pts[GAIT_PT_TRUNK_TOP][0];
    f[1].point[1] = pts[GAIT_PT_TRUNK_TOP][1];
    f[1].force[0] = gait_test_rand(rng, -50, 50);
    f[1].force[1] = gait_test_rand(rng, -50, 50);
    f[1].moment = 0.0;
    return 2;
}

static void test_inverse_of_forward(void **state)
{
    (void)state;
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++)
            for (int withf = 0; withf < 2; withf++) {
                gait_model *m;
                gait_model_data *d;
                assert_int_equal(mt_make(variants[vi], contacts[ci], GAIT_BSP_DEMPSTER_WINTER, &m, &d), 0);
                size_t nq = gait_model_nq(m), nu = gait_model_nu(m), nj = gait_model_njoint(m);
                double C[NQ * NU];
                gait_model_input_map(m, C);
                unsigned long long rng = 99 + (unsigned)(vi * 4 + ci * 2 + withf);
                double worst = 0.0, worst_q = 0.0, worst_root = 0.0;
                for (int it = 0; it < 300; it++) {
                    double z[NQ], zd[NQ], u[NU], zdd[NQ];
                    gait_model_force f[2];
                    mt_random_state(&rng, m, 0.5, 3.0, z, zd);
                    for (size_t j = 0; j < nu; j++)
                        u[j] = gait_test_rand(&rng, -80, 80);
                    size_t nf = withf ? make_forces(&rng, m, d, z, f) : 0;
                    assert_int_equal(gait_model_forward(m, d, z, zd, u, f, nf, zdd, NULL), 0);
                    gait_model_id id;
                    assert_int_equal(gait_model_inverse(m, d, z, zd, zdd, f, nf, &id, NULL), 0);
                    double e = 0.0;
                    for (size_t j = 0; j < nu; j++)
                        e = fmax(e, fabs(id.u[j] - u[j]) / fmax(fabs(u[j]), 1.0));
                    worst = fmax(worst, e);
                    for (size_t i = 0; i < nq; i++) {
                        double cu = 0.0;
                        for (size_t j = 0; j < nu; j++)
                            cu += C[i * nu + j] * u[j];
                        worst_q = fmax(worst_q, fabs(id.Q[i] - cu) / fmax(fabs(cu), 1.0));
                    }
                    /* Pinned: the ground torque is the last input; floating:
                     * the residual at the hip must vanish. */
                    if (contacts[ci] == GAIT_CONTACT_FLOATING) {
                        double r = fmax(fabs(id.root_force[0]), fmax(fabs(id.root_force[1]),
                                                                     fabs(id.root_moment)));
                        worst_root = fmax(worst_root, r);
                    } else {
                        assert_true(fabs(id.root_moment - u[nu - 1]) < 1e-9 * fmax(1.0, fabs(u[nu - 1])));
                    }
                    (void)nj;
                }
                printf("ID(FD) %d-link %-8s %s: max rel |u_ID - u| = %.2e, |Q - C u| = %.2e, "
                       "floating residual %.2e\n",
                       (int)variants[vi], mt_contact_name(contacts[ci]),
                       withf ? "with forces" : "no forces  ", worst, worst_q, worst_root);
                assert_true(worst < 1e-9);
                assert_true(worst_q < 1e-9);
                assert_true(worst_root < 1e-8);
                gait_model_data_free(d);
                gait_model_free(m);
            }
}

/* Pinned model without the ground torque input: FD then ID gives a zero
 * ground torque. */
static void test_pinned_without_ground_torque(void **state)
{
    (void)state;
    gait_model_spec sp;
    assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_FEMALE, 1.65, 60.0, NULL), 0);
    sp.contact_torque_input = 0;
    gait_model *m;
    gait_model_data *d;
    assert_int_equal(gait_model_create(&sp, &m, NULL), 0);
    assert_int_equal(gait_model_data_create(m, &d, NULL), 0);
    assert_int_equal(gait_model_nu(m), 6);
    unsigned long long rng = 5;
    double z[NQ], zd[NQ], zdd[NQ], u[NU];
    mt_random_state(&rng, m, 0.3, 2.0, z, zd);
    for (int j = 0; j < 6; j++)
        u[j] = gait_test_rand(&rng, -50, 50);
    assert_int_equal(gait_model_forward(m, d, z, zd, u, NULL, 0, zdd, NULL), 0);
    gait_model_id id;
    assert_int_equal(gait_model_inverse(m, d, z, zd, zdd, NULL, 0, &id, NULL), 0);
    assert_true(fabs(id.root_moment) < 1e-9);
    for (int j = 0; j < 6; j++)
        assert_true(fabs(id.u[j] - u[j]) < 1e-9 * fmax(1.0, fabs(u[j])));
    gait_model_data_free(d);
    gait_model_free(m);
}

/* -------------------------------------------------------- closed-form physics */

static void test_free_fall_and_statics(void **state)
{
    (void)state;
    for (int vi = 0; vi < 3; vi++) {
        gait_model *m;
        gait_model_data *d;
        /* Floating, at rest, no input: every point falls at g, no rotation. */
        assert_int_equal(mt_make(variants[vi], GAIT_CONTACT_FLOATING, GAIT_BSP_DELEVA_MALE, &m, &d), 0);
        size_t n = gait_model_nseg(m), nq = gait_model_nq(m);
        unsigned long long rng = 77;
        double z[NQ], zd[NQ], zdd[NQ];
        mt_random_state(&rng, m, 0.4, 0.0, z, zd);
        memset(zd, 0, sizeof zd);
        assert_int_equal(gait_model_forward(m, d, z, zd, NULL, NULL, 0, zdd, NULL), 0);
        for (size_t i = 0; i < n; i++)
            assert_true(fabs(zdd[i]) < 1e-10);
        assert_true(fabs(zdd[n]) < 1e-10);
        assert_true(fabs(zdd[n + 1] + 9.81) < 1e-10);
        /* Momentum: with an external force F, M a_com = F + M g. Check via
         * the COM acceleration by finite differences of the COM velocity. */
        gait_model_force f = {GAIT_SEG_TRUNK, {z[n] + 0.1, z[n + 1] + 0.3}, {40.0, 900.0}, 3.0};
        mt_random_state(&rng, m, 0.4, 1.0, z, zd);
        f.point[0] = z[n] + 0.05;
        f.point[1] = z[n + 1] + 0.2;
        assert_int_equal(gait_model_forward(m, d, z, zd, NULL, &f, 1, zdd, NULL), 0);
        double z1[NQ], zd1[NQ], z0[NQ], zd0[NQ], p[2], v1[2], v0[2];
        const double eps = 1e-6;
        for (size_t i = 0; i < nq; i++) {
            z1[i] = z[i] + eps * zd[i];
            zd1[i] = zd[i] + eps * zdd[i];
            z0[i] = z[i] - eps * zd[i];
            zd0[i] = zd[i] - eps * zdd[i];
        }
        assert_int_equal(gait_model_com(m, d, z1, zd1, p, v1, NULL), 0);
        assert_int_equal(gait_model_com(m, d, z0, zd0, p, v0, NULL), 0);
        double M = gait_model_total_mass(m);
        double ax = (v1[0] - v0[0]) / (2 * eps), ay = (v1[1] - v0[1]) / (2 * eps);
        assert_true(fabs(M * ax - 40.0) < 1e-4 * 900.0);
        assert_true(fabs(M * ay - (900.0 - M * 9.81)) < 1e-4 * 900.0);
        gait_model_data_free(d);
        gait_model_free(m);

        /* Pinned, at rest: ground force (0, M g) and torque M g (x_com - x_c). */
        assert_int_equal(mt_make(variants[vi], GAIT_CONTACT_PINNED, GAIT_BSP_DEMPSTER_WINTER, &m, &d), 0);
        mt_random_state(&rng, m, 0.3, 0.0, z, zd);
        memset(zd, 0, sizeof zd);
        memset(zdd, 0, sizeof zdd);
        gait_model_id id;
        assert_int_equal(gait_model_inverse(m, d, z, zd, zdd, NULL, 0, &id, NULL), 0);
        double pts[GAIT_PT_COUNT][2];
        assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
        M = gait_model_total_mass(m);
        double P2 = M * 9.81 * (pts[GAIT_PT_COM][0] - pts[GAIT_PT_CONTACT][0]);
        assert_true(fabs(id.root_force[0]) < 1e-9);
        assert_true(fabs(id.root_force[1] - M * 9.81) < 1e-9 * M * 9.81);
        assert_true(fabs(id.root_moment - P2) < 1e-9 * M * 9.81);
        /* Static hip torque on the swing thigh: the moment of the swing
         * leg's weight about the hip. */
        double mx = 0.0, ml = 0.0;
        for (size_t s = 0; s < n; s++)
            if (s == 2 || s == 4 || s == 6 || s == 8) {
                const gait_model_spec *sp = gait_model_get_spec(m);
                mx += sp->seg[s].mass * pts[GAIT_PT_SEG_COM0 + s][0];
                ml += sp->seg[s].mass;
            }
        double hip2 = ml * 9.81 * (mx / ml - pts[GAIT_PT_HIP][0]);
        assert_true(fabs(id.torque[GAIT_JOINT_HIP2] - hip2) < 1e-9 * M * 9.81);
        /* Static joint reactions (on the distal segment from the proximal
         * one): the trunk holds the swing leg up with its weight; the stance
         * thigh pushes the stance shank down with the weight above the knee. */
        assert_true(fabs(id.reaction[GAIT_JOINT_HIP2][0]) < 1e-9);
        assert_true(fabs(id.reaction[GAIT_JOINT_HIP2][1] - ml * 9.81) < 1e-9 * M * 9.81);
        {
            const gait_model_spec *sp = gait_model_get_spec(m);
            double below = sp->seg[GAIT_SEG_SHANK1].mass + (n >= 7 ? sp->seg[GAIT_SEG_FOOT1].mass : 0.0) +
                           (n == 9 ? sp->seg[GAIT_SEG_TOE1].mass : 0.0);
            assert_true(fabs(id.reaction[GAIT_JOINT_KNEE1][0]) < 1e-9);
            assert_true(fabs(id.reaction[GAIT_JOINT_KNEE1][1] + (M - below) * 9.81) < 1e-9 * M * 9.81);
        }
        gait_model_data_free(d);
        gait_model_free(m);
    }
}

/* ---------------------------------------------------------- linearisation */

/* Local coordinates (segment frame) of world point p on seg at z. */
static void world_to_local(const gait_model *m, gait_model_data *d, const double *z, int seg,
                           const double p[2], double loc[2])
{
    double o[2], ex[2], zero[2] = {0, 0}, one[2] = {1, 0};
    assert_int_equal(gait_model_segment_point(m, d, z, seg, zero, o, NULL), 0);
    assert_int_equal(gait_model_segment_point(m, d, z, seg, one, ex, NULL), 0);
    double ux = ex[0] - o[0], uy = ex[1] - o[1];
    double rx = p[0] - o[0], ry = p[1] - o[1];
    loc[0] = ux * rx + uy * ry;
    loc[1] = -uy * rx + ux * ry;
}

static void fd_eval(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                    const double *u, const gait_model_force *f0, const double loc[][2], size_t nf,
                    double *zdd)
{
    gait_model_force f[2];
    for (size_t i = 0; i < nf; i++) {
        f[i] = f0[i];
        assert_int_equal(gait_model_segment_point(m, d, z, f[i].segment, loc[i], f[i].point, NULL), 0);
    }
    assert_int_equal(gait_model_forward(m, d, z, zd, u, f, nf, zdd, NULL), 0);
}

static void test_linearisation(void **state)
{
    (void)state;
    double overall = 0.0;
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++) {
            gait_model *m;
            gait_model_data *d;
            assert_int_equal(mt_make(variants[vi], contacts[ci], GAIT_BSP_DELEVA_FEMALE, &m, &d), 0);
            size_t nq = gait_model_nq(m), nu = gait_model_nu(m);
            unsigned long long rng = 4242 + (unsigned)(vi * 2 + ci);
            double worst = 0.0;
            for (int it = 0; it < 20; it++) {
                double z[NQ], zd[NQ], u[NU], A[NQ * 2 * NQ], Bu[NQ * NU], zdd[NQ];
                gait_model_force f[2];
                double loc[2][2];
                mt_random_state(&rng, m, 0.5, 2.0, z, zd);
                for (size_t j = 0; j < nu; j++)
                    u[j] = gait_test_rand(&rng, -50, 50);
                size_t nf = (it & 1) ? make_forces(&rng, m, d, z, f) : 0;
                for (size_t i = 0; i < nf; i++)
                    world_to_local(m, d, z, f[i].segment, f[i].point, loc[i]);
                assert_int_equal(gait_model_linearize(m, d, z, zd, u, f, nf, A, Bu, zdd, NULL), 0);
                /* Central differences: columns of A (z then z') and Bu. */
                double Af[NQ * 2 * NQ], Bf[NQ * NU];
                /* Step 1e-5 (about the cube root of the rounding unit):
                 * truncation ~ eps^2, rounding ~ 1e-16 / eps. */
                for (size_t k = 0; k < 2 * nq + nu; k++) {
                    const double eps = k < 2 * nq ? 1e-5 : 1e-3;
                    double zp[NQ], zdp[NQ], up[NU], a[NQ], b[NQ];
                    for (int sgn = 0; sgn < 2; sgn++) {
                        memcpy(zp, z, sizeof zp);
                        memcpy(zdp, zd, sizeof zdp);
                        memcpy(up, u, sizeof up);
                        double e = sgn ? -eps : eps;
                        if (k < nq)
                            zp[k] += e;
                        else if (k < 2 * nq)
                            zdp[k - nq] += e;
                        else
                            up[k - 2 * nq] += e;
                        fd_eval(m, d, zp, zdp, up, f, (const double(*)[2])loc, nf, sgn ? b : a);
                    }
                    for (size_t i = 0; i < nq; i++) {
                        double v = (a[i] - b[i]) / (2 * eps);
                        if (k < 2 * nq)
                            Af[i * 2 * nq + k] = v;
                        else
                            Bf[i * nu + (k - 2 * nq)] = v;
                    }
                }
                /* Relative to the largest entry of the block (entries far
                 * below it are dominated by rounding in the differences). */
                double sa = max_abs(nq * 2 * nq, A), sb = max_abs(nq * nu, Bu);
                for (size_t i = 0; i < nq * 2 * nq; i++)
                    worst = fmax(worst, fabs(A[i] - Af[i]) / fmax(fabs(A[i]), 1e-3 * sa));
                for (size_t i = 0; i < nq * nu; i++)
                    worst = fmax(worst, fabs(Bu[i] - Bf[i]) / fmax(fabs(Bu[i]), 1e-3 * sb));
                /* zdd from linearize = forward */
                double zf[NQ];
                assert_int_equal(gait_model_forward(m, d, z, zd, u, f, nf, zf, NULL), 0);
                for (size_t i = 0; i < nq; i++)
                    assert_true(fabs(zf[i] - zdd[i]) <= 1e-12 * fmax(1.0, fabs(zf[i])));
            }
            printf("linearisation %d-link %-8s: max rel error vs central differences %.2e\n",
                   (int)variants[vi], mt_contact_name(contacts[ci]), worst);
            overall = fmax(overall, worst);
            gait_model_data_free(d);
            gait_model_free(m);
        }
    assert_true(overall < 1e-6);
}

/* ------------------------------------------------------------- kinematics */

static void test_jacobian_and_points(void **state)
{
    (void)state;
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++) {
            gait_model *m;
            gait_model_data *d;
            assert_int_equal(mt_make(variants[vi], contacts[ci], GAIT_BSP_DELEVA_MALE, &m, &d), 0);
            size_t n = gait_model_nseg(m), nq = gait_model_nq(m);
            unsigned long long rng = 31;
            double z[NQ], zd[NQ];
            mt_random_state(&rng, m, 0.5, 1.0, z, zd);
            double pts[GAIT_PT_COUNT][2];
            assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
            /* Segment lengths are preserved: |hip - knee| = thigh length. */
            const gait_model_spec *sp = gait_model_get_spec(m);
            double dx = pts[GAIT_PT_KNEE2][0] - pts[GAIT_PT_HIP][0];
            double dy = pts[GAIT_PT_KNEE2][1] - pts[GAIT_PT_HIP][1];
            assert_true(fabs(hypot(dx, dy) - sp->seg[GAIT_SEG_THIGH2].length) < 1e-12);
            /* The swing knee is along (sin a2, -cos a2) from the hip. */
            assert_true(fabs(dx - sp->seg[2].length * sin(z[2])) < 1e-12);
            assert_true(fabs(dy + sp->seg[2].length * cos(z[2])) < 1e-12);
            if (ci == 0) {
                assert_true(fabs(pts[GAIT_PT_CONTACT][0] - sp->ground[0]) < 1e-12);
                assert_true(fabs(pts[GAIT_PT_CONTACT][1] - sp->ground[1]) < 1e-12);
            } else {
                assert_true(fabs(pts[GAIT_PT_HIP][0] - z[n]) < 1e-12);
                assert_true(isnan(pts[GAIT_PT_CONTACT][0]));
            }
            if (n == 5)
                assert_true(isnan(pts[GAIT_PT_HEEL1][0]));
            /* Jacobian of the swing-side toe tip (or ankle) against finite
             * differences of gait_model_points. */
            int pt = n == 5 ? GAIT_PT_ANKLE2 : GAIT_PT_TOE2;
            int seg = n == 5 ? GAIT_SEG_SHANK2 : (n == 7 ? GAIT_SEG_FOOT2 : GAIT_SEG_TOE2);
            double J[2 * NQ];
            assert_int_equal(gait_model_point_jacobian(m, d, z, seg, pts[pt], J, NULL), 0);
            for (size_t k = 0; k < nq; k++) {
                double zp[NQ], pa[GAIT_PT_COUNT][2], pb[GAIT_PT_COUNT][2];
                memcpy(zp, z, sizeof zp);
                zp[k] += 1e-6;
                assert_int_equal(gait_model_points(m, d, zp, pa, NULL), 0);
                zp[k] -= 2e-6;
                assert_int_equal(gait_model_points(m, d, zp, pb, NULL), 0);
                for (int r = 0; r < 2; r++)
                    assert_true(fabs((pa[pt][r] - pb[pt][r]) / 2e-6 - J[r * nq + k]) < 1e-8);
            }
            /* Point acceleration: J z'' + J' z' against the second
             * difference of the position along z(t) = z + t z' + t^2/2 z''. */
            {
                double zdd[NQ], acc[2], acc0[2];
                for (size_t i = 0; i < nq; i++)
                    zdd[i] = gait_test_rand(&rng, -5, 5);
                assert_int_equal(gait_model_point_acc(m, d, z, zd, zdd, seg, pts[pt], acc, NULL), 0);
                assert_int_equal(gait_model_point_acc(m, d, z, zd, NULL, seg, pts[pt], acc0, NULL), 0);
                const double ht = 1e-4;
                double pp[3][2];
                for (int k = -1; k <= 1; k++) {
                    double zt[NQ], pk[GAIT_PT_COUNT][2];
                    for (size_t i = 0; i < nq; i++)
                        zt[i] = z[i] + k * ht * zd[i] + 0.5 * k * k * ht * ht * zdd[i];
                    assert_int_equal(gait_model_points(m, d, zt, pk, NULL), 0);
                    pp[k + 1][0] = pk[pt][0];
                    pp[k + 1][1] = pk[pt][1];
                }
                for (int r = 0; r < 2; r++) {
                    double fd = (pp[2][r] - 2 * pp[1][r] + pp[0][r]) / (ht * ht);
                    assert_true(fabs(fd - acc[r]) < 1e-4 * fmax(1.0, fabs(acc[r])));
                    double jz = 0.0;
                    for (size_t k = 0; k < nq; k++)
                        jz += J[r * nq + k] * zdd[k];
                    assert_true(fabs(acc0[r] + jz - acc[r]) < 1e-12 * fmax(1.0, fabs(acc[r])));
                }
            }
            /* COM velocity = d/dt COM position. */
            double c0[2], c1[2], vc[2], zz[NQ];
            assert_int_equal(gait_model_com(m, d, z, zd, c0, vc, NULL), 0);
            assert_true(fabs(c0[0] - pts[GAIT_PT_COM][0]) < 1e-12);
            for (size_t i = 0; i < nq; i++)
                zz[i] = z[i] + 1e-7 * zd[i];
            assert_int_equal(gait_model_com(m, d, zz, NULL, c1, NULL, NULL), 0);
            for (size_t i = 0; i < nq; i++)
                zz[i] = z[i] - 1e-7 * zd[i];
            assert_int_equal(gait_model_com(m, d, zz, NULL, c0, NULL, NULL), 0);
            assert_true(fabs((c1[0] - c0[0]) / 2e-7 - vc[0]) < 1e-6);
            assert_true(fabs((c1[1] - c0[1]) / 2e-7 - vc[1]) < 1e-6);
            /* Energy: T = 1/2 zd' B zd, V = g M y_com. */
            double T, V;
            assert_int_equal(gait_model_energy(m, d, z, zd, &T, &V, NULL), 0);
            double com[2];
            assert_int_equal(gait_model_com(m, d, z, NULL, com, NULL, NULL), 0);
            assert_true(fabs(V - 9.81 * gait_model_total_mass(m) * com[1]) < 1e-9 * fabs(V));
            gait_model_data_free(d);
            gait_model_free(m);
        }
}

/* -------------------------------------------------------------- bad input */

static void test_bad_input(void **state)
{
    (void)state;
    gait_model_spec sp;
    gait_model *m = NULL;
    gait_error err;
    assert_int_equal(gait_model_spec_default(&sp, (gait_model_variant)6, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_MALE, 1.8, 80, &err), GAIT_EINVAL);
    assert_non_null(strstr(err.msg, "variant"));
    assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_MALE, NAN, 80, &err), GAIT_EINVAL);
    assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_MALE, 1.8, -80, &err), GAIT_EINVAL);
    assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DELEVA_MALE, 1.8, 80, &err), 0);
    gait_model_spec bad = sp;
    bad.variant = (gait_model_variant)8;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    assert_null(m);
    bad = sp;
    bad.seg[GAIT_SEG_SHANK2].mass = 0.0;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    assert_non_null(strstr(err.msg, "shank2"));
    assert_non_null(strstr(err.msg, "mass"));
    bad = sp;
    bad.seg[GAIT_SEG_THIGH1].length = -0.4;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    assert_non_null(strstr(err.msg, "thigh1"));
    bad = sp;
    bad.seg[GAIT_SEG_FOOT1].inertia = NAN;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    bad = sp;
    bad.contact = (gait_model_contact)3;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    bad = sp;
    bad.contact_fraction = 1.5;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_EINVAL);
    bad = sp;
    bad.seg[GAIT_SEG_FOOT2].heel[0] = INFINITY;
    assert_int_equal(gait_model_create(&bad, &m, &err), GAIT_ENONFINITE);
    assert_null(m);
    /* Unused segments are ignored: a 7-link spec with garbage toes is fine. */
    bad = sp;
    bad.seg[GAIT_SEG_TOE1].mass = -1.0;
    assert_int_equal(gait_model_create(&bad, &m, &err), 0);
    gait_model_free(m);
    gait_model_free(NULL);
    gait_model_data_free(NULL);

    gait_model_data *d, *d2;
    gait_model *m2;
    assert_int_equal(gait_model_create(&sp, &m, NULL), 0);
    assert_int_equal(gait_model_data_create(m, &d, NULL), 0);
    sp.contact = GAIT_CONTACT_FLOATING;
    assert_int_equal(gait_model_create(&sp, &m2, NULL), 0);
    assert_int_equal(gait_model_data_create(m2, &d2, NULL), 0);
    double z[NQ] = {0}, zd[NQ] = {0}, out[NQ * NQ], keep[NQ * NQ];
    for (size_t i = 0; i < NQ * NQ; i++)
        out[i] = keep[i] = 12345.0;
    z[3] = NAN;
    assert_int_equal(gait_model_mass_matrix(m, d, z, out, &err), GAIT_ENONFINITE);
    assert_non_null(strstr(err.msg, "z[3]"));
    assert_non_null(strstr(err.msg, "shank1"));
    assert_memory_equal(out, keep, sizeof out);
    assert_int_equal(gait_model_forward(m, d, z, zd, NULL, NULL, 0, out, &err), GAIT_ENONFINITE);
    assert_memory_equal(out, keep, sizeof out);
    z[3] = 0.0;
    zd[5] = INFINITY;
    assert_int_equal(gait_model_bias(m, d, z, zd, out, &err), GAIT_ENONFINITE);
    assert_non_null(strstr(err.msg, "foot1"));
    zd[5] = 0.0;
    double u[NU] = {0};
    u[2] = NAN;
    assert_int_equal(gait_model_forward(m, d, z, zd, u, NULL, 0, out, &err), GAIT_ENONFINITE);
    assert_non_null(strstr(err.msg, "knee1"));
    assert_memory_equal(out, keep, sizeof out);
    /* Data of another model. */
    assert_int_equal(gait_model_mass_matrix(m, d2, z, out, &err), GAIT_EINVAL);
    /* Forces: unknown segment, NaN, too many. */
    gait_model_force f = {GAIT_SEG_TOE1, {0, 0}, {0, 100}, 0};
    assert_int_equal(gait_model_forward(m, d, z, zd, NULL, &f, 1, out, &err), GAIT_EINVAL);
    assert_non_null(strstr(err.msg, "segment 7"));
    f.segment = GAIT_SEG_FOOT2;
    f.force[0] = NAN;
    assert_int_equal(gait_model_forward(m, d, z, zd, NULL, &f, 1, out, &err), GAIT_ENONFINITE);
    assert_int_equal(gait_model_forward(m, d, z, zd, NULL, NULL, 1, out, &err), GAIT_EINVAL);
    assert_int_equal(gait_model_forward(m, d, z, zd, NULL, &f, 1000, out, &err), GAIT_ERANGE);
    assert_memory_equal(out, keep, sizeof out);
    gait_model_id id;
    memset(&id, 0x5a, sizeof id);
    gait_model_id idkeep = id;
    double acc[NQ] = {0};
    acc[4] = NAN;
    assert_int_equal(gait_model_inverse(m, d, zd, zd, acc, NULL, 0, &id, &err), GAIT_ENONFINITE);
    assert_non_null(strstr(err.msg, "acceleration z''[4] (shank2)"));
    assert_memory_equal(&id, &idkeep, sizeof id);
    z[0] = NAN;
    assert_int_equal(gait_model_inverse(m, d, z, zd, zd, NULL, 0, &id, &err), GAIT_ENONFINITE);
    assert_memory_equal(&id, &idkeep, sizeof id);
    assert_int_equal(gait_model_linearize(m, d, z, zd, NULL, NULL, 0, out, NULL, NULL, &err),
                     GAIT_ENONFINITE);
    assert_memory_equal(out, keep, sizeof out);
    double pts[GAIT_PT_COUNT][2];
    assert_int_equal(gait_model_points(m, d, z, pts, &err), GAIT_ENONFINITE);
    assert_int_equal(gait_model_segment_point(m, d, zd, 11, zd, pts[0], &err), GAIT_EINVAL);
    assert_int_equal(gait_model_mass_matrix(NULL, d, zd, out, &err), GAIT_EINVAL);
    assert_string_equal(gait_segment_name(GAIT_SEG_TOE2), "toe2");
    assert_string_equal(gait_segment_name(42), "?");
    assert_int_equal(gait_segment_index("Shank2"), GAIT_SEG_SHANK2);
    assert_int_equal(gait_segment_index("tibia"), GAIT_ENOTFOUND);
    assert_int_equal(gait_segment_index(NULL), GAIT_ENOTFOUND);
    assert_string_equal(gait_joint_name(GAIT_JOINT_ANKLE1), "ankle1");
    assert_string_equal(gait_model_point_name(GAIT_PT_SEG_COM0 + 3), "com_shank1");
    gait_model_data_free(d);
    gait_model_data_free(d2);
    gait_model_free(m);
    gait_model_free(m2);
}

/* ------------------------------------------------------------- allocation */

static void test_no_allocation(void **state)
{
    (void)state;
    if (!alloc_count_available()) {
        printf("SKIP part: allocation counting unavailable (AddressSanitizer owns malloc)\n");
        skip();
    }
    for (int vi = 0; vi < 3; vi++)
        for (int ci = 0; ci < 2; ci++) {
            gait_model *m;
            gait_model_data *d;
            assert_int_equal(mt_make(variants[vi], contacts[ci], GAIT_BSP_DELEVA_MALE, &m, &d), 0);
            unsigned long long rng = 8;
            double z[NQ], zd[NQ], zdd[NQ], out[NQ * NQ], A[2 * NQ * NQ], Bu[NQ * NU], T, V;
            double pts[GAIT_PT_COUNT][2], J[2 * NQ], c[2], v[2];
            gait_model_force f[2];
            mt_random_state(&rng, m, 0.3, 1.0, z, zd);
            size_t nf = make_forces(&rng, m, d, z, f);
            gait_model_id id;
            gait_error err;
            alloc_count_arm();
            int rc = 0;
            rc |= gait_model_mass_matrix(m, d, z, out, NULL);
            rc |= gait_model_bias(m, d, z, zd, out, NULL);
            rc |= gait_model_coriolis(m, d, z, zd, out, NULL);
            rc |= gait_model_gravity(m, d, z, out, NULL);
            rc |= gait_model_external(m, d, z, f, nf, out, NULL);
            rc |= gait_model_forward(m, d, z, zd, NULL, f, nf, zdd, NULL);
            rc |= gait_model_inverse(m, d, z, zd, zdd, f, nf, &id, NULL);
            rc |= gait_model_linearize(m, d, z, zd, NULL, f, nf, A, Bu, zdd, NULL);
            rc |= gait_model_energy(m, d, z, zd, &T, &V, NULL);
            rc |= gait_model_points(m, d, z, pts, NULL);
            rc |= gait_model_point_jacobian(m, d, z, f[1].segment, f[1].point, J, NULL);
            rc |= gait_model_com(m, d, z, zd, c, v, NULL);
            rc |= gait_model_point_acc(m, d, z, zd, zdd, f[1].segment, f[1].point, c, NULL);
            double lam[2];
            rc |= gait_model_impact(m, d, z, zd, &f[1].segment, (const double(*)[2])f[1].point, 1,
                                    zdd, lam, NULL);
            gait_model_contact_point cp = { f[1].segment, { 0.01, 0.0 }, { 0.0, 0.0 } };
            rc |= gait_model_forward_contact(m, d, z, zd, NULL, &cp, 1, 10.0, zdd, lam, NULL);
            z[0] = NAN; /* the error path too */
            (void)gait_model_forward(m, d, z, zd, NULL, NULL, 0, zdd, &err);
            long n = alloc_count_disarm();
            assert_int_equal(rc, 0);
            assert_int_equal(n, 0);
            gait_model_data_free(d);
            gait_model_free(m);
        }
}

/* --------------------------------------------------------------- impact */

/* Angular momentum about q: sum m_i (r_i - q) x v_i + I_i omega_i, from the
 * segment COMs (their velocities through the point Jacobian) and the
 * spec's masses and inertias: an independent sum, not the mass matrix. */
static double ang_momentum(const gait_model *m, gait_model_data *d, const double *z,
                           const double *zd, const double q[2])
{
    const gait_model_spec *sp = gait_model_get_spec(m);
    double pts[GAIT_PT_COUNT][2], J[2 * NQ];
    size_t nq = gait_model_nq(m), nseg = gait_model_nseg(m);
    assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
    double H = 0;
    for (size_t i = 0; i < nseg; i++) {
        const double *c = pts[GAIT_PT_SEG_COM0 + i];
        assert_int_equal(gait_model_point_jacobian(m, d, z, (int)i, c, J, NULL), 0);
        double vx = 0, vy = 0;
        for (size_t k = 0; k < nq; k++) {
            vx += J[k] * zd[k];
            vy += J[nq + k] * zd[k];
        }
        H += sp->seg[i].mass * ((c[0] - q[0]) * vy - (c[1] - q[1]) * vx) +
             sp->seg[i].inertia * zd[i];
    }
    return H;
}

static void point_vel(const gait_model *m, gait_model_data *d, const double *z, const double *zd,
                      int seg, const double p[2], double v[2])
{
    double J[2 * NQ];
    size_t nq = gait_model_nq(m);
    assert_int_equal(gait_model_point_jacobian(m, d, z, seg, p, J, NULL), 0);
    v[0] = v[1] = 0;
    for (size_t k = 0; k < nq; k++) {
        v[0] += J[k] * zd[k];
        v[1] += J[nq + k] * zd[k];
    }
}

static void test_impact(void **state)
{
    (void)state;
    double worst_v = 0, worst_h = 0, worst_p = 0, worst_idem = 0;
    for (int vi = 0; vi < 3; vi++) {
        gait_model *m;
        gait_model_data *d;
        assert_int_equal(mt_make(variants[vi], GAIT_CONTACT_FLOATING, GAIT_BSP_DELEVA_MALE, &m, &d),
                         0);
        size_t nq = gait_model_nq(m);
        double M = gait_model_total_mass(m);
        /* the new contact: the swing heel (7, 9 links) or ankle (5) */
        int heel = gait_model_nseg(m) >= 7;
        int seg2 = heel ? GAIT_SEG_FOOT2 : GAIT_SEG_SHANK2;
        int pt2 = heel ? GAIT_PT_HEEL2 : GAIT_PT_ANKLE2;
        int seg1 = heel ? GAIT_SEG_FOOT1 : GAIT_SEG_SHANK1;
        int pt1 = heel ? GAIT_PT_TOE1 : GAIT_PT_ANKLE1;
        unsigned long long rng = 31 + (unsigned long long)vi;
        for (int trial = 0; trial < 200; trial++) {
            double z[NQ], zd[NQ], zp[NQ], zpp[NQ], lam[4], lam2[4];
            mt_random_state(&rng, m, 0.3, 1.5, z, zd);
            double pts[GAIT_PT_COUNT][2];
            assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
            const double(*p)[2] = (const double(*)[2])pts[pt2];
            int sg[2] = { seg2, seg1 };
            double pp[2][2] = { { pts[pt2][0], pts[pt2][1] }, { pts[pt1][0], pts[pt1][1] } };
            assert_int_equal(gait_model_impact(m, d, z, zd, sg, p, 1, zp, lam, NULL), 0);
            /* the contact sticks */
            double v[2], vm[2];
            point_vel(m, d, z, zd, seg2, pts[pt2], vm);
            point_vel(m, d, z, zp, seg2, pts[pt2], v);
            double scale = 1.0 + fabs(vm[0]) + fabs(vm[1]);
            worst_v = fmax(worst_v, (fabs(v[0]) + fabs(v[1])) / scale);
            /* angular momentum about the contact is conserved */
            double H0 = ang_momentum(m, d, z, zd, pts[pt2]), H1 = ang_momentum(m, d, z, zp, pts[pt2]);
            worst_h = fmax(worst_h, fabs(H1 - H0) / (1.0 + fabs(H0)));
            /* linear momentum changes by the ground impulse */
            double c[2], c0[2], c1[2];
            assert_int_equal(gait_model_com(m, d, z, zd, c, c0, NULL), 0);
            assert_int_equal(gait_model_com(m, d, z, zp, c, c1, NULL), 0);
            for (int k = 0; k < 2; k++)
                worst_p = fmax(worst_p, fabs(M * (c1[k] - c0[k]) - lam[k]) / (1.0 + fabs(lam[k])));
            /* a plastic impact loses kinetic energy */
            double T0, T1, V;
            assert_int_equal(gait_model_energy(m, d, z, zd, &T0, &V, NULL), 0);
            assert_int_equal(gait_model_energy(m, d, z, zp, &T1, &V, NULL), 0);
            assert_true(T1 <= T0 * (1 + 1e-12) + 1e-12);
            /* a second impact changes nothing */
            assert_int_equal(gait_model_impact(m, d, z, zp, sg, p, 1, zpp, lam2, NULL), 0);
            for (size_t k = 0; k < nq; k++)
                worst_idem = fmax(worst_idem, fabs(zpp[k] - zp[k]) / (1.0 + fabs(zp[k])));
            /* both feet: both stick */
            assert_int_equal(gait_model_impact(m, d, z, zd, sg, (const double(*)[2])pp, 2, zpp, lam2,
                                               NULL), 0);
            point_vel(m, d, z, zpp, seg2, pp[0], v);
            worst_v = fmax(worst_v, (fabs(v[0]) + fabs(v[1])) / scale);
            point_vel(m, d, z, zpp, seg1, pp[1], v);
            worst_v = fmax(worst_v, (fabs(v[0]) + fabs(v[1])) / scale);
        }
        /* bad input: outputs untouched */
        double z[NQ], zd[NQ], out[NQ], lam[4];
        mt_random_state(&rng, m, 0.3, 1.0, z, zd);
        double pts[GAIT_PT_COUNT][2];
        assert_int_equal(gait_model_points(m, d, z, pts, NULL), 0);
        int sg[2] = { seg2, seg2 };
        double pp[2][2] = { { pts[pt2][0], pts[pt2][1] }, { pts[pt2][0], pts[pt2][1] } };
        for (size_t k = 0; k < nq; k++)
            out[k] = 42.0;
        gait_error err;
        assert_int_equal(gait_model_impact(m, d, z, zd, sg, (const double(*)[2])pp, 0, out, lam, &err),
                         GAIT_EINVAL);
        assert_int_equal(gait_model_impact(m, d, z, zd, sg, (const double(*)[2])pp, 2, out, lam, &err),
                         GAIT_ESINGULAR);
        zd[1] = NAN;
        assert_int_equal(gait_model_impact(m, d, z, zd, sg, (const double(*)[2])pp, 1, out, lam, &err),
                         GAIT_ENONFINITE);
        for (size_t k = 0; k < nq; k++)
            assert_true(out[k] == 42.0);
        gait_model_data_free(d);
        gait_model_free(m);
    }
    printf("impact: contact velocity %.2g, angular momentum %.2g, linear momentum %.2g, "
           "idempotence %.2g (relative)\n", worst_v, worst_h, worst_p, worst_idem);
    assert_true(worst_v < 1e-10);
    assert_true(worst_h < 1e-10);
    assert_true(worst_p < 1e-10);
    assert_true(worst_idem < 1e-10);
}

/* Double support, a closed chain: both feet held. The constraint
 * acceleration holds, the held forces reproduce the inputs through the
 * (MuJoCo-checked) inverse dynamics, and an unactuated RK4 simulation
 * conserves energy (the contact forces do no work) while the feet stay put. */
static void rk4_contact(const gait_model *m, gait_model_data *d, const gait_model_contact_point *c,
                        double w, double h, double *z, double *zd)
{
    size_t nq = gait_model_nq(m);
    double k1[2][NQ], k2[2][NQ], k3[2][NQ], k4[2][NQ], zt[NQ], vt[NQ];
    assert_int_equal(gait_model_forward_contact(m, d, z, zd, NULL, c, 2, w, k1[1], NULL, NULL), 0);
    memcpy(k1[0], zd, nq * sizeof *zd);
    for (size_t i = 0; i < nq; i++) {
        zt[i] = z[i] + 0.5 * h * k1[0][i];
        vt[i] = zd[i] + 0.5 * h * k1[1][i];
    }
    assert_int_equal(gait_model_forward_contact(m, d, zt, vt, NULL, c, 2, w, k2[1], NULL, NULL), 0);
    memcpy(k2[0], vt, nq * sizeof *vt);
    for (size_t i = 0; i < nq; i++) {
        zt[i] = z[i] + 0.5 * h * k2[0][i];
        vt[i] = zd[i] + 0.5 * h * k2[1][i];
    }
    assert_int_equal(gait_model_forward_contact(m, d, zt, vt, NULL, c, 2, w, k3[1], NULL, NULL), 0);
    memcpy(k3[0], vt, nq * sizeof *vt);
    for (size_t i = 0; i < nq; i++) {
        zt[i] = z[i] + h * k3[0][i];
        vt[i] = zd[i] + h * k3[1][i];
    }
    assert_int_equal(gait_model_forward_contact(m, d, zt, vt, NULL, c, 2, w, k4[1], NULL, NULL), 0);
    memcpy(k4[0], vt, nq * sizeof *vt);
    for (size_t i = 0; i < nq; i++) {
        z[i] += h / 6 * (k1[0][i] + 2 * k2[0][i] + 2 * k3[0][i] + k4[0][i]);
        zd[i] += h / 6 * (k1[1][i] + 2 * k2[1][i] + 2 * k3[1][i] + k4[1][i]);
    }
}

static void test_double_support(void **state)
{
    (void)state;
    double worst_acc = 0, worst_id = 0, worst_e = 0, worst_drift0 = 0, worst_drift = 0;
    for (int vi = 1; vi < 3; vi++) { /* 7 and 9 links: feet */
        gait_model *m;
        gait_model_data *d;
        assert_int_equal(mt_make(variants[vi], GAIT_CONTACT_FLOATING, GAIT_BSP_DELEVA_MALE, &m, &d),
                         0);
        const gait_model_spec *sp = gait_model_get_spec(m);
        size_t nq = gait_model_nq(m), nu = gait_model_nu(m);
        unsigned long long rng = 77 + (unsigned long long)vi;
        for (int trial = 0; trial < 100; trial++) {
            double z[NQ], zd[NQ], zdd[NQ], lam[4], u[NU], Cm[NQ * NU], Cu[NQ];
            mt_random_state(&rng, m, 0.2, 1.0, z, zd);
            gait_model_contact_point c[2];
            for (int k = 0; k < 2; k++) {
                int seg = k ? GAIT_SEG_FOOT2 : GAIT_SEG_FOOT1;
                c[k].segment = seg;
                /* trailing foot on its forefoot, leading foot on its heel */
                c[k].local[0] = sp->seg[seg].heel[0] + (k ? 0.0 : 0.8) * sp->seg[seg].length;
                c[k].local[1] = sp->seg[seg].heel[1];
                assert_int_equal(gait_model_segment_point(m, d, z, seg, c[k].local, c[k].anchor,
                                                          NULL), 0);
            }
            for (size_t j = 0; j < nu; j++)
                u[j] = gait_test_rand(&rng, -40.0, 40.0);
            assert_int_equal(gait_model_forward_contact(m, d, z, zd, u, c, 2, 0.0, zdd, lam, NULL), 0);
            /* J z'' + J' z' = 0 at each foot */
            for (int k = 0; k < 2; k++) {
                double a[2];
                assert_int_equal(gait_model_point_acc(m, d, z, zd, zdd, c[k].segment, c[k].anchor,
                                                      a, NULL), 0);
                worst_acc = fmax(worst_acc, fmax(fabs(a[0]), fabs(a[1])));
            }
            /* the held forces as external forces: inverse dynamics gives C u */
            gait_model_force f[2];
            for (int k = 0; k < 2; k++) {
                f[k].segment = c[k].segment;
                f[k].point[0] = c[k].anchor[0];
                f[k].point[1] = c[k].anchor[1];
                f[k].force[0] = lam[2 * k];
                f[k].force[1] = lam[2 * k + 1];
                f[k].moment = 0;
            }
            gait_model_id id;
            assert_int_equal(gait_model_inverse(m, d, z, zd, zdd, f, 2, &id, NULL), 0);
            gait_model_input_map(m, Cm);
            for (size_t i = 0; i < nq; i++) {
                Cu[i] = 0;
                for (size_t j = 0; j < nu; j++)
                    Cu[i] += Cm[i * nu + j] * u[j];
                worst_id = fmax(worst_id, fabs(id.Q[i] - Cu[i]) / (1.0 + fabs(Cu[i])));
            }
        }
        /* unactuated closed chain, 0.3 s RK4 at 1 kHz from a consistent state */
        unsigned long long rng0 = rng;
        double drift_h[2] = { 0, 0 };
        for (int run = 0; run < 3; run++) {
            /* 0: exact constraint (w = 0) at 1 kHz, 1: Baumgarte w = 20, 2: w = 0 at 2 kHz
             * (the same start: the drift must fall as the method's order) */
            double w = run == 1 ? 20.0 : 0.0, z[NQ], zd[NQ], zp[NQ], T0, V0, T1, V1;
            rng = rng0;
            mt_random_state(&rng, m, 0.15, 0.5, z, zd);
            gait_model_contact_point c[2];
            int sg[2];
            double pp[2][2];
            for (int k = 0; k < 2; k++) {
                int seg = k ? GAIT_SEG_FOOT2 : GAIT_SEG_FOOT1;
                c[k].segment = sg[k] = seg;
                c[k].local[0] = sp->seg[seg].heel[0] + (k ? 0.0 : 0.8) * sp->seg[seg].length;
                c[k].local[1] = sp->seg[seg].heel[1];
                assert_int_equal(gait_model_segment_point(m, d, z, seg, c[k].local, c[k].anchor,
                                                          NULL), 0);
                pp[k][0] = c[k].anchor[0];
                pp[k][1] = c[k].anchor[1];
            }
            /* velocities consistent with both feet held: the impact map */
            assert_int_equal(gait_model_impact(m, d, z, zd, sg, (const double(*)[2])pp, 2, zp, NULL,
                                               NULL), 0);
            memcpy(zd, zp, nq * sizeof *zd);
            assert_int_equal(gait_model_energy(m, d, z, zd, &T0, &V0, NULL), 0);
            double drift = 0;
            int nstep = run == 2 ? 600 : 300;
            for (int step = 0; step < nstep; step++) {
                rk4_contact(m, d, c, w, 0.3 / nstep, z, zd);
                for (int k = 0; k < 2; k++) {
                    double p[2];
                    assert_int_equal(gait_model_segment_point(m, d, z, c[k].segment, c[k].local, p,
                                                              NULL), 0);
                    drift = fmax(drift, hypot(p[0] - c[k].anchor[0], p[1] - c[k].anchor[1]));
                }
            }
            assert_int_equal(gait_model_energy(m, d, z, zd, &T1, &V1, NULL), 0);
            if (run == 1) {
                worst_drift = fmax(worst_drift, drift);
            } else {
                drift_h[run / 2] = drift;
                if (run == 0) {
                    worst_drift0 = fmax(worst_drift0, drift);
                    worst_e = fmax(worst_e, fabs((T1 + V1) - (T0 + V0)) / (T0 + fabs(V0)));
                }
            }
        }
        /* RK4: halving the step divides the drift by about 16 */
        printf("double support, %s: feet drift %.2g m at 1 kHz, %.2g m at 2 kHz\n",
               vi == 1 ? "7 links" : "9 links", drift_h[0], drift_h[1]);
        assert_true(drift_h[0] > 8.0 * drift_h[1]);
        gait_model_data_free(d);
        gait_model_free(m);
    }
    printf("double support: constraint acc %.2g m/s^2, inverse vs inputs %.2g, energy drift %.2g "
           "(0.3 s), feet drift %.2g m (w = 0) / %.2g m (w = 20)\n",
           worst_acc, worst_id, worst_e, worst_drift0, worst_drift);
    assert_true(worst_acc < 1e-8);
    assert_true(worst_id < 1e-9);
    /* the unactuated chain collapses (fast joint motion by 0.3 s): RK4 at
     * 1 kHz keeps energy to about 1e-5, the feet to about 10 um */
    assert_true(worst_e < 2e-5);
    assert_true(worst_drift < 2e-5);
}

/* ------------------------------------------------- tables vs shared data */

/* Find `name` (first column, exact after trimming) in a tab-separated
 * table; copy the numeric columns into v. Returns the number read. */
static int table_row(const char *path, const char *name, double *v, int maxv)
{
    FILE *fp = fopen(path, "r");
    if (!fp)
        return -1;
    char line[1024];
    int got = -1;
    while (fgets(line, sizeof line, fp)) {
        char *tab = strchr(line, '\t');
        if (!tab)
            continue;
        *tab = '\0';
        size_t l = strlen(line);
        while (l > 0 && line[l - 1] == ' ')
            line[--l] = '\0';
        if (strcmp(line, name) != 0)
            continue;
        got = 0;
        char *p = tab + 1;
        while (*p && got < maxv) {
            char *end;
            double x = strtod(p, &end);
            if (end == p) { /* skip a non-numeric field (endpoint names) */
                char *t = strchr(p, '\t');
                if (!t)
                    break;
                p = t + 1;
                continue;
            }
            v[got++] = x;
            p = end;
            while (*p == '\t' || *p == ' ')
                p++;
        }
        break;
    }
    fclose(fp);
    return got;
}

static void check_long(const gait_segment_params *p, double M, double mass, double com, double rg)
{
    assert_true(fabs(p->mass / M - mass) < 1e-9);
    assert_true(fabs(p->com[0] / p->length - com) < 1e-9);
    assert_true(fabs(sqrt(p->inertia / p->mass) / p->length - rg) < 1e-9);
}

static void test_tables_against_data(void **state)
{
    (void)state;
    char path[1024];
    if (!gait_test_data_path(path, sizeof path, "bmc/BSP_DempsterWinter.txt")) {
        printf("SKIP: GAIT_DATA not set; body-segment tables not checked against the files\n");
        skip();
    }
    const double H = 1.80, M = 80.0;
    gait_model_spec sp;
    double v[16];
    /* Dempster/Winter: columns Mass, CM prox, CM dist, Rg CM, ... */
    assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_PINNED,
                                             GAIT_BSP_DEMPSTER_WINTER, H, M, NULL), 0);
    assert_true(table_row(path, "Thigh", v, 16) >= 4);
    check_long(&sp.seg[GAIT_SEG_THIGH1], M, v[0], v[1], v[3]);
    assert_true(table_row(path, "Leg", v, 16) >= 4);
    check_long(&sp.seg[GAIT_SEG_SHANK2], M, v[0], v[1], v[3]);
    assert_true(table_row(path, "HAT", v, 16) >= 4);
    check_long(&sp.seg[GAIT_SEG_TRUNK], M, v[0], v[1], v[3]);
    assert_true(table_row(path, "Foot", v, 16) >= 4);
    assert_true(fabs(sp.seg[GAIT_SEG_FOOT1].mass / M - v[0]) < 1e-9);
    double total = 0.0;
    for (int s = 0; s < 7; s++)
        total += sp.seg[s].mass;
    printf("Dempster/Winter 7-link total mass fraction %.4f\n", total / M);
    assert_true(fabs(total / M - 1.0) < 0.01);

    /* de Leva, male and female: columns Mass, CM Long, Rg Sag, Rg Trans, Rg Long. */
    for (int sex = 0; sex < 2; sex++) {
        const char *file = sex == 0 ? "bmc/BSPmale_ZdeLeva.txt" : "bmc/BSPfemale_ZdeLeva.txt";
        assert_non_null(gait_test_data_path(path, sizeof path, file));
        assert_int_equal(gait_model_spec_default(&sp, GAIT_MODEL_7LINK, GAIT_CONTACT_FLOATING,
                                                 sex == 0 ? GAIT_BSP_DELEVA_MALE
                                                          : GAIT_BSP_DELEVA_FEMALE,
                                                 H, M, NULL), 0);
        assert_true(table_row(path, "Thigh", v, 16) >= 5);
        check_long(&sp.seg[GAIT_SEG_THIGH2], M, v[0], v[1], v[3]);
        assert_true(table_row(path, "Shank", v, 16) >= 5);
        check_long(&sp.seg[GAIT_SEG_SHANK1], M, v[0], v[1], v[3]);
        assert_true(table_row(path, "Foot", v, 16) >= 5);
        const gait_segment_params *f = &sp.seg[GAIT_SEG_FOOT1];
        assert_true(fabs(f->mass / M - v[0]) < 1e-9);
        assert_true(fabs((f->com[0] - f->heel[0]) / f->length - v[1]) < 1e-9);
        assert_true(fabs(sqrt(f->inertia / f->mass) / f->length - v[3]) < 1e-9);
        /* HAT mass = head + trunk + 2 (upper arm + forearm + hand). */
        double hat = 0.0;
        const char *parts[4] = {"Head 2", "Trunk 2", "Upper arm", "Forearm"};
        for (int k = 0; k < 4; k++) {
            assert_true(table_row(path, parts[k], v, 16) >= 1);
            hat += (k < 2 ? 1.0 : 2.0) * v[0];
        }
        assert_true(table_row(path, "Hand", v, 16) >= 1);
        hat += 2.0 * v[0];
        assert_true(fabs(sp.seg[GAIT_SEG_TRUNK].mass / M - hat) < 1e-9);
        total = 0.0;
        for (int s = 0; s < 7; s++)
            total += sp.seg[s].mass;
        printf("de Leva %s 7-link total mass fraction %.4f, HAT COM %.3f of its length, "
               "hip height at z = 0: %.3f H\n",
               sex == 0 ? "male" : "female", total / M,
               sp.seg[0].com[0] / sp.seg[0].length,
               (sp.seg[1].length + sp.seg[3].length - sp.seg[5].heel[1]) / H);
        assert_true(fabs(total / M - 1.0) < 0.01);
    }
}

/* The hand-written sin/cos of the model against libm's sin and cos, over
 * the quadrants of body angles, small arguments, multiples of pi/2 and
 * beyond the kernel's range (libm's path): half an ulp of 1 apart at most
 * (1.11e-16 measured, on 4e6 arguments up to 1e5). */
static void test_sincos(void **state)
{
    (void)state;
    uint64_t seed = 7;
    double worst = 0.0;
    for (int i = 0; i < 200000; i++) {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        double u = (double)(seed >> 11) / 9007199254740992.0 * 2.0 - 1.0;
        static const double scale[6] = { 1e-6, 0.8, 4.0, 20.0, 1e4, 1e6 };
        double x = u * scale[i % 6];
        if (i % 97 == 0)
            x = (double)(i % 13 - 6) * 1.5707963267948966; /* the quadrant edges */
        double s, c;
        gm_sincos(x, &s, &c);
        worst = fmax(worst, fmax(fabs(s - sin(x)), fabs(c - cos(x))));
    }
    printf("gm_sincos vs libm: max abs difference %.3g\n", worst);
    assert_true(worst <= 2.3e-16);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_sincos),
        cmocka_unit_test(test_jacobian_and_points),
        cmocka_unit_test(test_free_fall_and_statics),
        cmocka_unit_test(test_inverse_of_forward),
        cmocka_unit_test(test_pinned_without_ground_torque),
        cmocka_unit_test(test_linearisation),
        cmocka_unit_test(test_energy_conservation),
        cmocka_unit_test(test_impact),
        cmocka_unit_test(test_double_support),
        cmocka_unit_test(test_no_allocation),
        cmocka_unit_test(test_tables_against_data),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
