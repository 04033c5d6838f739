/* Benchmark of core/src/model: mass matrix, bias terms and forward dynamics
 * (plus inverse dynamics and the analytic linearisation) of the pinned 5-,
 * 7- and 9-link models in ns per call, side by side with
 * MuJoCo's mj_forward on the same chain (MJCF from tests/unit/model/mjchain)
 * in the same run. One JSON object per line:
 *   {"name":"model7_massmatrix_ns","value":..,"unit":"ns",
 *    "peer":"mujoco_mj_forward","peer_value":..,"ratio":..}
 * ratio = value / peer_value (below 1: faster than mj_forward). Without
 * MuJoCo, peer_value and ratio are null. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "gait/model.h"
#include "mjchain.h"
#include "model_testlib.h"
#include "testutil.h"

#ifdef GAIT_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#endif

#define NQ GAIT_MODEL_MAX_NQ
#define NSTATE 64

static volatile double sink;

/* Best of 5 repetitions of `iters` calls, ns per call. */
#define TIME_IT(result, iters, body)                                  \
    do {                                                              \
        double best_ = 1e300;                                         \
        for (int rep_ = 0; rep_ < 5; rep_++) {                        \
            double t0_ = (1e9 * gait_test_wall_s());                                    \
            for (long it_ = 0; it_ < (iters); it_++) {                \
                int k_ = (int)(it_ % NSTATE);                         \
                (void)k_;                                             \
                body;                                                 \
            }                                                         \
            double dt_ = ((1e9 * gait_test_wall_s()) - t0_) / (double)(iters);          \
            if (dt_ < best_)                                          \
                best_ = dt_;                                          \
        }                                                             \
        (result) = best_;                                             \
    } while (0)

static void emit(const char *name, double value, double peer)
{
    if (peer > 0.0)
        printf("{\"name\":\"%s\",\"value\":%.1f,\"unit\":\"ns\",\"peer\":\"mujoco_mj_forward\","
               "\"peer_value\":%.1f,\"ratio\":%.4f}\n",
               name, value, peer, value / peer);
    else
        printf("{\"name\":\"%s\",\"value\":%.1f,\"unit\":\"ns\",\"peer\":\"mujoco_mj_forward\","
               "\"peer_value\":null,\"ratio\":null}\n",
               name, value);
}

int main(void)
{
    static const gait_model_variant vs[3] = {GAIT_MODEL_5LINK, GAIT_MODEL_7LINK, GAIT_MODEL_9LINK};
    for (int vi = 0; vi < 3; vi++) {
        gait_model_spec sp;
        gait_model *m;
        gait_model_data *d;
        if (gait_model_spec_default(&sp, vs[vi], GAIT_CONTACT_PINNED, GAIT_BSP_DELEVA_MALE, 1.78,
                                    75.0, NULL) ||
            gait_model_create(&sp, &m, NULL) || gait_model_data_create(m, &d, NULL)) {
            fprintf(stderr, "bench_model: model creation failed\n");
            return 1;
        }
        size_t nq = gait_model_nq(m), nu = gait_model_nu(m);
        static double z[NSTATE][NQ], zd[NSTATE][NQ], u[NSTATE][GAIT_MODEL_MAX_NU];
        unsigned long long rng = 17;
        for (int k = 0; k < NSTATE; k++) {
            mt_random_state(&rng, m, 0.5, 2.0, z[k], zd[k]);
            for (size_t j = 0; j < nu; j++)
                u[k][j] = gait_test_rand(&rng, -50, 50);
        }
        double B[NQ * NQ], h[NQ], zdd[NQ];
        const long iters = 200000;
        double t_mm, t_bias, t_fwd, t_inv, t_lin, t_mj = 0.0;
        TIME_IT(t_mm, iters, { gait_model_mass_matrix(m, d, z[k_], B, NULL); sink = B[1]; });
        TIME_IT(t_bias, iters, { gait_model_bias(m, d, z[k_], zd[k_], h, NULL); sink = h[0]; });
        TIME_IT(t_fwd, iters, {
            gait_model_forward(m, d, z[k_], zd[k_], u[k_], NULL, 0, zdd, NULL);
            sink = zdd[0];
        });
        gait_model_id id;
        static double A[NQ * 2 * NQ], Bu[NQ * GAIT_MODEL_MAX_NU];
        TIME_IT(t_inv, iters, {
            gait_model_inverse(m, d, z[k_], zd[k_], zd[(k_ + 1) % NSTATE], NULL, 0, &id, NULL);
            sink = id.u[0];
        });
        TIME_IT(t_lin, iters / 10, {
            gait_model_linearize(m, d, z[k_], zd[k_], u[k_], NULL, 0, A, Bu, NULL, NULL);
            sink = A[0];
        });
#ifdef GAIT_HAVE_MUJOCO
        static char xml[65536];
        mjchain ch;
        char path[256], err[1000];
        if (mjchain_xml(&sp, xml, sizeof xml, &ch) == 0 &&
            mjchain_write_temp(xml, path, sizeof path) == 0) {
            mjModel *mm = mj_loadXML(path, NULL, err, sizeof err);
            unlink(path);
            if (mm) {
                mjData *md = mj_makeData(mm);
                static double q[NSTATE][NQ], qd[NSTATE][NQ];
                for (int k = 0; k < NSTATE; k++) {
                    mjchain_abs_to_rel_coords(&ch, z[k], q[k]);
                    mjchain_abs_to_rel_coords(&ch, zd[k], qd[k]);
                }
                TIME_IT(t_mj, iters / 4, {
                    memcpy(md->qpos, q[k_], sizeof(double) * nq);
                    memcpy(md->qvel, qd[k_], sizeof(double) * nq);
                    mj_forward(mm, md);
                    sink = md->qacc[0];
                });
                mj_deleteData(md);
                mj_deleteModel(mm);
            } else {
                fprintf(stderr, "bench_model: mj_loadXML: %s\n", err);
            }
        }
#endif
        char name[64];
        int nl = (int)vs[vi];
        snprintf(name, sizeof name, "model%d_massmatrix_ns", nl);
        emit(name, t_mm, t_mj);
        snprintf(name, sizeof name, "model%d_bias_ns", nl);
        emit(name, t_bias, t_mj);
        snprintf(name, sizeof name, "model%d_forward_ns", nl);
        emit(name, t_fwd, t_mj);
        snprintf(name, sizeof name, "model%d_inverse_ns", nl);
        emit(name, t_inv, t_mj);
        snprintf(name, sizeof name, "model%d_linearize_ns", nl);
        emit(name, t_lin, t_mj);
        gait_model_data_free(d);
        gait_model_free(m);
    }
    return 0;
}
