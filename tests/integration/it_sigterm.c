/* Integration: SIGTERM under load (16 streams replayed at 6x real time,
 * strides being analysed, enrollments in flight): gaitd exits within 5 s with status 0
 * and leaves the WAL checkpointed (gallery.db-wal empty or gone); every
 * stride whose revision 0 said a revision would follow (a model fit, or
 * the rescoring of a stream's first strides) got its final one before
 * gaitd left (none lost in the refiner's queue or a stream's held strides). */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gait_proto.h"

#include "ithelp.h"
#include "synthwalk.h"

#define N_STREAMS 16
#define MAX_SEEN 8192

typedef struct seen_stride {
    char stream[64];
    uint32_t index;
    int open, final;
} seen_stride;
static seen_stride seen[MAX_SEEN];
static int n_seen, seen_overflow;

static seen_stride *seen_of(const char *stream, uint32_t index)
{
    for (int i = n_seen - 1; i >= 0; i--)
        if (seen[i].index == index && !strcmp(seen[i].stream, stream))
            return &seen[i];
    if (n_seen == MAX_SEEN) {
        seen_overflow = 1;
        return NULL;
    }
    seen_stride *x = &seen[n_seen++];
    snprintf(x->stream, sizeof x->stream, "%s", stream);
    x->index = index;
    return x;
}

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    (void)arg;
    seen_stride *x = seen_of(r->stream_id, r->stride_index);
    if (x && r->final)
        x->final = 1;
    else if (x)
        x->open = 1;
}

/* the results received (kept by the reader's history: at most two
 * revisions per stride instance) */
static void drain(dds_entity_t rd)
{
    it_take_available(rd, on_result, NULL);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "sigterm", 120);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "sigterm");
    static char paths[4][2][IT_PATH_MAX];
    it_synth_population(dir, 4, 10.0, paths);

    static gait_v1_StrideRecord strides[gait_v1_STRIDES_MAX];
    int ns = it_synth_strides(1, 1, strides, 8);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    const char *extra[] = { "--max_streams", "32", NULL };
    it_daemon d;
    it_gaitd_start(&d, &e, &ctx, state, extra, 30);

    gc_rpc rpc;
    it_enroll_rpc_open(&rpc, &ctx);
    for (int k = 0; k < 4; k++) {
        char id[32];
        snprintf(id, sizeof id, "st-%d", k);
        if (it_enroll_strides(&rpc, id, strides, (size_t)ns, 20) != gait_v1_STATUS_OK)
            it_fail("enroll %s", id);
    }

    dds_entity_t rd = it_result_reader(&ctx);
    /* load: 16 streams as fast as possible, looping */
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);
    /* 16 streams at 6x real time (180 Hz each, under max_frame_rate):
     * frames, strides and results all in flight */
    const char *av[] = { e.gait, "replay", "--domain", dom, "--rate", "6",
                         "--streams", "16", "--loop", "100", "--stream-prefix", "load-",
                         "--timeout", "20", "-q",
                         paths[0][1], paths[1][1], paths[2][1], paths[3][1], NULL };
    char logp[IT_PATH_MAX + 32];
    snprintf(logp, sizeof logp, "%s/replay.log", dir);
    pid_t rp = it_spawn(av, logp);
    /* and 4 streams at real time, in their first seconds at the signal:
     * their first strides answered, held for the rescoring at the walk's
     * end that will not come (gaitd publishes them final as they are) */
    const char *av2[] = { e.gait, "replay", "--domain", dom, "--rate", "1",
                          "--stream-prefix", "fresh-", "--timeout", "20", "-q",
                          paths[0][1], paths[1][1], paths[2][1], paths[3][1], NULL };
    char logp2[IT_PATH_MAX + 32];
    snprintf(logp2, sizeof logp2, "%s/replay-fresh.log", dir);
    pid_t rp2 = it_spawn(av2, logp2);
    for (int i = 0; i < 35; i++) {
        it_sleep(0.1);
        drain(rd);
    }

    /* enrollments in flight at the moment of the signal */
    for (int k = 0; k < 8; k++) {
        gait_v1_EnrollRequest req;
        memset(&req, 0, sizeof req);
        snprintf(req.client_id, sizeof req.client_id, "%s", ctx.client_id);
        req.request_id = ctx.next_request_id++;
        snprintf(req.subject_id, sizeof req.subject_id, "late-%d", k);
        req.replace = true;
        req.source = gait_v1_ENROLL_FROM_STRIDES;
        req.strides._buffer = strides;
        req.strides._length = req.strides._maximum = (uint32_t)ns;
        gait_proto_write(rpc.req_w, &gait_v1_EnrollRequest_desc, &req);
    }
    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, 0, 5) == 0) {
        it_print_status(&st);
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    }
    if (!it_daemon_alive(&d))
        it_fail("gaitd died under load");
    double el = 0;
    int ds = it_daemon_stop(&d, SIGTERM, 8, &el);
    it_log("SIGTERM under load: exit after %.3f s, status %d", el,
           ds >= 0 && WIFEXITED(ds) ? WEXITSTATUS(ds) : -1);
    /* stop the load generator (our child, by pid) */
    kill(rp, SIGTERM);
    it_wait(rp, 10);
    kill(rp2, SIGTERM);
    it_wait(rp2, 10);
    it_sleep(0.3);
    drain(rd);
    int open = 0, finals = 0, fresh = 0;
    for (int i = 0; i < n_seen; i++) {
        finals += seen[i].final;
        fresh += seen[i].final && !strncmp(seen[i].stream, "fresh-", 6);
        if (seen[i].open && !seen[i].final && open++ < 5)
            it_log("  %s stride %u: no final revision", seen[i].stream, seen[i].index);
    }
    it_log("%d strides answered, %d final (%d of streams in their first seconds), %d with a "
           "revision still to come at the end", n_seen, finals, fresh, open);
    gc_rpc_close(&rpc);
    gc_strides_free(strides, (size_t)ns);
    gc_close(&ctx);

    char wal[IT_PATH_MAX + 64];
    snprintf(wal, sizeof wal, "%s/gallery.db-wal", state);
    struct stat sb;
    long wal_size = stat(wal, &sb) == 0 ? (long)sb.st_size : -1;
    it_log("%s: %s (%ld bytes)", wal, wal_size < 0 ? "gone" : "present", wal_size);
    printf("{\"name\":\"sigterm_exit\",\"value\":%.3f,\"unit\":\"s\",\"wal_bytes\":%ld}\n", el,
           wal_size < 0 ? 0 : wal_size);
    if (ds < 0) {
        it_daemon_dump_log(&d, 4000);
        it_fail("gaitd did not exit within 8 s of SIGTERM (killed)");
    }
    if (!WIFEXITED(ds) || WEXITSTATUS(ds) != 0) {
        it_daemon_dump_log(&d, 4000);
        it_fail("gaitd exit status %d after SIGTERM", ds);
    }
    if (el > 5.0)
        it_fail("gaitd took %.2f s to exit (limit 5 s)", el);
    if (wal_size > 0)
        it_fail("the WAL was not checkpointed: %ld bytes left", wal_size);
    if (!seen_overflow && open)
        it_fail("%d strides never got their final revision", open);
    if (!finals)
        it_fail("no stride result under load");
    return 0;
}
