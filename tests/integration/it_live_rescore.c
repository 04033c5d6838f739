/* Integration: a live walk's final answer is the offline answer of its
 * file. Eight Kinect UCalgary walkers enrolled from their Run1 files; their
 * Run2 walks identified from the files (`gait identify --json`: the batch
 * analysis, body dimensions over the whole walk) and replayed at once as
 * live streams into the same gaitd. The streams' first strides are answered
 * with the body dimensions of the frames so far (revision 0, not final),
 * then rescored with the walk's at its end: the final result of each
 * stream's last scored stride must carry the file's decision, top
 * candidate and fused score (to 0.002: the wire carries the frames in
 * float). Before the rescoring, sub6's walk scored 0.69 on its first stride
 * live against 0.99 from the file, and its fused live answer stayed
 * "unknown" where the file's was a match. With rescore_strides=0 the old
 * behaviour comes back: every result final at once; with a pool of 4 slots
 * for the 8 streams every stride still gets one final result. And a
 * gallery enrolled live from the Run1 walks answers the Run2 files as the
 * gallery enrolled from the Run1 files does. Skipped without GAIT_DATA. */
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

#define N_WALKERS 8
static const int walkers[N_WALKERS] = { 1, 2, 3, 5, 6, 8, 9, 11 };

typedef struct live {
    int last_index;            /* the last final with candidates */
    char top[64];
    double score;
    int decision;
    int finals, rescored;
    int provisional;           /* revisions 0 not final (a fit or a rescoring follows) */
} live;

static live seen[N_WALKERS];
/* the files' answers against the gallery enrolled from the Run1 files */
static char ref_top[N_WALKERS][64];
static double ref_score[N_WALKERS];
static int ref_match[N_WALKERS];
static int want_finals; /* of the first run */
static int any_final_not_rescored_early;

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    (void)arg;
    int k = -1;
    if (sscanf(r->stream_id, "rs-%d", &k) != 1 || k < 0 || k >= N_WALKERS)
        return;
    live *l = &seen[k];
    if (!r->final) {
        if (r->revision == 0)
            l->provisional++;
        return;
    }
    l->finals++;
    l->rescored += r->rescored;
    if (r->revision == 0 && r->rescored)
        any_final_not_rescored_early = 1; /* rescored is a revision 1's */
    if (r->candidates._length && (int)r->stride_index >= l->last_index) {
        l->last_index = (int)r->stride_index;
        snprintf(l->top, sizeof l->top, "%s", r->candidates._buffer[0].subject_id);
        l->score = r->candidates._buffer[0].score;
        l->decision = r->decision;
    }
}

static int first_file(const char *data, int subject, int run, char *out, size_t cap)
{
    char p[IT_PATH_MAX];
    snprintf(p, sizeof p, "%s/kinect-ucalgary/sub%d/Run%d/*GeometricPositions*.csv", data, subject,
             run);
    glob_t g;
    memset(&g, 0, sizeof g);
    int ok = glob(p, 0, NULL, &g) == 0 && g.gl_pathc >= 1;
    if (ok)
        snprintf(out, cap, "%s", g.gl_pathv[0]);
    globfree(&g);
    return ok;
}

/* "key":value after the first occurrence of after (or from the start) */
static const char *json_after(const char *s, const char *key)
{
    const char *p = strstr(s, key);
    return p ? p + strlen(key) : NULL;
}

/* gait identify --json of each walker's Run2 file: the fused top candidate,
 * its score, whether a match */
static void file_answers(const it_env *e, char (*paths)[2][IT_PATH_MAX], char (*want_top)[64],
                         double *want_score, int *want_match)
{
    static char out[1 << 16];
    for (int k = 0; k < N_WALKERS; k++) {
        int rc = it_gait(e, 30, out, sizeof out, "identify", "--json", paths[k][1], NULL);
        if (rc != 0 && rc != 6)
            it_fail("identify %s: exit %d", paths[k][1], rc);
        if (strstr(out, "nan"))
            it_fail("identify --json printed a NaN (not JSON): %s", out);
        const char *c = json_after(out, "\"candidates\":[{\"subject\":\"");
        const char *sc = c ? json_after(c, "\"score\":") : NULL;
        if (!c || !sc)
            it_fail("identify %s: no candidate in %s", paths[k][1], out);
        size_t len = strcspn(c, "\"");
        snprintf(want_top[k], 64, "%.*s", (int)len, c);
        want_score[k] = strtod(sc, NULL);
        want_match[k] = strstr(out, "\"decision\":\"match\"") != NULL;
    }
}

static void kinect_paths(const char *data, char (*paths)[2][IT_PATH_MAX])
{
    /* [k][0] Run1 (enrolled), [k][1] Run2 (identified, replayed) */
    for (int k = 0; k < N_WALKERS; k++)
        if (!first_file(data, walkers[k], 1, paths[k][0], sizeof paths[k][0]) ||
            !first_file(data, walkers[k], 2, paths[k][1], sizeof paths[k][1]))
            it_skip("%s: the Kinect runs of sub%d missing", data, walkers[k]);
}

/* Live enrollment: each walker enrolled from its Run1 replayed as a live
 * stream (`gait enroll --stream`, every stride of the walk), into a fresh
 * gaitd. Its strides are rescored with the walk's body dimensions before
 * they become templates, so the gallery is the one enrolled from the files:
 * the files' Run2 answers must be the same (before, a stream's first
 * strides became templates with the dimensions of its frames so far). */
static void run_live_enroll(it_env *e, const char *data)
{
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    kinect_paths(data, paths);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "live_rescore_enroll");
    gc_ctx ctx;
    it_ctx(&ctx, e, 10);
    it_daemon d;
    it_gaitd_start(&d, e, &ctx, state, NULL, 20);
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e->domain);
    for (int k = 0; k < N_WALKERS; k++) {
        char id[16], stream[32], n[16], logp[IT_PATH_MAX + 32];
        snprintf(id, sizeof id, "sub%d", walkers[k]);
        snprintf(stream, sizeof stream, "enroll-%s", id);
        snprintf(n, sizeof n, "%d", it_batch_strides(paths[k][0]));
        snprintf(logp, sizeof logp, "%s/enroll-%s.log", dir, id);
        const char *ev[] = { e->gait, "enroll", "--domain", dom, "--subject", id, "--stream",
                             stream, "--strides", n, "--enroll-timeout", "30", "-q", NULL };
        pid_t ep = it_spawn(ev, logp);
        it_sleep(0.5); /* the request before the stream's first frame */
        const char *rv[] = { e->gait, "replay", "--domain", dom, "--rate", "2", "--stream-id",
                             stream, "--timeout", "20", "-q", paths[k][0], NULL };
        pid_t rp = it_spawn(rv, NULL);
        if (it_wait(rp, 60) != 0)
            it_fail("replay of %s failed", paths[k][0]);
        int rc = it_wait(ep, 40);
        if (rc != 0)
            it_fail("live enrollment of %s from %s (%s strides): exit %d", id, paths[k][0], n, rc);
    }
    if (gc_wait_trained(&ctx, 20))
        it_fail("gaitd's model does not cover the gallery");
    char top[N_WALKERS][64];
    double score[N_WALKERS];
    int match[N_WALKERS], same = 0;
    file_answers(e, paths, top, score, match);
    for (int k = 0; k < N_WALKERS; k++) {
        int ok = !strcmp(top[k], ref_top[k]) && fabs(score[k] - ref_score[k]) <= 0.002 &&
                 match[k] == ref_match[k];
        it_log("  sub%-3d enrolled live: %-6s %.4f %-7s  from the files: %-6s %.4f%s", walkers[k],
               top[k], score[k], match[k] ? "match" : "unknown", ref_top[k], ref_score[k],
               ok ? "" : "  <- differs");
        same += ok;
    }
    it_log("live enrollment: %d of %d Run2 walks answered as against the gallery enrolled from "
           "the files", same, N_WALKERS);
    if (same != N_WALKERS)
        it_fail("%d of %d answers differ with a gallery enrolled live", N_WALKERS - same,
                N_WALKERS);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
}

static void run(it_env *e, const char *data, int rescore, int pool)
{
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    kinect_paths(data, paths);

    char dir[IT_PATH_MAX], state[IT_STATE_MAX], name[32];
    snprintf(name, sizeof name, "live_rescore%d-%d", rescore, pool);
    it_state_tmpdir(dir, state, name);
    gc_ctx ctx;
    it_ctx(&ctx, e, 10);
    it_daemon d;
    char rs[16], rp[16];
    snprintf(rs, sizeof rs, "%d", rescore ? 8 : 0);
    snprintf(rp, sizeof rp, "%d", pool);
    const char *const extra[] = { "--rescore-strides", rs, "--rescore-pool", rp, NULL };
    it_gaitd_start(&d, e, &ctx, state, extra, 20);
    static char out[1 << 16];
    for (int k = 0; k < N_WALKERS; k++) {
        char id[16];
        snprintf(id, sizeof id, "sub%d", walkers[k]);
        if (it_gait(e, 30, out, sizeof out, "enroll", "--subject", id, "-q", paths[k][0], NULL))
            it_fail("enroll %s from %s failed", id, paths[k][0]);
    }
    if (gc_wait_trained(&ctx, 20))
        it_fail("gaitd's model does not cover the gallery");

    char want_top[N_WALKERS][64];
    double want_score[N_WALKERS];
    int want_match[N_WALKERS];
    file_answers(e, paths, want_top, want_score, want_match);

    dds_entity_t rd = it_result_reader(&ctx);
    memset(seen, 0, sizeof seen);
    for (int k = 0; k < N_WALKERS; k++)
        seen[k].last_index = -1;
    pid_t p = it_replay_spawn(e, paths, N_WALKERS, "rs-", "2");
    it_take_results(rd, p, 120, 4.0, 4.0, on_result, NULL, NULL);

    int same = 0, live_match = 0, file_match = 0, rescored = 0;
    for (int k = 0; k < N_WALKERS; k++) {
        live *l = &seen[k];
        int ok = l->last_index >= 0 && !strcmp(l->top, want_top[k]) &&
                 fabs(l->score - want_score[k]) <= 0.002 &&
                 (l->decision == gait_v1_DECISION_MATCH) == want_match[k];
        it_log("  sub%-3d file %-6s %.4f %-7s  live %-6s %.4f %-7s  finals %d (%d rescored, %d "
               "revisions 0 not final)%s",
               walkers[k], want_top[k], want_score[k], want_match[k] ? "match" : "unknown", l->top,
               l->score, l->decision == gait_v1_DECISION_MATCH ? "match" : "unknown", l->finals,
               l->rescored, l->provisional, ok ? "" : "  <- differs");
        same += ok;
        live_match += l->decision == gait_v1_DECISION_MATCH;
        file_match += want_match[k];
        rescored += l->rescored;
        /* walks of 3-5 strides, shorter than the 6.5 s buffer: every
         * stride held, and rescored (with a pool large enough) */
        if (rescore && pool >= 64 && (l->rescored != l->finals || l->provisional != l->finals))
            it_fail("sub%d: %d final results, %d rescored, %d revisions 0 not final",
                    walkers[k], l->finals, l->rescored, l->provisional);
    }
    int finals = 0;
    for (int k = 0; k < N_WALKERS; k++)
        finals += seen[k].finals;
    it_log("rescore_strides %d, rescore_pool %d: %d final results; %d of %d walks answered live as from their files; %d matched "
           "live, %d from the files; %d strides rescored",
           rescore ? 8 : 0, pool, finals, same, N_WALKERS, live_match, file_match, rescored);
    if (any_final_not_rescored_early)
        it_fail("a revision 0 said rescored");
    if (rescore && pool < 64) {
        /* 8 streams at once, 4 slots: the first strides take them, the
         * streams without one are answered at once; every stride still
         * gets one final result, and those rescored are rescored */
        if (finals != want_finals)
            it_fail("%d final results with a small pool, %d with a large one", finals,
                    want_finals);
        if (!rescored || rescored >= finals)
            it_fail("%d of %d strides rescored with a pool of %d", rescored, finals, pool);
    } else if (rescore) {
        want_finals = finals;
        for (int k = 0; k < N_WALKERS; k++) {
            snprintf(ref_top[k], sizeof ref_top[k], "%s", want_top[k]);
            ref_score[k] = want_score[k];
            ref_match[k] = want_match[k];
        }
        if (same != N_WALKERS)
            it_fail("%d of %d live walks differ from their files' answers", N_WALKERS - same,
                    N_WALKERS);
        if (!rescored)
            it_fail("no stride was rescored");
    } else if (rescored) {
        it_fail("rescore_strides=0: %d results rescored", rescored);
    }
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "live_rescore", 300);
    const char *data = getenv("GAIT_DATA");
    if (!data || !*data)
        it_skip("GAIT_DATA not set: no recorded walks");
    run(&e, data, 1, 64);
    run(&e, data, 0, 64);
    run(&e, data, 1, 4);
    run_live_enroll(&e, data);
    return 0;
}
