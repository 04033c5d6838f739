/* Integration: while other processes keep both CPUs busy, every stride still
 * gets its final result in time. The model fit (refine.c) runs at SCHED_IDLE
 * and only while the CPU pressure is low (refine_max_cpu_pressure 0.1, the
 * default), so under load each stride must go out final, unrefined, instead
 * of waiting for the load to pass:
 * - load from the start (two busy threads of this process, the refiner
 *   settled on a quiet machine before): no fit starts, and each stride is
 *   shed by gaitd's main loop refine_max_delay_ms (300 ms) after its
 *   kinematic result;
 * - load that arrives while fits run: the fit in progress is abandoned by
 *   the refine thread, which does not wait for the SCHED_IDLE fit thread to
 *   get the CPU again (measured: 6 fits started, 3 refined before the load,
 *   3 abandoned when it came; under ASan the replay alone is load enough
 *   that few fits start). */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

#define N_STREAMS 3
#define MAX_STRIDES 64

static atomic_int spin_stop;

/* a busy thread, after a delay (seconds, in arg) */
static void *spin(void *arg)
{
    it_sleep(*(const double *)arg);
    volatile unsigned long x = 0;
    while (!atomic_load_explicit(&spin_stop, memory_order_relaxed))
        x++;
    return NULL;
}

/* per stream and stride: revision 0 (published_ns, final?) and the final
 * revision's publication */
typedef struct late {
    const char *prefix;
    int64_t rev0_ns[N_STREAMS][MAX_STRIDES], final_ns[N_STREAMS][MAX_STRIDES];
    int pending[N_STREAMS][MAX_STRIDES];
    int n_rev0, n_pending, n_refined, missing;
    int n_kinetics; /* results with kinetics: none, gaitd runs with --kinetics false */
    double worst_s;
} late;

static void on_result(const gait_v1_IdentifyResult *buf, void *arg)
{
    late *o = arg;
    size_t np = strlen(o->prefix);
    int k;
    if (strncmp(buf->stream_id, o->prefix, np) || sscanf(buf->stream_id + np, "%d", &k) != 1 ||
        k < 0 || k >= N_STREAMS || buf->stride_index >= MAX_STRIDES)
        return;
    unsigned si = buf->stride_index;
    o->n_kinetics += isfinite(buf->kinetics.j2_ankle[0]) || isfinite(buf->kinetics.j2_ankle[1]) ||
                     buf->kinetics.measured != 0.0f;
    if (buf->revision == 0) {
        o->n_rev0++;
        o->rev0_ns[k][si] = buf->published_ns;
        if (!buf->final) {
            o->pending[k][si] = 1;
            o->n_pending++;
        }
    } else if (buf->final) {
        o->final_ns[k][si] = buf->published_ns;
        o->n_refined += buf->refined;
        if (o->pending[k][si] && o->rev0_ns[k][si]) {
            double dt = 1e-9 * (double)(buf->published_ns - o->rev0_ns[k][si]);
            if (dt > o->worst_s)
                o->worst_s = dt;
        }
    }
}

static pthread_t spinners[2];
static double load_after;

static void load_start(double after_s)
{
    atomic_store(&spin_stop, 0);
    load_after = after_s;
    for (int i = 0; i < 2; i++)
        if (pthread_create(&spinners[i], NULL, spin, &load_after) != 0)
            it_fail("spin thread");
}

static void load_stop(void)
{
    atomic_store(&spin_stop, 1);
    for (int i = 0; i < 2; i++)
        pthread_join(spinners[i], NULL);
}

/* Replay the walks as streams prefix0.. with two busy threads from
 * load_after_s into the replay until its results are in (and on, with
 * keep_load, until load_stop). */
static void phase(const it_env *e, dds_entity_t rd, char (*paths)[2][IT_PATH_MAX], late *o,
                  const char *prefix, double load_after_s, int keep_load, const char *what)
{
    o->prefix = prefix;
    load_start(load_after_s);
    pid_t rp = it_replay_spawn(e, paths, N_STREAMS, prefix, "2");
    it_take_results(rd, rp, 90, 3.0, 3.0, on_result, NULL, o);
    if (!keep_load)
        load_stop();
    for (int k = 0; k < N_STREAMS; k++)
        for (int si = 0; si < MAX_STRIDES; si++)
            o->missing += o->pending[k][si] && !o->final_ns[k][si];
    it_log("%s: %d kinematic results, %d waiting for a fit, %d of them without a final "
           "result, %d refined; the final result at most %.2f s after the kinematic one",
           what, o->n_rev0, o->n_pending, o->missing, o->n_refined, o->worst_s);
}

static void check(const late *o, const char *what)
{
    if (o->n_rev0 == 0)
        it_fail("%s: no kinematic result", what);
    if (o->missing)
        it_fail("%s: %d strides never got their final result", what, o->missing);
    if (o->n_kinetics)
        it_fail("%s: %d results with kinetics though gaitd runs with --kinetics false", what,
                o->n_kinetics);
    /* 0.3 s, the main loop's 100 ms tick, and the load's scheduling delays
     * (generous: the sanitizers run this too) */
    if (o->worst_s > 5.0)
        it_fail("%s: a final result came %.2f s after its kinematic one "
                "(refine_max_delay_ms 300)", what, o->worst_s);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "refine_late", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "refine");
    static char paths[N_STREAMS][2][IT_PATH_MAX];
    it_synth_population(dir, N_STREAMS, 10.0, paths);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    /* the kinetics off (config kinetics = false): a worker's stride costs
     * less under the load, and every result says NaN */
    const char *extra[] = { "--refine_max_cpu_pressure", "0.1", "--refine_max_delay_ms", "300",
                            "--kinetics", "false", NULL };
    it_daemon d;
    char ids[N_STREAMS][64];
    dds_entity_t rd = it_gaitd_with_population(&d, &e, &ctx, state, extra, paths, N_STREAMS,
                                               "late%02d", ids);

    /* the refiner settles on a quiet machine first (its CPU probe passes and
     * it waits for a stride), so that the strides arrive with the load:
     * a fit started then, at SCHED_IDLE, got no CPU to see its cancel, and
     * its stride's final result waited seconds for it */
    it_sleep(1.0);
    static late a, b;
    phase(&e, rd, paths, &a, "late-", 0.0, 0, "load from the start");
    it_sleep(1.0);
    phase(&e, rd, paths, &b, "mid-", 2.0, 1, "load after 2 s");

    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, 0, 5) == 0) {
        it_print_status(&st);
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    }
    /* gaitd stops under the load: a fit thread starved of the CPU (an
     * abandoned fit may still wait for it) does not hold the shutdown */
    double t0 = it_now();
    it_gaitd_stop_clean(&d, 10);
    double stop_s = it_now() - t0;
    load_stop();
    it_log("gaitd stopped under load in %.2f s", stop_s);
    gc_close(&ctx);
    check(&a, "load from the start");
    check(&b, "load after 2 s");
    it_log("ok");
    return 0;
}
