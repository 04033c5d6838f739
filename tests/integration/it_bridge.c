/* Integration: `gait bridge`, a text stream of joints as a capture stream.
 * Three synthetic walkers enrolled; walker 2's second walk published three
 * ways: by `gait replay` of its file (the reference), by `gait bridge` of
 * the same joints written as text (semicolons, millimetres, paced at 4x),
 * which must give the reference's strides, decisions and scores, and by
 * `gait bridge` of a damaged copy (tabs, metres: a comment, a line of
 * garbage, a field that is no number, a time that goes back, an occluded
 * joint), whose three bad lines are refused by number and counted while
 * every good frame goes out and the walker is still found. And the walk
 * cut 0.25 s after a stride's end strike, as a lab's walk across the
 * walkway ends: every stride the batch analysis finds is answered, the
 * last ones (within the stream analysis's margin) at the stream's end (an
 * older gaitd answered 3 of its 6), and a live enrollment from it takes
 * them. A header naming an unknown column and a missing --rate are refused
 * before any DDS. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gait/io.h"
#include "gait/kin.h"
#include "gait_proto.h"

#include "ithelp.h"

#define N_WALKERS 3
#define MAX_STRIDES IT_MAX_STRIDES

typedef struct runs {
    it_seen ref, clean, dirty, cut;
} runs;

static void on_result(const gait_v1_IdentifyResult *r, void *arg)
{
    runs *o = arg;
    it_seen *s = !strncmp(r->stream_id, "ref-", 4)     ? &o->ref
                 : !strncmp(r->stream_id, "clean-", 6) ? &o->clean
                 : !strncmp(r->stream_id, "dirty-", 6) ? &o->dirty
                 : !strncmp(r->stream_id, "cut-", 4)   ? &o->cut
                                                       : NULL;
    if (s)
        it_seen_add(s, r);
}

/* frame i of f at time t, joint `hide` (or none: -1) occluded: its fields empty */
static void write_row(FILE *o, const gc_frames *f, size_t i, double t, char sep, double unit,
                      int hide)
{
    fprintf(o, "%.9f", t);
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++) {
        if (!(f->joint_mask & (1u << j)))
            continue;
        for (int a = 0; a < 3; a++) {
            double v = f->xyz[(i * gait_v1_JOINT_COUNT + (size_t)j) * 3 + (size_t)a];
            if (j == hide || !isfinite(v))
                fprintf(o, "%c", sep);
            else
                fprintf(o, "%c%.9f", sep, v / unit);
        }
    }
    fputc('\n', o);
}

/* walker's joints as bridge text: sep, unit (m per value), damaged or not */
static int write_text(const char *path, const gc_frames *f, char sep, double unit, int damage)
{
    FILE *o = fopen(path, "w");
    if (!o)
        it_fail("write %s", path);
    if (damage)
        fprintf(o, "# a capture script's output, damaged on purpose\n");
    fprintf(o, "time");
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++)
        if (f->joint_mask & (1u << j))
            for (int a = 0; a < 3; a++)
                fprintf(o, "%c%s.%c", sep, gait_proto_joint_name((gait_v1_Joint)j), "xyz"[a]);
    fputc('\n', o);
    int first_joint = -1;
    for (int j = 0; j < gait_v1_JOINT_COUNT && first_joint < 0; j++)
        if (f->joint_mask & (1u << j))
            first_joint = j;
    for (size_t i = 0; i < f->n_frames; i++) {
        double t = (double)i / f->rate_hz;
        if (damage && i == 40)
            fprintf(o, "garbage\n");
        if (damage && i == 80)
            fprintf(o, "%.9f%cabc\n", t, sep); /* no number (and too few fields) */
        if (damage && i == 120)
            write_row(o, f, i - 1, t - 1.0 / f->rate_hz, sep, unit, -1); /* time repeated */
        write_row(o, f, i, t, sep, unit, damage && i == 60 ? first_joint : -1);
    }
    return fclose(o);
}

int main(int argc, char **argv)
{
    it_env e;
    it_env_init(&e, argc, argv, "bridge", 170);
    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "bridge");
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    it_synth_population(dir, N_WALKERS, 10.0, paths);
    char dom[16];
    snprintf(dom, sizeof dom, "%d", e.domain);

    /* refused before DDS: a wrong header, no rate */
    char bad[IT_PATH_MAX + 16], out[8192], err[8192];
    snprintf(bad, sizeof bad, "%s/bad.txt", dir);
    FILE *bf = fopen(bad, "w");
    if (!bf)
        it_fail("write %s", bad);
    fprintf(bf, "time,hip_l.x,hip_l.y,hip_l.z,elbow.x\n0,1,2,3,4\n");
    fclose(bf);
    int rc = it_run((const char *const[]){ e.gait, "bridge", "--rate", "30", "--domain", dom,
                                           bad, NULL },
                    20, out, sizeof out, err, sizeof err);
    if (rc != 1 || !strstr(err, "line 1: header: column 5 'elbow.x'"))
        it_fail("bridge of a wrong header: exit %d: %s", rc, err);
    rc = it_run((const char *const[]){ e.gait, "bridge", bad, NULL }, 20, out, sizeof out, err,
                sizeof err);
    if (rc != 2)
        it_fail("bridge without --rate: exit %d", rc);

    gc_ctx ctx;
    it_ctx(&ctx, &e, 10);
    it_daemon d;
    char ids[N_WALKERS][64];
    dds_entity_t rd = it_gaitd_with_population(&d, &e, &ctx, state, NULL, paths, N_WALKERS,
                                               "walker%02d", ids);

    /* walker 2's walk as text, clean and damaged */
    gait_trial *t = NULL;
    gait_error ge;
    if (gait_trial_read(paths[1][1], &t, &ge) != 0)
        it_fail("read %s: %s", paths[1][1], ge.msg);
    gc_frames fr;
    if (gc_frames_from_trial(t, NULL, &fr, "it", paths[1][1]) != 0)
        it_fail("frames of %s", paths[1][1]);
    /* a walk that ends 0.25 s after a stride's end strike, as a lab's
     * walk across the walkway does: its strides by the batch analysis of
     * the same frames, the last one within the stream analysis's margin
     * (0.7 s), which only the flush at the stream's end gives */
    gait_kin_joints *kj = NULL;
    gait_kin_result *kr = NULL;
    if (gait_kin_joints_from_trial(t, NULL, &kj, &ge) != 0 ||
        gait_kin_analyse_joints(kj, NULL, &kr, &ge) != 0 || gait_kin_result_n_strides(kr) < 6)
        it_fail("batch analysis of %s: %s", paths[1][1], ge.msg);
    double t_end = gait_kin_result_stride(kr, gait_kin_result_n_strides(kr) / 2)->end_time_s;
    gait_kin_result_free(kr);
    size_t cut = (size_t)ceil((t_end + 0.25 - kj->start_time_s) * kj->rate_hz);
    kj->n_frames = cut;
    if (gait_kin_analyse_joints(kj, NULL, &kr, &ge) != 0)
        it_fail("batch analysis of %s cut at frame %zu: %s", paths[1][1], cut, ge.msg);
    int batch_cut = (int)gait_kin_result_n_strides(kr);
    gait_kin_result_free(kr);
    gait_kin_joints_free(kj);
    gait_trial_free(t);
    char clean[IT_PATH_MAX + 16], dirty[IT_PATH_MAX + 16];
    snprintf(clean, sizeof clean, "%s/clean.txt", dir);
    snprintf(dirty, sizeof dirty, "%s/dirty.txt", dir);
    char cutp[IT_PATH_MAX + 16];
    snprintf(cutp, sizeof cutp, "%s/cut.txt", dir);
    gc_frames fc = fr;
    fc.n_frames = cut;
    if (write_text(clean, &fr, ';', 1e-3, 0) != 0 || write_text(dirty, &fr, '\t', 1.0, 1) != 0 ||
        write_text(cutp, &fc, ',', 1.0, 0) != 0)
        it_fail("write the walk as text");
    const char *up = fr.up_axis == gait_v1_AXIS_Y_POS ? "+y" : "+z";
    char rate[32];
    snprintf(rate, sizeof rate, "%g", fr.rate_hz);

    static runs R;
    char logp[IT_PATH_MAX + 32];
    snprintf(logp, sizeof logp, "%s/ref.log", dir);
    pid_t p = it_spawn((const char *const[]){ e.gait, "replay", "--domain", dom, "--rate", "4",
                                              "--stream-id", "ref-0", paths[1][1], NULL },
                       logp);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, &R);
    snprintf(logp, sizeof logp, "%s/clean.log", dir);
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                        "--units", "mm", "--up", up, "--speed", "4",
                                        "--stream-id", "clean-0", clean, NULL },
                 logp);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, &R);
    char dlog[IT_PATH_MAX + 32];
    snprintf(dlog, sizeof dlog, "%s/dirty.log", dir);
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate, "--up",
                                        up, "--speed", "4", "--stream-id", "dirty-0", "--json",
                                        dirty, NULL },
                 dlog);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, &R);
    snprintf(logp, sizeof logp, "%s/cut.log", dir);
    p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate, "--up",
                                        up, "--speed", "4", "--stream-id", "cut-0", cutp, NULL },
                 logp);
    it_take_results(rd, p, 60, 3.0, 3.0, on_result, NULL, &R);
    if (R.cut.n != batch_cut)
        it_fail("the walk cut 0.25 s after a stride: %d strides answered, the batch analysis "
                "finds %d",
                R.cut.n, batch_cut);
    it_log("the walk cut 0.25 s after a stride's end: all %d strides answered", R.cut.n);
    /* a live enrollment from that walk (asked before it starts: gaitd
     * waits for the stream) takes all its strides, the ones flushed at its
     * end too: an older gaitd answered 3 */
    {
        char nstr[16], elog[IT_PATH_MAX + 32];
        snprintf(nstr, sizeof nstr, "%d", batch_cut);
        snprintf(elog, sizeof elog, "%s/cut-enroll.log", dir);
        pid_t ep = it_spawn((const char *const[]){ e.gait, "enroll", "--domain", dom, "--subject",
                                                   "walker02-live", "--stream", "cutenr-0",
                                                   "--strides", nstr, "--enroll-timeout", "60",
                                                   "--json", NULL },
                            elog);
        it_sleep(1.5);
        snprintf(logp, sizeof logp, "%s/cut-bridge.log", dir);
        p = it_spawn((const char *const[]){ e.gait, "bridge", "--domain", dom, "--rate", rate,
                                            "--up", up, "--speed", "4", "--stream-id", "cutenr-0",
                                            cutp, NULL },
                     logp);
        if (it_wait(p, 60) != 0)
            it_fail("bridge of the cut walk for the live enrollment failed");
        int erc = it_wait(ep, 60);
        static char eo[1 << 14];
        it_read_text(elog, eo, sizeof eo);
        if (erc != 0 || !strstr(eo, "\"status\":\"ok\""))
            it_fail("live enrollment of %s strides from the cut walk: exit %d: %s", nstr, erc, eo);
        it_log("live enrollment from the cut walk: all %s strides, the last ones flushed at its "
               "end", nstr);
    }

    /* the clean text gives the file's strides, decisions and scores */
    it_log("final results: replay %d, bridge %d, damaged bridge %d", R.ref.n, R.clean.n, R.dirty.n);
    /* every stride of the walk answered, the last ones (held back by the
     * analysis margin, flushed at the stream's end) too */
    int batch = it_batch_strides(paths[1][1]);
    if (R.ref.n != batch || R.clean.n != R.ref.n)
        it_fail("bridge gave %d strides, replay %d, the batch analysis of the file %d",
                R.clean.n, R.ref.n, batch);
    double dmax = 0;
    for (int k = 0; k < MAX_STRIDES; k++) {
        if (R.ref.has[k] != R.clean.has[k])
            it_fail("stride %d: in one stream only", k);
        if (!R.ref.has[k])
            continue;
        if (strcmp(R.ref.top[k], R.clean.top[k]) != 0)
            it_fail("stride %d: replay ranks %s first, bridge %s", k, R.ref.top[k], R.clean.top[k]);
        double dd = fabs(R.ref.score[k] - R.clean.score[k]);
        dmax = dd > dmax ? dd : dmax;
    }
    if (!(dmax < 1e-4))
        it_fail("bridge scores differ from replay's by up to %g", dmax);
    it_log("bridge = replay: %d strides, scores within %.1e", R.clean.n, dmax);

    /* the damaged text: three lines refused by number, the rest sent */
    static char dl[1 << 16];
    it_read_text(dlog, dl, sizeof dl);
    char want[3][64];
    /* file lines: 1 comment, 2 header, frame i at 3 + i, plus the bad ones before it */
    snprintf(want[0], sizeof want[0], "line %d refused", 3 + 40);
    snprintf(want[1], sizeof want[1], "line %d refused", 3 + 80 + 1);
    snprintf(want[2], sizeof want[2], "line %d refused", 3 + 120 + 2);
    for (int k = 0; k < 3; k++)
        if (!strstr(dl, want[k]))
            it_fail("damaged bridge: no '%s' in:\n%s", want[k], dl);
    if (!strstr(dl, "is not after the previous frame's"))
        it_fail("damaged bridge: the time going back not named:\n%s", dl);
    char js[128];
    snprintf(js, sizeof js, "\"frames_sent\":%zu,\"lines_refused\":3,", fr.n_frames);
    if (!strstr(dl, js))
        it_fail("damaged bridge: want %s in:\n%s", js, dl);
    int right = 0;
    for (int k = 0; k < MAX_STRIDES; k++)
        right += R.dirty.has[k] && !strcmp(R.dirty.top[k], ids[1]);
    if (R.dirty.n < 3 || 2 * right <= R.dirty.n)
        it_fail("damaged bridge: %s first on %d of %d strides", ids[1], right, R.dirty.n);
    it_log("damaged bridge: 3 lines refused, %zu frames sent, %s first on %d of %d strides",
           fr.n_frames, ids[1], right, R.dirty.n);

    gc_frames_free(&fr);
    gc_close(&ctx);
    it_gaitd_stop_clean(&d, 10);
    return 0;
}
