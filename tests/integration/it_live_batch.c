/* Integration: the live service answers every stride the offline analysis
 * finds. Every recorded walk of GAIT_DATA (the Kinect UCalgary runs, the
 * Plug-in Gait C3D walks) replayed at once, one stream each, into a gaitd
 * with an empty gallery: the final IdentifyResults of each stream, counted,
 * must be the strides gait_kin_analyse_trial finds in its file, neither
 * fewer (a gaitd that dropped the strides its analysis margin still held
 * at a stream's end answered 186 of the 320 Kinect strides) nor more.
 * Skipped without GAIT_DATA. */
#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "ithelp.h"

#define MAX_FILES 256

static int finals[MAX_FILES];

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    (void)arg;
    int k = -1;
    if (!r->final || sscanf(r->stream_id, "live-%d", &k) != 1 || k < 0 || k >= MAX_FILES)
        return;
    finals[k]++;
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "live_batch", 200);
    const char *data = getenv("GAIT_DATA");
    if (!data || !*data)
        it_skip("GAIT_DATA not set: no recorded walks");
    static const char *const pats[] = { "kinect-ucalgary/sub*/Run*/*GeometricPositions*.csv",
                                        "c3d/gait-pig.c3d", "c3d/gait-pig-nz.c3d",
                                        "c3d/gait-raw.c3d" };
    glob_t g;
    memset(&g, 0, sizeof g);
    for (size_t i = 0; i < sizeof pats / sizeof pats[0]; i++) {
        char p[IT_PATH_MAX];
        snprintf(p, sizeof p, "%s/%s", data, pats[i]);
        glob(p, i ? GLOB_APPEND : 0, NULL, &g);
    }
    if (g.gl_pathc < 10 || g.gl_pathc > MAX_FILES)
        it_skip("%s: %zu recorded walks found (the Kinect runs missing?)", data, g.gl_pathc);
    int n = (int)g.gl_pathc, total = 0;
    static int batch[MAX_FILES];
    for (int k = 0; k < n; k++)
        total += batch[k] = it_batch_strides(g.gl_pathv[k]);
    it_log("%d recorded walks, %d strides by the batch analysis", n, total);

    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "live_batch");
    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    static const char *const extra[] = { "--max-frame-rate", "1000", NULL };
    it_gaitd_start(&d, &e, &ctx, state, extra, 20);
    dds_entity_t rd = it_result_reader(&ctx);
    char dom[16], logp[IT_PATH_MAX + 32];
    snprintf(dom, sizeof dom, "%d", e.domain);
    snprintf(logp, sizeof logp, "%s/replay.log", dir);
    /* 4x real time: 120 Hz for the Kinect's 30 Hz, 480 for the 120 Hz C3D
     * walk, so gaitd's max_frame_rate goes up for this test */
    static const char *av[MAX_FILES + 16];
    int ac = 0;
    av[ac++] = e.gait;
    av[ac++] = "replay";
    av[ac++] = "--domain";
    av[ac++] = dom;
    av[ac++] = "--rate";
    av[ac++] = "4";
    av[ac++] = "--stream-prefix";
    av[ac++] = "live-";
    av[ac++] = "--no-progress";
    for (int k = 0; k < n; k++)
        av[ac++] = g.gl_pathv[k];
    av[ac] = NULL;
    pid_t p = it_spawn(av, logp);
    it_take_results(rd, p, 120, 4.0, 4.0, on_result, NULL, NULL);

    int live = 0, short_n = 0, over = 0;
    for (int k = 0; k < n; k++) {
        live += finals[k];
        if (finals[k] != batch[k]) {
            it_log("  %s: %d strides answered live, %d by the batch analysis", g.gl_pathv[k],
                   finals[k], batch[k]);
            short_n += finals[k] < batch[k];
            over += finals[k] > batch[k];
        }
    }
    it_log("live: %d final results for the %d strides of the batch analysis (%d walks short, "
           "%d over)",
           live, total, short_n, over);
    if (short_n || over)
        it_fail("%d walks answered fewer strides live than the batch analysis finds, %d more",
                short_n, over);
    gait_v1_DaemonStatus st;
    if (it_status_after(&ctx, &st, gc_realtime_ns(), 5) == 0) {
        it_print_status(&st);
        dds_sample_free(&st, &gait_v1_DaemonStatus_desc, DDS_FREE_CONTENTS);
    }
    globfree(&g);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    return 0;
}
