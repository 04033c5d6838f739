/* Integration: 20 replayed streams at once (`gait replay --streams 20`, one
 * participant, one writer per topic), every stream identified: each gets
 * IdentifyResults and its final decisions name the enrolled walker. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

#define N_STREAMS 20

typedef struct st20 {
    char (*ids)[64];
    int n_final[N_STREAMS], n_correct[N_STREAMS], n_any[N_STREAMS], n_rank1[N_STREAMS];
    int n_refined, n_refined_bad;
    char last_top[N_STREAMS][64];
    double lat_max, lat_sum;
    int lat_n;
} st20;

static void on_result(const gait_v1_IdentifyResult *buf, void *arg)
{
    st20 *o = arg;
    int k;
    if (sscanf(buf->stream_id, "it20-%d", &k) != 1 || k < 0 || k >= N_STREAMS)
        return;
    o->n_any[k]++;
    if (buf->revision == 0) {
        o->lat_sum += buf->latency_ms;
        o->lat_n++;
        if (buf->latency_ms > o->lat_max)
            o->lat_max = buf->latency_ms;
    }
    if (!buf->final)
        return;
    o->n_final[k]++;
    /* revision 1: the same stride after the 7-link model fit */
    if (buf->revision == 1 && buf->refined) {
        o->n_refined++;
        const gait_v1_ModelFit *m = &buf->fit;
        if (!(m->rms_deg >= 0 && m->rms_deg < 30))
            o->n_refined_bad++;
        /* what was fitted: the body mass (nominal 70 kg: the replay
         * declares none) is the trunk and both legs' segments; mass scales
         * and planned step times within the fit's bounds (gait/fit.h:
         * +-0.7 and exp(+-0.4) of the observed) */
        double legs = 2.0 * ((double)m->segment_mass_kg[1] + m->segment_mass_kg[2] + m->segment_mass_kg[3]);
        int ok = fabs(m->segment_mass_kg[0] + legs - 70.0) < 0.01;
        /* (a fit without a covariance, singular: sigmas NaN) */
        for (int l = 0; l < 3; l++)
            ok &= fabs(m->mass_scale_log[l]) <= 0.7 + 1e-5 &&
                  (m->mass_scale_log_sigma[l] >= 0 || (!m->converged && isnan(m->mass_scale_log_sigma[l])));
        for (int st = 0; st < 2; st++) {
            double q = (double)m->step_time_s[st] / m->step_time_obs_s[st];
            ok &= m->step_time_obs_s[st] > 0 && q >= exp(-0.4) - 1e-5 && q <= exp(0.4) + 1e-5;
        }
        ok &= m->track_effort_log10 >= 3 && m->track_effort_log10 <= 13 && m->rms_pos_cm >= 0;
        if (!ok) {
            it_log("stream %s stride %u: fitted body %g + 2 x (%g + %g + %g) kg, scales %g %g %g, "
                   "step times %g/%g %g/%g s, rho %g", buf->stream_id, buf->stride_index,
                   (double)m->segment_mass_kg[0], (double)m->segment_mass_kg[1], (double)m->segment_mass_kg[2],
                   (double)m->segment_mass_kg[3], (double)m->mass_scale_log[0], (double)m->mass_scale_log[1],
                   (double)m->mass_scale_log[2], (double)m->step_time_s[0], (double)m->step_time_obs_s[0],
                   (double)m->step_time_s[1], (double)m->step_time_obs_s[1], (double)m->track_effort_log10);
            o->n_refined_bad++;
        }
    } else if (buf->revision == 0 && !isnan(buf->fit.mass_scale_log[0])) {
        o->n_refined_bad++; /* nothing fitted yet: NaN */
    }
    if (!buf->candidates._length)
        return;
    int top = !strcmp(buf->candidates._buffer[0].subject_id, o->ids[k]);
    o->n_rank1[k] += top;
    if (!top)
        snprintf(o->last_top[k], sizeof o->last_top[k], "%s", buf->candidates._buffer[0].subject_id);
    if (buf->decision == gait_v1_DECISION_MATCH && top)
        o->n_correct[k]++;
    /* the threshold is in the unit of the scores (issue 8.5): a match
     * scores at least the threshold, an unknown less */
    double sc = buf->candidates._buffer[0].score, th = buf->threshold;
    if (buf->decision == gait_v1_DECISION_MATCH || buf->decision == gait_v1_DECISION_UNKNOWN) {
        if (!(th >= 0 && th <= 1))
            it_fail("stream %s stride %u: threshold %g is not a score", buf->stream_id,
                    buf->stride_index, th);
        if ((buf->decision == gait_v1_DECISION_MATCH && sc < th - 1e-5) ||
            (buf->decision == gait_v1_DECISION_UNKNOWN && sc > th + 1e-5))
            it_fail("stream %s stride %u: decision %d with score %g, threshold %g",
                    buf->stream_id, buf->stride_index, (int)buf->decision, sc, th);
    }
}

/* every stream has a final result */
static int all_final(void *arg)
{
    const st20 *o = arg;
    for (int k = 0; k < N_STREAMS; k++)
        if (!o->n_final[k])
            return 0;
    return 1;
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "streams20", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "streams");
    static char paths[N_STREAMS][2][IT_PATH_MAX];
    it_synth_population(dir, N_STREAMS, 10.0, paths);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    /* refinements on whatever the machine's load (a busy CI host sheds
     * them by design: refine_max_cpu_pressure) */
    const char *extra[] = { "--max_streams", "32", "--refine_max_cpu_pressure", "1", NULL };
    it_daemon d;
    /* gallery: run 1 of every walker, from its strides */
    char ids[N_STREAMS][64];
    dds_entity_t rd = it_gaitd_with_population(&d, &e, &ctx, state, extra, paths, N_STREAMS,
                                               "synth%02d", ids);

    /* 20 streams at once from one `gait replay` */
    pid_t rp = it_replay_spawn(&e, paths, N_STREAMS, "it20-", "2");

    static st20 o;
    o.ids = ids;
    it_take_results(rd, rp, 90, 15.0, 2.0, on_result, all_final, &o);
    int answered = 0, identified = 0, majority = 0, total_final = 0, total_correct = 0;
    int rank1_major = 0, total_rank1 = 0;
    for (int k = 0; k < N_STREAMS; k++) {
        fprintf(stderr, "  it20-%-3d %-8s results %2d final %2d rank-1 %2d match %2d%s%s\n", k,
                ids[k], o.n_any[k], o.n_final[k], o.n_rank1[k], o.n_correct[k],
                o.last_top[k][0] ? "  (also ranked first: " : "", o.last_top[k][0] ? o.last_top[k] : "");
        answered += o.n_final[k] > 0;
        identified += o.n_correct[k] > 0;
        majority += 2 * o.n_correct[k] > o.n_final[k];
        rank1_major += 2 * o.n_rank1[k] > o.n_final[k];
        total_final += o.n_final[k];
        total_correct += o.n_correct[k];
        total_rank1 += o.n_rank1[k];
    }
    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, 0, 5) == 0) {
        it_print_status(&st);
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    }
    printf("{\"name\":\"streams20\",\"streams\":%d,\"answered\":%d,\"rank1_majority\":%d,"
           "\"match_majority\":%d,\"match_any\":%d,\"stride_results\":%d,\"stride_rank1\":%d,"
           "\"stride_match\":%d,\"latency_ms_mean\":%.2f,\"latency_ms_max\":%.2f}\n",
           N_STREAMS, answered, rank1_major, majority, identified, total_final, total_rank1,
           total_correct, o.lat_n ? o.lat_sum / o.lat_n : 0.0, o.lat_max);
    it_gaitd_stop_clean(&d, 10);
    gc_close(&ctx);
    fprintf(stderr, "  refined results (model fit): %d, with an implausible residual: %d\n",
            o.n_refined, o.n_refined_bad);
    if (o.n_refined == 0)
        it_fail("no refined (model-fit) result was published");
    if (o.n_refined_bad)
        it_fail("%d refined results have a residual outside 0..30 deg", o.n_refined_bad);
    if (answered < N_STREAMS)
        it_fail("%d of %d streams got no final result", N_STREAMS - answered, N_STREAMS);
    /* Every stream is identified (answered with results naming candidates);
     * the right walker must come first on the majority of the strides of
     * every stream (the open-set decision at the matcher's threshold is
     * reported: match_majority). */
    if (rank1_major < N_STREAMS)
        it_fail("only %d of %d streams have the right walker first on most strides",
                rank1_major, N_STREAMS);
    return 0;
}
