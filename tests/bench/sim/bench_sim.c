/* Benchmarks of sim: one MPC step (7 links: 14 states, 6 joint torques,
 * N = 20) on the model linearised along a ballistic step, median and p99
 * in microseconds, side by side with a naive dense condensed QP solve of the
 * same problem (condensing + Cholesky, tests/unit/sim/dense_qp.c), and one
 * whole simulated step (MPC at 100 Hz + RK4 plant at 1 kHz) in ms.
 * One JSON object per line. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dense_qp.h"
#include "gait/model.h"
#include "gait/mpc.h"
#include "gait/sim.h"
#include "testutil.h"

static const double Z0[7] = { -0.05, 0.30, -0.25, 0.18, -0.85, 0.0, -0.6 };
static const double ZT[7] = { -0.05, -0.28, 0.38, -0.35, 0.22, 0.15, 0.2 };

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double pct(double *v, size_t n, double p)
{
    qsort(v, n, sizeof *v, cmpd);
    size_t i = (size_t)floor(p * (double)(n - 1) + 0.5);
    return v[i];
}

#define NXB 14
#define NUB 6
#define NB 20
#define NGRID 60

int main(void)
{
    gait_sim_body body = { 70.0, 0.50, 0.42, 0.42, 0.25, { 0.05, 0.07 } };
    gait_model *m = NULL;
    gait_error e;
    if (gait_sim_model_create(&m, 7, &body, 0.5, 0, &e)) { /* 6 joint torques, no ground torque */
        fprintf(stderr, "bench: %s\n", e.msg);
        return 1;
    }
    gait_model_data *d = NULL;
    gait_model_data_create(m, &d, NULL);
    gait_sim_reference *r = NULL;
    gait_ballistic_status bs;
    if (gait_sim_reference_ballistic(&r, m, GAIT_SIM_FEET_FOLLOW, Z0, ZT, 0.4, &bs, &e) || bs) {
        fprintf(stderr, "bench: reference failed\n");
        return 1;
    }
    /* the prediction model along the reference, 100 Hz, RK4-consistent
     * over 10 plant steps of 1 ms */
    static double Ad[NGRID][NXB * NXB], Bd[NGRID][NXB * NUB], cd[NGRID][NXB];
    for (int k = 0; k < NGRID; k++) {
        double z[7], zd[7], zdd[7], A[7 * 14], Bu[7 * 6], zddm[7], u[6] = { 0 };
        gait_sim_reference_eval(r, 0.01 * k, z, zd, zdd);
        gait_model_linearize(m, d, z, zd, u, NULL, 0, A, Bu, zddm, NULL);
        double Ac[NXB * NXB] = { 0 }, Bc[NXB * NUB] = { 0 }, c[NXB] = { 0 };
        for (int i = 0; i < 7; i++) {
            Ac[i * NXB + 7 + i] = 1;
            for (int j = 0; j < NXB; j++)
                Ac[(7 + i) * NXB + j] = A[i * NXB + j];
            for (int j = 0; j < NUB; j++)
                Bc[(7 + i) * NUB + j] = Bu[i * NUB + j];
            c[7 + i] = zddm[i] - zdd[i];
        }
        gait_sim_discretise(NXB, NUB, Ac, Bc, c, 1e-3, 10, Ad[k], Bd[k], cd[k]);
    }
    double Q[NXB * NXB] = { 0 }, R[NUB * NUB] = { 0 }, QN[NXB * NXB] = { 0 }, S0[NUB * NXB] = { 0 };
    double zq[NXB] = { 0 }, zr[NUB] = { 0 };
    for (int i = 0; i < 7; i++) {
        Q[i * NXB + i] = 1e4;
        Q[(7 + i) * NXB + 7 + i] = 10;
    }
    for (int i = 0; i < NXB * NXB; i++)
        QN[i] = 10 * Q[i];
    for (int i = 0; i < NUB; i++)
        R[i * NUB + i] = 1e-4;
    gait_mpc *mpc = NULL;
    gait_mpc_settings set;
    gait_mpc_settings_default(&set);
    set.tol = 1e-6;
    gait_mpc_setup(&mpc, NXB, NUB, NB, 0, &set, NULL);
    for (int k = 0; k <= NB; k++)
        gait_mpc_update_cost(mpc, (size_t)k, k < NB ? Q : QN, NULL, R, NULL, NULL);

    enum { NS = 2000 };
    static double t_ric[NS], t_dense[NS], t_con[NS];
    double *H = malloc(sizeof(double) * NB * NUB * NB * NUB), *f = malloc(sizeof(double) * NB * NUB);
    double U[NB * NUB], maxdiff = 0;
    unsigned long long seed = 1;
    int iters_con = 0, fac_con = 0, fac_ric = 0;
    for (int it = 0; it < NS; it++) {
        int w0 = it % (NGRID - NB);
        for (int k = 0; k < NB; k++)
            gait_mpc_update_dynamics(mpc, (size_t)k, Ad[w0 + k], Bd[w0 + k], cd[w0 + k]);
        double x0[NXB];
        for (int i = 0; i < NXB; i++) {
            seed ^= seed << 13; seed ^= seed >> 7; seed ^= seed << 17;
            x0[i] = ((double)(seed % 2001) / 1000.0 - 1.0) * (i < 7 ? 0.02 : 0.1);
        }
        /* unconstrained-active (limits far away): the common case */
        for (int k = 0; k < NB; k++)
            gait_mpc_update_bounds(mpc, (size_t)k, NULL, NULL);
        gait_mpc_info info;
        double t0 = (1e6 * gait_test_thread_cpu_s());
        gait_mpc_solve(mpc, x0, &info);
        t_ric[it] = (1e6 * gait_test_thread_cpu_s()) - t0;
        /* tight limits: the interior point runs */
        double lb[NUB], ub[NUB];
        for (int i = 0; i < NUB; i++) {
            lb[i] = -5.0;
            ub[i] = 5.0;
        }
        for (int k = 0; k < NB; k++)
            gait_mpc_update_bounds(mpc, (size_t)k, lb, ub);
        t0 = (1e6 * gait_test_thread_cpu_s());
        gait_mpc_info ic;
        gait_mpc_solve(mpc, x0, &ic);
        t_con[it] = (1e6 * gait_test_thread_cpu_s()) - t0;
        iters_con += ic.iter;
        fac_con += ic.n_factor;
        fac_ric += info.n_factor;
        /* dense peer on the unconstrained problem */
        const double *A[NB], *B[NB], *b[NB], *Qp[NB + 1], *Sp[NB], *Rp[NB], *qp[NB + 1], *rp[NB];
        for (int k = 0; k <= NB; k++) {
            Qp[k] = k < NB ? Q : QN;
            qp[k] = zq;
            if (k == NB)
                break;
            A[k] = Ad[w0 + k]; B[k] = Bd[w0 + k]; b[k] = cd[w0 + k];
            Sp[k] = S0; Rp[k] = R; rp[k] = zr;
        }
        dense_ocp o = { NXB, NUB, NB, A, B, b, Qp, Sp, Rp, qp, rp, NULL, NULL };
        for (int k = 0; k < NB; k++)
            gait_mpc_update_bounds(mpc, (size_t)k, NULL, NULL);
        gait_mpc_solve(mpc, x0, &info); /* for the comparison below */
        t0 = (1e6 * gait_test_thread_cpu_s());
        dense_condense(&o, x0, H, f);
        dense_solve_unconstrained(NB * NUB, H, f, U);
        t_dense[it] = (1e6 * gait_test_thread_cpu_s()) - t0;
        for (int k = 0; k < NB; k++)
            for (int i = 0; i < NUB; i++)
                maxdiff = fmax(maxdiff, fabs(U[k * NUB + i] - gait_mpc_u(mpc, (size_t)k)[i]) /
                                            (1 + fabs(U[k * NUB + i])));
    }
    double ric_med = pct(t_ric, NS, 0.5), ric_p99 = pct(t_ric, NS, 0.99);
    double den_med = pct(t_dense, NS, 0.5), den_p99 = pct(t_dense, NS, 0.99);
    double con_med = pct(t_con, NS, 0.5), con_p99 = pct(t_con, NS, 0.99);
    printf("{\"name\":\"mpc7_step_us_median\",\"value\":%.2f,\"unit\":\"us\",\"peer\":\"dense_condensed_qp\","
           "\"peer_value\":%.2f,\"ratio\":%.2f}\n", ric_med, den_med, den_med / ric_med);
    printf("{\"name\":\"mpc7_step_us_p99\",\"value\":%.2f,\"unit\":\"us\",\"peer\":\"dense_condensed_qp\","
           "\"peer_value\":%.2f,\"ratio\":%.2f}\n", ric_p99, den_p99, den_p99 / ric_p99);
    printf("{\"name\":\"mpc7_step_us_limits_active_median\",\"value\":%.2f,\"unit\":\"us\",\"iterations_mean\":%.1f,"
           "\"factorisations_mean\":%.2f}\n", con_med, (double)iters_con / NS, (double)fac_con / NS);
    printf("{\"name\":\"mpc7_factorisations_mean\",\"value\":%.2f,\"unit\":\"1\"}\n", (double)fac_ric / NS);
    printf("{\"name\":\"mpc7_step_us_limits_active_p99\",\"value\":%.2f,\"unit\":\"us\"}\n", con_p99);
    printf("{\"name\":\"mpc7_vs_dense_max_rel_diff\",\"value\":%.3g,\"unit\":\"1\"}\n", maxdiff);

    /* a whole simulated step: 7 links with the ground torque (the
     * configuration of `gait sim compare`), 0.4 s */
    gait_model *m7 = NULL;
    gait_sim_model_create(&m7, 7, &body, 0.5, 1, NULL);
    gait_sim_reference *r7 = NULL;
    gait_sim_reference_ballistic(&r7, m7, GAIT_SIM_FEET_FOLLOW, Z0, ZT, 0.4, &bs, NULL);
    gait_sim_options so;
    gait_sim_options_default(&so, m7);
    gait_sim *s = NULL;
    gait_sim_setup(&s, m7, &so, NULL);
    enum { NR = 30 };
    double t_run[NR];
    gait_sim_stats st;
    for (int i = 0; i < NR; i++) {
        double t0 = (1e6 * gait_test_thread_cpu_s());
        gait_sim_run(s, r7, 0.4, Z0, NULL, NULL, &st, NULL);
        t_run[i] = ((1e6 * gait_test_thread_cpu_s()) - t0) / 1000.0;
    }
    double run_med = pct(t_run, NR, 0.5);
    printf("{\"name\":\"sim7_step_ms_median\",\"value\":%.3f,\"unit\":\"ms\",\"step_s\":0.4,\"control_hz\":100,"
           "\"plant_hz\":1000,\"tracking_rms_deg\":%.4f,\"factorisations\":%zu,\"active_set_steps\":%zu}\n",
           run_med, st.tracking_rms_deg, st.n_mpc_factor, st.n_mpc_active_set);
    /* the same with a different reference every run (two steps taken in
     * turn): the simulator keeps the linearisation grid of a reference it
     * has just run, so this one pays for the whole grid each time (60
     * linearisations, feedforwards, discretisations), as `gait sim compare`
     * does on a recording's successive steps */
    static const double ZT2[7] = { -0.04, -0.27, 0.37, -0.34, 0.21, 0.14, 0.19 };
    gait_sim_reference *r7b = NULL;
    gait_sim_reference_ballistic(&r7b, m7, GAIT_SIM_FEET_FOLLOW, Z0, ZT2, 0.4, &bs, NULL);
    for (int i = 0; i < NR; i++) { /* r7 timed, after r7b each time */
        gait_sim_run(s, r7b, 0.4, Z0, NULL, NULL, &st, NULL);
        double t0 = (1e6 * gait_test_thread_cpu_s());
        gait_sim_run(s, r7, 0.4, Z0, NULL, NULL, &st, NULL);
        t_run[i] = ((1e6 * gait_test_thread_cpu_s()) - t0) / 1000.0;
    }
    printf("{\"name\":\"sim7_step_new_reference_ms_median\",\"value\":%.3f,\"unit\":\"ms\","
           "\"tracking_rms_deg\":%.4f}\n", pct(t_run, NR, 0.5), st.tracking_rms_deg);
    gait_sim_reference_free(r7b);
    gait_sim_cleanup(s);
    gait_sim_reference_free(r7);
    gait_sim_model_free(m7);
    free(H);
    free(f);
    gait_mpc_cleanup(mpc);
    gait_sim_reference_free(r);
    gait_model_data_free(d);
    gait_model_free(m);
    return 0;
}
