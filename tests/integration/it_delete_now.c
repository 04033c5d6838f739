/* Integration: a deleted subject is no longer matched from the moment its
 * deletion is answered, not from the end of the retraining that follows
 * (seconds on a large gallery; it may fail). N synthetic walkers
 * enrolled; walker 1's second walk replayed as a live stream; once its
 * results name it, it is deleted (GalleryDelete): no IdentifyResult
 * published after the reply, nor the reply to an IdentifyRequest of its
 * strides, names it among the candidates, while the stream goes on being
 * answered and the others stay in the gallery. The model fits are off
 * (their revision 1 carries its revision 0's candidates, matched before).
 * gaitd runs with max_subjects N: a new subject beyond it is refused
 * (STATUS_LIMIT, counted request_limit, nothing stored) while an enrolled
 * one still enrolls; after the deletion a new one fits. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

#define N_WALKERS 24

typedef struct seen {
    const char *deleted;
    int64_t deleted_ns;    /* UTC, after the delete's reply came; 0 before */
    int named_before;      /* results naming the subject before the deletion */
    int after, named_after; /* results published after it, and those naming it */
    int64_t first_named_after_ns;
} seen;

static int names(const gait_v1_IdentifyResult *r, const char *id)
{
    for (uint32_t i = 0; i < r->candidates._length; i++)
        if (!strcmp(r->candidates._buffer[i].subject_id, id))
            return 1;
    return 0;
}

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    seen *s = arg;
    if (strcmp(r->stream_id, "del-1"))
        return;
    int named = names(r, s->deleted);
    if (!s->deleted_ns || r->published_ns <= s->deleted_ns) {
        s->named_before += named;
        return;
    }
    s->after++;
    if (named && !s->named_after++)
        s->first_named_after_ns = r->published_ns;
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "delete_now", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "delete_now");
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    char ids[N_WALKERS][64];
    it_synth_population(dir, N_WALKERS, 10.0, paths);
    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    static const char *const extra[] = { "--refine", "false", "--max_subjects", "24", NULL };
    dds_entity_t rd = it_gaitd_with_population(&d, &e, &ctx, state, extra, paths, N_WALKERS,
                                               "walker%02d", ids);
    seen s = { .deleted = ids[0] };

    /* at max_subjects: a new subject refused, counted; an enrolled one not */
    static gait_v1_StrideRecord extra_strides[gait_v1_STRIDES_MAX];
    int n_extra = it_synth_strides(N_WALKERS + 3, 1, extra_strides, gait_v1_STRIDES_MAX);
    gc_rpc rpc;
    it_enroll_rpc_open(&rpc, &ctx);
    gait_v1_DaemonStatus st0, st1;
    if (it_status_after(&ctx, &st0, gc_realtime_ns(), 5) != 0)
        it_fail("no DaemonStatus");
    int over = it_enroll_strides(&rpc, "newcomer", extra_strides, (size_t)n_extra, 20);
    static gait_v1_StrideRecord own[gait_v1_STRIDES_MAX];
    int n_own = it_synth_strides(N_WALKERS - 1, 1, own, gait_v1_STRIDES_MAX);
    int again = it_enroll_strides(&rpc, ids[N_WALKERS - 1], own, (size_t)n_own, 20);
    gc_strides_free(own, (size_t)n_own);
    if (it_status_after(&ctx, &st1, gc_realtime_ns(), 5) != 0)
        it_fail("no DaemonStatus");
    unsigned long long lim = it_reason_count(&st1, gait_v1_REASON_REQUEST_LIMIT) -
                             it_reason_count(&st0, gait_v1_REASON_REQUEST_LIMIT);
    it_log("at max_subjects %d: a new subject %s, %s again %s; %llu counted request_limit, "
           "gallery %u subjects", N_WALKERS, gc_status_name(over), ids[N_WALKERS - 1],
           gc_status_name(again), lim, st1.gallery_subjects);
    if (over != gait_v1_STATUS_LIMIT || again != gait_v1_STATUS_OK || lim != 1 ||
        st1.gallery_subjects != N_WALKERS)
        it_fail("max_subjects: new %s (limit expected), enrolled %s (ok), %llu request_limit (1), "
                "%u subjects (%d)", gc_status_name(over), gc_status_name(again), lim,
                st1.gallery_subjects, N_WALKERS);
    dds_sample_free(&st0, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    dds_sample_free(&st1, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);

    /* walker 1's second walk, three times over at twice real time */
    char dom[16], logp[IT_PATH_MAX + 32];
    snprintf(dom, sizeof dom, "%d", e.domain);
    snprintf(logp, sizeof logp, "%s/replay.log", dir);
    const char *rv[] = { e.gait, "replay", "--domain", dom, "--stream-id", "del-1", "--rate", "2",
                         "--loop", "3", "--timeout", "20", "--no-progress", paths[0][1], NULL };
    pid_t rp = it_spawn(rv, logp);
    gait_v1_IdentifyResult *buf = gait_v1_IdentifyResult__alloc();
    double t0 = it_now();
    while (!s.named_before && it_now() - t0 < 30) {
        gc_take_results(rd, buf, on_result, &s);
        it_sleep(0.02);
    }
    if (!s.named_before)
        it_fail("no result of the live stream named %s within 30 s", ids[0]);

    char why[256] = "";
    int st = it_delete_request(&ctx, GAIT_TOPIC_GALLERY_DELETE, ids[0], why, sizeof why, 10);
    s.deleted_ns = gc_realtime_ns();
    double t_del = it_now();
    if (st != gait_v1_STATUS_OK)
        it_fail("GalleryDelete of %s: status %d (%s)", ids[0], st, why);
    it_log("%s deleted (%d results had named it): %s", ids[0], s.named_before, why);

    /* the retraining the deletion asked for: how long the old code's
     * window was (results then named the subject) */
    double t_trained = -1;
    gait_v1_DaemonStatus ds;
    while (it_now() - t_del < 30) {
        gc_take_results(rd, buf, on_result, &s);
        if (it_status_after(&ctx, &ds, gc_realtime_ns(), 2) == 0) {
            int pending = ds.model_pending != 0;
            dds_sample_free(&ds, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
            if (!pending) {
                t_trained = it_now() - t_del;
                break;
            }
        }
    }
    int during = s.after;
    it_log("retrained %.2f s after the reply; %d results published in between", t_trained,
           during);
    gait_v1_IdentifyResult_free(buf, DDS_FREE_ALL);
    it_take_results(rd, rp, 60, 3.0, 3.0, on_result, NULL, &s);
    it_log("after the deletion: %d results, %d naming %s", s.after, s.named_after, ids[0]);
    if (s.named_after)
        it_fail("%d results published after %s's deletion name it (the first %.3f s after)",
                s.named_after, ids[0], (double)(s.first_named_after_ns - s.deleted_ns) * 1e-9);
    if (s.after < 3)
        it_fail("only %d results of the stream after the deletion", s.after);

    /* a request: the walker's strides no longer name it either */
    gait_v1_StrideRecord strides[gait_v1_STRIDES_MAX];
    int ns = it_synth_strides(0, 2, strides, gait_v1_STRIDES_MAX);
    gait_v1_IdentifyReply rep;
    gc_identify_args ia = { "", 0, 0, 0 };
    if (gc_identify(&ctx, "it", strides, (uint32_t)ns, &ia, &rep) != 0)
        it_fail("IdentifyRequest after the deletion: no reply");
    for (uint32_t i = 0; i < rep.candidates._length; i++)
        if (!strcmp(rep.candidates._buffer[i].subject_id, ids[0]))
            it_fail("the IdentifyReply after the deletion names %s", ids[0]);
    it_log("IdentifyRequest after the deletion: %s, %u candidates, none %s",
           gc_decision_name(rep.decision), rep.candidates._length, ids[0]);
    dds_sample_free(&rep, &gait_v1_IdentifyReply_desc, DDS_FREE_CONTENTS);
    gc_strides_free(strides, (size_t)ns);

    char listed[N_WALKERS][64];
    int nl = it_gallery_list(&ctx, listed, N_WALKERS, 10);
    if (nl != N_WALKERS - 1 || it_in_list(listed, nl, ids[0]))
        it_fail("after the deletion %d subjects listed (expected %d, without %s)", nl,
                N_WALKERS - 1, ids[0]);
    /* the deletion made room under max_subjects */
    over = it_enroll_strides(&rpc, "newcomer", extra_strides, (size_t)n_extra, 20);
    if (over != gait_v1_STATUS_OK)
        it_fail("a new subject after the deletion: %s", gc_status_name(over));
    gc_rpc_close(&rpc);
    gc_strides_free(extra_strides, (size_t)n_extra);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    return 0;
}
